//! The analytic sphere.

use super::ray::{Ray, ShapeHit};
use glam::Vec3A;

/// A sphere, intersected analytically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3A,
    pub radius: f32,
    /// Only the inside is visible (NFF's negative radius): rays arriving from outside pass through.
    pub inside_only: bool,
}

impl Sphere {
    pub fn new(center: Vec3A, radius: f32) -> Self {
        Sphere { center, radius, inside_only: false }
    }

    /// Ray-sphere intersection, the nearest root in `(tmin, tmax)`; a ray starting inside takes the far root.
    ///
    /// Numerically careful form of Haines, Günther and Akenine-Möller, "Precision Improvements for
    /// Ray/Sphere Intersection", Ray Tracing Gems ch. 7 (2019): the discriminant is computed as
    /// `r² - |f - (f·d) d|²` (no cancellation between two large terms), and the roots as `q` and `c/q`
    /// with `q = b + sign(b) √Δ` (no cancellation between `b` and `√Δ`).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<ShapeHit> {
        let (t0, t1) = self.roots(ray)?;
        // Seen from inside only, the visible root is the far one, where the ray leaves the sphere.
        let t = if t0 > ray.tmin && !self.inside_only { t0 } else { t1 };
        (t > ray.tmin && t < ray.tmax).then_some(ShapeHit { t, b1: 0.0, b2: 0.0 })
    }

    /// The two roots along the ray, nearest first (both 0 where `q` is); `None` where the ray's
    /// line misses the sphere.
    #[inline(always)]
    fn roots(&self, ray: &Ray) -> Option<(f32, f32)> {
        let f = ray.origin - self.center;
        let b = -f.dot(ray.dir);
        let l = f + b * ray.dir;
        let r2 = self.radius * self.radius;
        let disc = r2 - l.length_squared();
        if disc < 0.0 {
            return None;
        }
        let c = f.length_squared() - r2;
        let q = b + b.signum() * disc.sqrt();
        if q == 0.0 {
            return Some((0.0, 0.0));
        }
        let (a, bb) = (c / q, q);
        Some(if a < bb { (a, bb) } else { (bb, a) })
    }

    /// How many times the ray crosses the sphere within `(tmin, tmax)`: its near and its far
    /// root each where it lies in the interval (seen from inside only, the far one alone; a ray
    /// that only touches it, once). A ray from inside crosses it once. At least 1 exactly where
    /// [`Sphere::intersect`] finds a hit: the same roots.
    pub fn crossings(&self, ray: &Ray) -> u32 {
        let Some((t0, t1)) = self.roots(ray) else { return 0 };
        let inside = |t: f32| t > ray.tmin && t < ray.tmax;
        let near = !self.inside_only && inside(t0);
        let far = inside(t1) && !(near && t1 == t0);
        u32::from(near) + u32::from(far)
    }

    /// The outward unit normal at a point on the sphere.
    #[inline]
    pub fn normal_at(&self, p: Vec3A) -> Vec3A {
        (p - self.center) / self.radius
    }

    /// Spherical texture coordinates of a point: `u` the longitude `atan2(z, x)` mapped to [0, 1),
    /// `v` the colatitude from the +y pole, mapped to [0, 1].
    pub fn uv_at(&self, p: Vec3A) -> [f32; 2] {
        let d = self.normal_at(p);
        let u = 0.5 + d.z.atan2(d.x) / std::f32::consts::TAU;
        let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
        [u.rem_euclid(1.0), v]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

    #[test]
    fn sphere_from_outside_and_inside() {
        let s = Sphere::new(vec3a(0.0, 0.0, -5.0), 1.0);
        let h = s.intersect(&Ray::new(Vec3A::ZERO, vec3a(0.0, 0.0, -1.0))).unwrap();
        assert!((h.t - 4.0).abs() < 1e-6);
        let h = s.intersect(&Ray::new(vec3a(0.0, 0.0, -5.0), vec3a(0.0, 0.0, -1.0))).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!(s.intersect(&Ray::new(Vec3A::ZERO, vec3a(0.0, 0.0, 1.0))).is_none());
    }
}
