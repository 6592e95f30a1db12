//! The pinhole camera of the scene file.

use glam::Vec3A;

/// A pinhole camera: `forward = normalize(look_at - eye)`, `right = normalize(forward × up)`,
/// `up' = right × forward`; the vertical field of view is `fov`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3A,
    pub forward: Vec3A,
    pub right: Vec3A,
    pub up: Vec3A,
    /// `tan(fov/2)`.
    pub tan_half_fov: f32,
}

impl Camera {
    /// `None` when the frame is undefined: `eye == look_at`, `up` zero or parallel to the view, or
    /// a non-finite result. `fov` is in degrees.
    pub fn look_at(eye: Vec3A, look_at: Vec3A, up: Vec3A, fov_deg: f32) -> Option<Camera> {
        let forward = (look_at - eye).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        let tan_half_fov = (fov_deg.to_radians() * 0.5).tan();
        let cam = Camera { eye, forward, right, up, tan_half_fov };
        (tan_half_fov.is_finite() && tan_half_fov > 0.0).then_some(cam)
    }

    /// The unit direction through the image point `(px, py)` in pixel units (x right, y down, the
    /// pixel `(x, y)` spanning `[x, x+1) × [y, y+1)`) of a `width × height` image:
    /// `u = (2·px/W - 1)·tan(fov/2)·W/H`, `v = (1 - 2·py/H)·tan(fov/2)`,
    /// `dir = normalize(forward + u·right + v·up')`. The pixel centre is `(x + 0.5, y + 0.5)`.
    #[inline]
    pub fn direction(&self, px: f32, py: f32, width: u32, height: u32) -> Vec3A {
        let (w, h) = (width as f32, height as f32);
        let u = (2.0 * px / w - 1.0) * self.tan_half_fov * w / h;
        let v = (1.0 - 2.0 * py / h) * self.tan_half_fov;
        (self.forward + u * self.right + v * self.up).normalize()
    }
}
