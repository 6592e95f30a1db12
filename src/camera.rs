//! The camera: a frame, a perspective field of view or an orthographic extent, and how image
//! points map onto it.

use crate::geometry::Ray;
use glam::Vec3A;

/// How the field of view is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fov {
    /// glint's scene files: the vertical field of view across the image's full height, the
    /// horizontal one following from the aspect ratio. Holds `tan(fov/2)`.
    Vertical { tan_half: f32 },
    /// NFF's `angle`: the angle between the outermost eye rays, horizontally and vertically alike
    /// (through the image corners when sampling at pixel corners, through the centres of the
    /// outermost pixels otherwise). Holds `tan(angle/2)`.
    Outermost { tan_half: f32 },
    /// The orthographic projection: parallel eye rays along `forward`, from points of the plane
    /// through the eye; the image spans `2·half_height` world units vertically (glint's
    /// `ortho_height`, glTF's `2·ymag`), the width following from the aspect ratio.
    Orthographic { half_height: f32 },
}

/// A pinhole camera: `forward = normalize(look_at - eye)`, `right = normalize(forward × up)`,
/// `up' = right × forward` (so `up` need not be perpendicular to the view).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3A,
    pub forward: Vec3A,
    pub right: Vec3A,
    pub up: Vec3A,
    pub fov: Fov,
    /// Primary rays start this far from the eye (NFF's `hither`); 0 for glint scenes.
    pub hither: f32,
}

/// The map from image points (pixel units, x right, y down) to the view plane at distance 1:
/// `u = (px - cx)·sx`, `v = (cy - py)·sy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raster {
    pub cx: f32,
    pub cy: f32,
    pub sx: f32,
    pub sy: f32,
}

impl Camera {
    fn frame(eye: Vec3A, look_at: Vec3A, up: Vec3A, fov: Fov) -> Option<Camera> {
        let forward = (look_at - eye).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        Some(Camera { eye, forward, right, up, fov, hither: 0.0 })
    }

    fn tan_half(deg: f32) -> Option<f32> {
        let t = (deg.to_radians() * 0.5).tan();
        (t.is_finite() && t > 0.0).then_some(t)
    }

    /// glint's camera with a vertical field of view in degrees. `None` when the frame is undefined:
    /// `eye == look_at`, `up` zero or parallel to the view, or a field of view outside (0, 180).
    pub fn look_at(eye: Vec3A, look_at: Vec3A, up: Vec3A, fov_deg: f32) -> Option<Camera> {
        Self::frame(eye, look_at, up, Fov::Vertical { tan_half: Self::tan_half(fov_deg)? })
    }

    /// The orthographic camera spanning `height` world units vertically; `None` where the frame
    /// is undefined or `height` is not positive and finite.
    pub fn orthographic(eye: Vec3A, look_at: Vec3A, up: Vec3A, height: f32) -> Option<Camera> {
        let half_height = 0.5 * height;
        (half_height > 0.0 && half_height.is_finite()).then_some(())?;
        Self::frame(eye, look_at, up, Fov::Orthographic { half_height })
    }

    /// NFF's camera: `angle` (degrees) between the outermost eye rays, primary rays from `hither`.
    pub fn nff(from: Vec3A, at: Vec3A, up: Vec3A, angle_deg: f32, hither: f32) -> Option<Camera> {
        let mut c = Self::frame(from, at, up, Fov::Outermost { tan_half: Self::tan_half(angle_deg)? })?;
        c.hither = hither;
        Some(c)
    }

    /// The raster map for a `width × height` image, eye rays through pixel corners or not.
    ///
    /// Vertical: `u = (2·px/W - 1)·tan(fov/2)·W/H`, `v = (1 - 2·py/H)·tan(fov/2)`.
    /// Outermost, corners: the rays at `px = 0` and `px = W` are `angle` apart: `sx = 2·tan/W`.
    /// Outermost, otherwise: the centres `px = 0.5` and `px = W - 0.5` are: `sx = 2·tan/(W-1)`.
    pub fn raster(&self, width: u32, height: u32, corners: bool) -> Raster {
        let (w, h) = (width as f32, height as f32);
        let (sx, sy) = match self.fov {
            Fov::Vertical { tan_half } => (2.0 * tan_half / h, 2.0 * tan_half / h),
            // World units a pixel, the same both ways.
            Fov::Orthographic { half_height } => (2.0 * half_height / h, 2.0 * half_height / h),
            Fov::Outermost { tan_half } => {
                let span = |n: f32| if corners || n <= 1.0 { n } else { n - 1.0 };
                (2.0 * tan_half / span(w), 2.0 * tan_half / span(h))
            }
        };
        Raster { cx: 0.5 * w, cy: 0.5 * h, sx, sy }
    }

    /// The unit direction through the image point `(px, py)`:
    /// `dir = normalize(forward + u·right + v·up')`. The centre of pixel `(x, y)` is `(x + 0.5, y + 0.5)`.
    #[inline]
    pub fn direction(&self, r: &Raster, px: f32, py: f32) -> Vec3A {
        let u = (px - r.cx) * r.sx;
        let v = (r.cy - py) * r.sy;
        (self.forward + u * self.right + v * self.up).normalize()
    }

    /// The eye ray through the image point `(px, py)`, starting at `hither`: from the eye through
    /// the view plane, or for the orthographic camera from `eye + u·right + v·up'` along
    /// `forward`.
    #[inline]
    pub fn primary_ray(&self, r: &Raster, px: f32, py: f32) -> Ray {
        let mut ray = match self.fov {
            Fov::Orthographic { .. } => {
                let u = (px - r.cx) * r.sx;
                let v = (r.cy - py) * r.sy;
                Ray::new(self.eye + u * self.right + v * self.up, self.forward)
            }
            _ => Ray::new(self.eye, self.direction(r, px, py)),
        };
        ray.tmin = self.hither;
        ray
    }
}
