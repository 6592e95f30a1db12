//! The camera: a frame, a perspective field of view or an orthographic extent, and how image
//! points map onto it.

use crate::geometry::Ray;
use crate::sampling::{concentric, scramble, unit_pair};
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
    /// A thin lens instead of the pinhole (depth of field).
    pub lens: Option<Lens>,
}

/// A thin lens: eye rays leave a disc of `radius` around the eye (in the plane of `right` and
/// `up'`) and meet where the pinhole ray meets the focal plane, `focus` along `forward`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    pub radius: f32,
    pub focus: f32,
}

/// The map from image points (pixel units, x right, y down) to the view plane at distance 1:
/// `u = (px - cx)·sx`, `v = (cy - py)·sy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raster {
    pub cx: f32,
    pub cy: f32,
    pub sx: f32,
    pub sy: f32,
    /// A pixel's grid of stratified samples (columns, rows): the lens is stratified over the
    /// same cells. (1, 1) for one point a pixel.
    pub strata: (u32, u32),
}

impl Camera {
    /// The point of the lens disc (unit radius) for the image point `(px, py)`: which of the
    /// pixel's strata the point lies in picks a lens stratum, through a permutation of the pixel's
    /// own, jittered inside it; all from the point's coordinates alone, so that a point shared by
    /// pixels or traced by a region render gets the same lens point.
    pub fn lens_point(r: &Raster, px: f32, py: f32) -> (f32, f32) {
        let (cols, rows) = (r.strata.0.max(1), r.strata.1.max(1));
        let n = cols * rows;
        let (x, y) = (px.floor(), py.floor());
        let cell = ((px - x) * cols as f32).min(cols as f32 - 1.0) as u32
            + cols * ((py - y) * rows as f32).min(rows as f32 - 1.0) as u32;
        let pixel = scramble(((x as i64 as u64) << 32) ^ (y as i64 as u64 & 0xffff_ffff));
        // s -> (s·m + o) mod n with m coprime to n: a permutation of the cells.
        let mut m = (pixel % n as u64) as u32 | 1;
        while gcd(m, n) != 1 {
            m += 1;
        }
        let o = ((pixel >> 32) % n as u64) as u32;
        let lens_cell = ((cell as u64 * m as u64 + o as u64) % n as u64) as u32;
        let jitter = scramble(pixel ^ ((px.to_bits() as u64) << 32 | py.to_bits() as u64));
        let (ja, jb) = unit_pair(jitter);
        let a = ((lens_cell % cols) as f32 + ja) / cols as f32;
        let b = ((lens_cell / cols) as f32 + jb) / rows as f32;
        concentric(a.min(0.999_999_9), b.min(0.999_999_9))
    }

    /// The thin lens's eye ray through `(px, py)`: from the lens point towards the point where
    /// the pinhole ray meets the focal plane `focus` along `forward`.
    fn lens_ray(&self, r: &Raster, lens: Lens, px: f32, py: f32) -> Ray {
        let d = self.direction(r, px, py);
        let focal = self.eye + d * (lens.focus / d.dot(self.forward));
        let (lx, ly) = Self::lens_point(r, px, py);
        let origin = self.eye + lens.radius * (lx * self.right + ly * self.up);
        Ray::new(origin, (focal - origin).normalize())
    }

    fn frame(eye: Vec3A, look_at: Vec3A, up: Vec3A, fov: Fov) -> Option<Camera> {
        let forward = (look_at - eye).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        Some(Camera { eye, forward, right, up, fov, hither: 0.0, lens: None })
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
        Raster { cx: 0.5 * w, cy: 0.5 * h, sx, sy, strata: (1, 1) }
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
            _ => match self.lens {
                None => Ray::new(self.eye, self.direction(r, px, py)),
                Some(lens) => self.lens_ray(r, lens, px, py),
            },
        };
        ray.tmin = self.hither;
        ray
    }
}

fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Camera {
    /// The camera that frames the box `lo..hi` automatically (a bare mesh's, a glTF file's
    /// without one): from the front right and above (a three-quarter view), a 35° vertical field
    /// of view, as close as shows the whole box in an image of `aspect` (width / height) with a
    /// margin. `None` if the box is not finite.
    pub fn framing(lo: Vec3A, hi: Vec3A, aspect: f32) -> Option<Camera> {
        let center = (lo + hi) * 0.5;
        let fov = 35.0f32;
        let view = Vec3A::new(0.8, 0.55, 1.2).normalize();
        let d = framing_distance(lo, hi, view, fov, aspect);
        Camera::look_at(center + d * view, center, Vec3A::Y, fov)
    }
}

/// How far from the centre of the box `lo..hi`, along `view` (unit, from the centre towards the
/// eye), a camera with vertical field of view `fov` degrees sees all eight corners within the
/// middle 1/1.08 of an image of `aspect`, both ways. Fitting the corners rather than the
/// bounding sphere frames flat models as well as round ones: a 1M-triangle height field filled
/// 11% of a 640 × 480 frame inside its bounding sphere.
fn framing_distance(lo: Vec3A, hi: Vec3A, view: Vec3A, fov: f32, aspect: f32) -> f32 {
    let center = (lo + hi) * 0.5;
    let forward = -view;
    let right = forward.cross(Vec3A::Y).normalize();
    let up = right.cross(forward);
    let tan_v = (fov.to_radians() * 0.5).tan() / 1.08;
    let tan_h = tan_v * if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
    let size = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let mut d = 0.0f32;
    for c in crate::geometry::box_corners(lo, hi) {
        let r = c - center;
        // The corner's depth in front of the eye is `d - r·view`; it fits when its offsets
        // across the view are at most `tan` times that depth.
        let need = (r.dot(right).abs() / tan_h).max(r.dot(up).abs() / tan_v);
        d = d.max(r.dot(view) + need);
    }
    // Never inside the box, whatever its shape.
    d.max(size)
}
