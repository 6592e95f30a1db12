//! Four spheres at once: centres and radii as structure of arrays, and the sphere test run on the
//! four in the lanes of glam's `Vec4`, as `tri4` does for triangles.
//!
//! Why: the SPD scenes balls, rings and tree are mostly spheres (7,381; 4,200; 4,095 of them), and
//! their leaves tested them one at a time.
//!
//! Exactness: every lane performs the operations of [`crate::geometry::Sphere::intersect`] in the
//! same order on the same `f32` values (glam's `Vec3A::dot` adds `(x·x' + y·y') + z·z'`, and so do
//! the lanes; no fused multiply-add), so each lane's distance is the scalar test's bit for bit. The
//! distance a lane finds does not depend on the interval's far end, so a caller that takes the
//! lanes in order and checks each against the interval as it shrinks ([`Lanes::accept`]) decides
//! them exactly as the scalar test did one after another.

use super::tri4::lane as lane_of;
use crate::geometry::{Ray, ShapeHit, Sphere};
use glam::{Vec3A, Vec4};

/// Four spheres: centre coordinates and radii, lane `k` for sphere `k`, and which are seen from
/// inside only. Unused lanes hold zeros and are masked off by the caller's lane count. 80 bytes,
/// 20 a sphere (a `Shape` holding one is 48).
#[derive(Clone, Copy, Debug)]
pub struct Sphere4 {
    c: [Vec4; 3],
    r: Vec4,
    /// Lane `k` 1 when sphere `k` is seen from inside only, else 0.
    inside_only: Vec4,
}

/// What one test of a pack found: lanes that hit inside the interval the test was given, and each
/// lane's distance.
#[derive(Clone, Copy, Debug)]
pub struct Lanes {
    pub hits: u32,
    t: Vec4,
}

impl Sphere4 {
    /// Up to four spheres, lane `k` holding `spheres[k]`.
    pub fn new(spheres: &[Sphere]) -> Sphere4 {
        let mut p = Sphere4 { c: [Vec4::ZERO; 3], r: Vec4::ZERO, inside_only: Vec4::ZERO };
        for (lane, s) in spheres.iter().take(4).enumerate() {
            for axis in 0..3 {
                p.c[axis][lane] = s.center[axis];
            }
            p.r[lane] = s.radius;
            p.inside_only[lane] = if s.inside_only { 1.0 } else { 0.0 };
        }
        p
    }

    /// The sphere of lane `lane` (0..4), exactly as it was given.
    pub fn sphere(&self, lane: usize) -> Sphere {
        Sphere {
            center: Vec3A::new(lane_of(self.c[0], lane), lane_of(self.c[1], lane), lane_of(self.c[2], lane)),
            radius: lane_of(self.r, lane),
            inside_only: lane_of(self.inside_only, lane) != 0.0,
        }
    }

    /// The sphere test on the lanes in `mask` for the ray's interval `(tmin, tmax)`: each step below
    /// is the scalar test's, lane for lane.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, mask: u32) -> Lanes {
        let (o, d) = (ray.origin, ray.dir);
        let f = [0, 1, 2].map(|k| Vec4::splat(o[k]) - self.c[k]);
        let d = [0, 1, 2].map(|k| Vec4::splat(d[k]));
        let dot = |a: &[Vec4; 3], b: &[Vec4; 3]| (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2];
        let b = -dot(&f, &d);
        let l = [0, 1, 2].map(|k| f[k] + b * d[k]);
        let r2 = self.r * self.r;
        let disc = r2 - dot(&l, &l);
        let missed = disc.cmplt(Vec4::ZERO);
        // Most rays that reach a leaf miss all its spheres: then no square root, no division.
        if missed.bitmask() & mask == mask {
            return Lanes { hits: 0, t: Vec4::ZERO };
        }
        let c = dot(&f, &f) - r2;
        let q = b + b.signum() * disc.sqrt();
        let a = c / q;
        let ordered = a.cmplt(q);
        let (t0, t1) = (Vec4::select(ordered, a, q), Vec4::select(ordered, q, a));
        let zero = q.cmpeq(Vec4::ZERO);
        let (t0, t1) = (Vec4::select(zero, Vec4::ZERO, t0), Vec4::select(zero, Vec4::ZERO, t1));
        // Seen from inside only, the visible root is the far one, where the ray leaves the sphere.
        let tmin = Vec4::splat(ray.tmin);
        let near_ok = t0.cmpgt(tmin) & self.inside_only.cmpeq(Vec4::ZERO);
        let t = Vec4::select(near_ok, t0, t1);
        let within = t.cmpgt(tmin) & t.cmplt(Vec4::splat(ray.tmax));
        Lanes { hits: within.bitmask() & !missed.bitmask() & mask, t }
    }
}

impl Lanes {
    /// Lane `lane`'s hit (a lane of `hits`) checked again against `(tmin, tmax)`, an interval
    /// inside the one the test was given: the scalar test's answer for that interval.
    #[inline(always)]
    pub fn accept(&self, lane: usize, tmin: f32, tmax: f32) -> Option<ShapeHit> {
        let t = lane_of(self.t, lane);
        (t > tmin && t < tmax).then_some(ShapeHit { t, b1: 0.0, b2: 0.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    /// Each lane answers as the scalar test, bit for bit: spheres at scales 1e-3 to 1e3, rays
    /// from outside and from inside (refracted rays), grazing rays, inside-only spheres, and
    /// intervals that cut hits off at either end.
    #[test]
    fn lanes_match_the_scalar_test() {
        let mut rng = Rng(0x853c_49e6_748f_ea9b);
        let mut hits = 0;
        for case in 0..40_000 {
            let scale = 10f32.powf(rng.f() * 6.0 - 3.0);
            let spheres: Vec<Sphere> = (0..4)
                .map(|_| {
                    let mut s = Sphere::new(rng.v(4.0 * scale), (0.05 + rng.f()) * scale);
                    s.inside_only = rng.f() < 0.2;
                    s
                })
                .collect();
            let lanes = 1 + case % 4;
            let pack = Sphere4::new(&spheres[..lanes]);
            let s0 = spheres[case % lanes];
            // From outside, from the centre, from on the surface; aimed at the centre, at a point
            // just inside or outside the rim, or anywhere.
            let origin = match case % 3 {
                0 => rng.v(20.0 * scale),
                1 => s0.center,
                _ => s0.center + rng.v(1.0).normalize_or(Vec3A::X) * s0.radius,
            };
            let aim = match case % 4 {
                0 => s0.center,
                1 => {
                    s0.center + rng.v(1.0).normalize_or(Vec3A::Y) * s0.radius * (1.0 + (rng.f() - 0.5) * 1e-3)
                }
                _ => rng.v(8.0 * scale),
            };
            let Some(dir) = (aim - origin).try_normalize() else { continue };
            let mut ray = Ray::new(origin, dir);
            if case % 5 == 0 {
                ray.tmin = rng.f() * scale;
                ray.tmax = rng.f() * 20.0 * scale;
            }
            let l = pack.intersect(&ray, (1 << lanes) - 1);
            for (lane, s) in spheres[..lanes].iter().enumerate() {
                assert_eq!(pack.sphere(lane), *s);
                let want = s.intersect(&ray).map(|h| h.t.to_bits());
                let have = (l.hits & (1 << lane) != 0)
                    .then(|| l.accept(lane, ray.tmin, ray.tmax))
                    .flatten()
                    .map(|h| h.t.to_bits());
                assert_eq!(want, have, "case {case} lane {lane}");
                hits += want.is_some() as usize;
            }
        }
        assert!(hits > 10_000, "hits {hits}");
    }
}
