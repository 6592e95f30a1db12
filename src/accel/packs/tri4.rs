//! Four triangles at once: their vertices as structure of arrays, and Woop's watertight test run
//! on the four in the lanes of glam's `Vec4` (SSE2 on x86-64, the portable baseline).
//!
//! Why: a BVH leaf holds up to eight primitives, and testing its triangles one at a time was a
//! quarter to a third of a triangle scene's render (perf, SPD gears and teapot). Embree tests four
//! triangles per step from the same kind of layout (Wald et al., "Embree: A Kernel Framework for
//! Efficient CPU Ray Tracing", ACM TOG 33(4), 2014, section 4).
//!
//! Exactness: every lane performs the operations of the scalar test
//! ([`crate::geometry::Triangle::intersect`]) in the same order on the same `f32` values, with no
//! fused multiply-add, so each lane's `u, v, w`, determinant and scaled distance are the scalar
//! test's bit for bit. What the lanes cannot do alike is left to the scalar test itself: a lane
//! with an edge function exactly zero (its double-precision retry and tie rule) is reported as an
//! `edge` lane, for the caller to test alone. A lane's hit is also checked again by the caller
//! against the interval as it shrinks ([`Lanes::accept`]), so that a leaf's triangles are decided
//! exactly as the scalar test decided them one after another.

use crate::geometry::{woop, Ray, ShapeHit, Triangle, WatertightRay, INTERVAL_SLACK};
use glam::{Vec3, Vec4};

/// Lane `k` of `v`. Read through an array: glam's `Vec4` index by a variable is a `match`, which
/// compiled to a jump table, an indirect branch that mispredicts (valgrind's branch simulation:
/// a fifth of them, in the reads of the hit lane and of the triangle rebuilt for shading).
#[inline(always)]
pub(crate) fn lane(v: Vec4, k: usize) -> f32 {
    v.to_array()[k]
}

/// Four triangles: `p[vertex][axis]`, lane `k` for triangle `k`. Unused lanes hold zeros and are
/// masked off by the caller's lane count. 144 bytes, 36 a triangle, as the scalar triangle's.
#[derive(Clone, Copy, Debug)]
pub struct Tri4 {
    p: [[Vec4; 3]; 3],
}

/// What one test of a pack found: lanes that hit within the interval it was given, lanes to test
/// alone with the scalar test, and each lane's scaled distance and determinant.
#[derive(Clone, Copy, Debug)]
pub struct Lanes {
    /// Lanes that hit inside the interval the test was given.
    pub hits: u32,
    /// Lanes exactly on an edge in single precision: the scalar test decides them.
    pub edge: u32,
    t_scaled: Vec4,
    det: Vec4,
    t: Vec4,
    b1: Vec4,
    b2: Vec4,
}

impl Tri4 {
    /// Up to four triangles, lane `k` holding `tris[k]`.
    pub fn new(tris: &[Triangle]) -> Tri4 {
        let mut p = [[Vec4::ZERO; 3]; 3];
        for (lane, t) in tris.iter().take(4).enumerate() {
            for (vertex, v) in t.p.iter().enumerate() {
                for axis in 0..3 {
                    p[vertex][axis][lane] = v[axis];
                }
            }
        }
        Tri4 { p }
    }

    /// The triangle of lane `lane` (0..4), exactly as it was given.
    pub fn triangle(&self, lane: usize) -> Triangle {
        let v = |vertex: usize| {
            let q = &self.p[vertex];
            Vec3::new(self::lane(q[0], lane), self::lane(q[1], lane), self::lane(q[2], lane))
        };
        Triangle { p: [v(0), v(1), v(2)] }
    }

    /// The scalar test of lane `lane`, for the lanes [`Lanes::edge`] names.
    #[inline]
    pub fn intersect_lane<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        lane: usize,
        ray: &Ray,
        w: &WatertightRay,
    ) -> Option<ShapeHit> {
        woop::<KX, KY, KZ>(&self.triangle(lane), ray, w)
    }

    /// Woop's test on the lanes in `mask` for the ray's interval `(tmin, tmax)`, the axis order
    /// `(KX, KY, KZ)` of `w`: each step below is the scalar test's, lane for lane.
    #[inline(always)]
    pub fn intersect<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        ray: &Ray,
        w: &WatertightRay,
        mask: u32,
    ) -> Lanes {
        let o = ray.origin;
        let rel = |vertex: usize, axis: usize| self.p[vertex][axis] - Vec4::splat(o[axis]);
        let (akx, aky, akz) = (rel(0, KX), rel(0, KY), rel(0, KZ));
        let (bkx, bky, bkz) = (rel(1, KX), rel(1, KY), rel(1, KZ));
        let (ckx, cky, ckz) = (rel(2, KX), rel(2, KY), rel(2, KZ));
        let (sx, sy, sz) = (Vec4::splat(w.sx), Vec4::splat(w.sy), Vec4::splat(w.sz));
        let ax = akx - sx * akz;
        let ay = aky - sy * akz;
        let bx = bkx - sx * bkz;
        let by = bky - sy * bkz;
        let cx = ckx - sx * ckz;
        let cy = cky - sy * ckz;
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let wt = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let edge = (u.cmpeq(zero) | v.cmpeq(zero) | wt.cmpeq(zero)).bitmask() & mask;
        let mixed = (u.cmplt(zero) | v.cmplt(zero) | wt.cmplt(zero))
            & (u.cmpgt(zero) | v.cmpgt(zero) | wt.cmpgt(zero));
        let open = !mixed.bitmask() & mask & !edge;
        if open == 0 {
            // No lane can hit (each misses an edge, or is on one, or is unused): the scalar test
            // stops here too, before the determinant, the distance and the division.
            return Lanes { hits: 0, edge, t_scaled: zero, det: zero, t: zero, b1: zero, b2: zero };
        }
        let det = u + v + wt;
        let az = sz * akz;
        let bz = sz * bkz;
        let cz = sz * ckz;
        let t_scaled = u * az + v * bz + wt * cz;
        let (tmin, tmax) = (Vec4::splat(ray.tmin), Vec4::splat(ray.tmax));
        let (lo, hi) = (tmin * det * (1.0 - INTERVAL_SLACK), tmax * det * (1.0 + INTERVAL_SLACK));
        // det > 0: inside when t·det lies in (tmin·det, tmax·det), widened as the scalar test
        // widens it; det < 0: the sense turns round; det = 0 (or NaN): neither.
        let inside = (det.cmpgt(zero) & t_scaled.cmpgt(lo) & t_scaled.cmplt(hi))
            | (det.cmplt(zero) & t_scaled.cmplt(lo) & t_scaled.cmpgt(hi));
        let inv = Vec4::ONE / det;
        let t = t_scaled * inv;
        let within = t.cmpgt(tmin) & t.cmplt(tmax);
        let hits = (inside & within).bitmask() & open;
        Lanes { hits, edge, t_scaled, det, t, b1: v * inv, b2: wt * inv }
    }
}

impl Lanes {
    /// Lane `lane`'s hit (a lane of `hits`) checked again against `(tmin, tmax)`, an interval
    /// inside the one the test was given: exactly the scalar test's interval checks on the same
    /// values, so the answer is the scalar test's for that interval.
    #[inline(always)]
    pub fn accept(&self, lane: usize, tmin: f32, tmax: f32) -> Option<ShapeHit> {
        let (ts, det) = (self::lane(self.t_scaled, lane), self::lane(self.det, lane));
        let (lo, hi) = (tmin * det * (1.0 - INTERVAL_SLACK), tmax * det * (1.0 + INTERVAL_SLACK));
        if det > 0.0 {
            if ts <= lo || ts >= hi {
                return None;
            }
        } else if ts >= lo || ts <= hi {
            return None;
        }
        let t = self::lane(self.t, lane);
        (t > tmin && t < tmax).then_some(self.hit(lane))
    }

    /// The hit of lane `lane` as the test found it (a lane of `hits`).
    #[inline(always)]
    pub fn hit(&self, lane: usize) -> ShapeHit {
        ShapeHit { t: self::lane(self.t, lane), b1: self::lane(self.b1, lane), b2: self::lane(self.b2, lane) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use glam::Vec3A;

    /// Each lane answers as the scalar test, bit for bit: random triangles, triangles sharing
    /// edges and vertices (hit through their edges, where the edge lanes go to the scalar test),
    /// axis-aligned rays, and intervals that cut hits off at either end.
    #[test]
    fn lanes_match_the_scalar_test() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut edges = 0;
        let mut hits = 0;
        for case in 0..20_000 {
            // A fan around a shared vertex, or four random triangles.
            let tris: Vec<Triangle> = if case % 2 == 0 {
                let c = rng.v(2.0);
                let q: Vec<Vec3A> = (0..5).map(|_| c + rng.v(1.0)).collect();
                (0..4).map(|k| Triangle::new(c, q[k], q[k + 1])).collect()
            } else {
                (0..4).map(|_| Triangle::new(rng.v(2.0), rng.v(2.0), rng.v(2.0))).collect()
            };
            let lanes = 1 + case % 4;
            let pack = Tri4::new(&tris[..lanes]);
            let origin = rng.v(8.0);
            // Aim at a vertex, a point on an edge, or anywhere near.
            let t0 = &tris[case % lanes];
            let target = match case % 3 {
                0 => Vec3A::from(t0.p[1]),
                1 => (Vec3A::from(t0.p[0]) + Vec3A::from(t0.p[1])) * 0.5,
                _ => rng.v(2.0),
            };
            let mut dir = (target - origin).normalize();
            if case % 17 == 0 {
                dir = Vec3A::X * dir.x.signum();
            }
            let mut ray = Ray::new(origin, dir);
            if case % 5 == 0 {
                ray.tmax = rng.f() * 10.0;
                ray.tmin = rng.f() * 0.5;
            }
            let w = WatertightRay::new(dir);
            let got = crate::geometry::by_axis_order!(w, check, &pack, &ray, &w, lanes);
            for (lane, t) in tris[..lanes].iter().enumerate() {
                assert_eq!(pack.triangle(lane), *t);
                let want = t.intersect(&ray, &w);
                let have = got[lane];
                assert_eq!(
                    want.map(|h| [h.t, h.b1, h.b2].map(f32::to_bits)),
                    have.0.map(|h| [h.t, h.b1, h.b2].map(f32::to_bits)),
                    "case {case} lane {lane}"
                );
                edges += have.1 as usize;
                hits += want.is_some() as usize;
            }
        }
        // The cases reached what they were written for.
        assert!(edges > 100 && hits > 5_000, "edges {edges}, hits {hits}");
    }

    /// Lane by lane: the pack's answer (a hit lane, or the scalar test for an edge lane) and
    /// whether it was an edge lane.
    fn check<const KX: usize, const KY: usize, const KZ: usize>(
        pack: &Tri4,
        ray: &Ray,
        w: &WatertightRay,
        lanes: usize,
    ) -> Vec<(Option<ShapeHit>, bool)> {
        let l = pack.intersect::<KX, KY, KZ>(ray, w, (1 << lanes) - 1);
        (0..lanes)
            .map(|k| {
                if l.edge & (1 << k) != 0 {
                    (pack.intersect_lane::<KX, KY, KZ>(k, ray, w), true)
                } else if l.hits & (1 << k) != 0 {
                    let a = l.accept(k, ray.tmin, ray.tmax);
                    assert_eq!(a, Some(l.hit(k)));
                    (a, false)
                } else {
                    (None, false)
                }
            })
            .collect()
    }
}
