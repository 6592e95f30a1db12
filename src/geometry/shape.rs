//! The closed set of shapes a scene is made of, and their bounds.

use super::cone::Cone;
use super::ray::{Ray, ShapeHit};
use super::sphere::Sphere;
use super::triangle::{by_axis_order, woop, Triangle, WatertightRay};
use glam::Vec3A;

/// The eight corners of the box `lo..hi`: corner `k` takes `hi` on the axes whose bit is set in
/// `k` (x bit 0, y bit 1, z bit 2).
pub fn box_corners(lo: Vec3A, hi: Vec3A) -> [Vec3A; 8] {
    std::array::from_fn(|k| {
        Vec3A::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// A shape of the scene. A closed set, so an enum with the data inline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Triangle(Triangle),
    Cone(Cone),
}

impl Shape {
    /// The axis-aligned bounds of the shape.
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        match self {
            Shape::Sphere(s) => (s.center - Vec3A::splat(s.radius), s.center + Vec3A::splat(s.radius)),
            Shape::Triangle(t) => {
                let [p0, p1, p2] = t.vertices();
                (p0.min(p1).min(p2), p0.max(p1).max(p2))
            }
            Shape::Cone(c) => c.bounds(),
        }
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, w: &WatertightRay) -> Option<ShapeHit> {
        by_axis_order!(w, intersect_in_order, self, ray, w)
    }

    /// How many times the ray crosses the shape's surface within `(tmin, tmax)`: a triangle's
    /// hit once, a sphere or an open cone up to twice. What a shadow ray multiplies `kt` by.
    #[inline]
    pub fn crossings(&self, ray: &Ray, w: &WatertightRay) -> u32 {
        match self {
            Shape::Triangle(_) => u32::from(self.intersect(ray, w).is_some()),
            Shape::Sphere(s) => s.crossings(ray),
            Shape::Cone(c) => {
                if c.misses_bound(ray) {
                    0
                } else {
                    c.crossings(ray)
                }
            }
        }
    }
}

/// [`Shape::intersect`] with the axis order `(KX, KY, KZ)` of `w` fixed at compile time, for a
/// traversal that picks the order once per ray (`by_axis_order!` around the whole traversal): the
/// triangle test then inlines into the leaf loop, with no call and no order branch per triangle.
#[inline(always)]
pub fn intersect_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    shape: &Shape,
    ray: &Ray,
    w: &WatertightRay,
) -> Option<ShapeHit> {
    match shape {
        Shape::Triangle(t) => woop::<KX, KY, KZ>(t, ray, w),
        Shape::Sphere(s) => s.intersect(ray),
        Shape::Cone(c) => c.intersect(ray),
    }
}
