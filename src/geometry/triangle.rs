//! Watertight triangles (Woop, Benthin and Wald 2013) and the per-ray shear they share.

use super::ray::{Ray, ShapeHit};
use glam::{Vec3, Vec3A, Vec3Swizzles};

/// A triangle by its three vertices; the outward (geometric) normal is `(p1 - p0) × (p2 - p0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
}

/// What a ray-triangle test needs of the ray, computed once per ray (Woop et al., section 3).
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

impl WatertightRay {
    pub fn new(dir: Vec3A) -> Self {
        let kz = Self::dominant_axis(dir);
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // `dir` as (d[kx], d[ky], d[kz]) by a shuffle: indexed by the run-time `kx`, the lanes
        // went through memory.
        let mut p = match kz {
            0 => dir.yzx(),
            1 => dir.zxy(),
            _ => dir,
        };
        // Keep the winding: swapping x and y when the dominant component is negative.
        if p.z < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
            p = p.yxz();
        }
        // The three quotients in one vector division (each lane exactly the scalar quotient).
        let q = p.with_z(1.0) / Vec3A::splat(p.z);
        WatertightRay { kx, ky, sx: q.x, sy: q.y, sz: q.z }
    }

    /// `kz`, the axis of the direction's largest component, a tie going to the later axis.
    #[inline(always)]
    pub(crate) fn dominant_axis(dir: Vec3A) -> usize {
        let a = dir.abs();
        if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        }
    }
}

/// The triangle test for one of the six axis orders `(kx, ky, kz)` a ray can have, the order fixed
/// at compile time: each arm reads vector lanes directly, where a runtime index made the vertices
/// go through memory.
macro_rules! by_axis_order {
    ($w:expr, $f:ident, $($arg:expr),*) => {
        match ($w.kx, $w.ky) {
            (1, 2) => $f::<1, 2, 0>($($arg),*),
            (2, 1) => $f::<2, 1, 0>($($arg),*),
            (2, 0) => $f::<2, 0, 1>($($arg),*),
            (0, 2) => $f::<0, 2, 1>($($arg),*),
            (0, 1) => $f::<0, 1, 2>($($arg),*),
            _ => $f::<1, 0, 2>($($arg),*),
        }
    };
}
pub(crate) use by_axis_order;

impl Triangle {
    /// The vertices are kept as `Vec3` (12 bytes, not `Vec3A`'s 16): that keeps a `Shape` at 48
    /// bytes instead of 64, a quarter less memory per triangle to hold and to stream through
    /// traversal.
    pub fn new(p0: Vec3A, p1: Vec3A, p2: Vec3A) -> Self {
        Triangle { p: [p0.into(), p1.into(), p2.into()] }
    }

    /// The three vertices.
    #[inline(always)]
    pub fn vertices(&self) -> [Vec3A; 3] {
        self.p.map(Vec3A::from)
    }

    /// The unnormalised geometric normal `(p1 - p0) × (p2 - p0)` (its length is twice the area).
    #[inline]
    pub fn cross(&self) -> Vec3A {
        let [p0, p1, p2] = self.vertices();
        (p1 - p0).cross(p2 - p0)
    }

    /// True when the triangle has no area or a non-finite vertex: such a triangle is never built.
    pub fn is_degenerate(&self) -> bool {
        let n = self.cross();
        !(self.p.iter().all(|p| p.is_finite()) && n.is_finite() && n.length_squared() > 0.0)
    }

    /// Watertight ray-triangle intersection: Woop, Benthin and Wald, "Watertight Ray/Triangle
    /// Intersection", JCGT 2(1), 2013. The vertices are sheared into the ray's frame so that the
    /// edge tests are 2D cross products computed identically for both triangles sharing an edge;
    /// a ray through a shared edge or vertex can never slip between them. Two-sided.
    #[inline]
    pub fn intersect(&self, ray: &Ray, w: &WatertightRay) -> Option<ShapeHit> {
        by_axis_order!(w, woop, self, ray, w)
    }
}

/// The relative widening of the triangle test's interval check before the division: 2^-16,
/// far above the few units of roundoff (about 2e-7) between `t·det` compared undivided and the
/// divided `t`, so that the check never decides what the final `t > tmin && t < tmax` would not.
pub(crate) const INTERVAL_SLACK: f32 = 1.0 / 65536.0;

/// [`Triangle::intersect`] for the axis order `(KX, KY, KZ)` of `w`.
#[inline(always)]
pub(crate) fn woop<const KX: usize, const KY: usize, const KZ: usize>(
    t: &Triangle,
    ray: &Ray,
    w: &WatertightRay,
) -> Option<ShapeHit> {
    let [p0, p1, p2] = t.vertices();
    let (a, b, c) = (p0 - ray.origin, p1 - ray.origin, p2 - ray.origin);
    let (kx, ky, kz) = (KX, KY, KZ);
    let ax = a[kx] - w.sx * a[kz];
    let ay = a[ky] - w.sy * a[kz];
    let bx = b[kx] - w.sx * b[kz];
    let by = b[ky] - w.sy * b[kz];
    let cx = c[kx] - w.sx * c[kz];
    let cy = c[ky] - w.sy * c[kz];
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut wt = bx * ay - by * ax;
    let mut on_edge = false;
    // On an edge in single precision: fall back to double, as the paper prescribes.
    if u == 0.0 || v == 0.0 || wt == 0.0 {
        let (ax, ay, bx, by, cx, cy) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        u = (cx * by - cy * bx) as f32;
        v = (ax * cy - ay * cx) as f32;
        wt = (bx * ay - by * ax) as f32;
        on_edge = u == 0.0 || v == 0.0 || wt == 0.0;
    }
    if (u < 0.0 || v < 0.0 || wt < 0.0) && (u > 0.0 || v > 0.0 || wt > 0.0) {
        return None;
    }
    let det = u + v + wt;
    if det == 0.0 {
        return None;
    }
    // Exactly on an edge (or a vertex) the paper's test accepts every triangle that shares
    // it; a tie rule gives the hit to exactly one, so that a transparent shadow ray through a
    // shared edge counts the surface once. The rule is the rasterisers' top-left rule in the
    // ray's sheared plane: a zero edge function belongs to the triangle when the edge, walked
    // with that triangle's interior on its left, points up (or exactly left). The neighbour
    // across the edge walks it the other way, so exactly one of the two owns it, whatever the
    // windings. U, V and W are the edge functions of C→B, A→C and B→A.
    if on_edge {
        let owns = |(px, py): (f32, f32), (qx, qy): (f32, f32)| {
            let (dx, dy) = if det > 0.0 { (qx - px, qy - py) } else { (px - qx, py - qy) };
            dy > 0.0 || (dy == 0.0 && dx < 0.0)
        };
        let (pa, pb, pc) = ((ax, ay), (bx, by), (cx, cy));
        if (u == 0.0 && !owns(pc, pb)) || (v == 0.0 && !owns(pa, pc)) || (wt == 0.0 && !owns(pb, pa)) {
            return None;
        }
    }
    let az = w.sz * a[kz];
    let bz = w.sz * b[kz];
    let cz = w.sz * c[kz];
    let t_scaled = u * az + v * bz + wt * cz;
    // Compare t·det against the interval without dividing first (sign of det decides the sense),
    // widened by `INTERVAL_SLACK` so that it only turns away what the final test on the divided
    // `t` would turn away too. Compared exactly, as the paper does, `t·det >= tmax·det` could
    // reject a hit whose rounded `t` is below `tmax`: then which of two triangles a ray meets
    // 1 ulp apart was found depended on the order they were tested in (found by a brute-force
    // comparison through shared vertices).
    let (lo, hi) = (ray.tmin * det * (1.0 - INTERVAL_SLACK), ray.tmax * det * (1.0 + INTERVAL_SLACK));
    if det > 0.0 {
        if t_scaled <= lo || t_scaled >= hi {
            return None;
        }
    } else if t_scaled >= lo || t_scaled <= hi {
        return None;
    }
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    (t > ray.tmin && t < ray.tmax).then_some(ShapeHit { t, b1: v * inv, b2: wt * inv })
}

impl Triangle {
    /// The point with barycentric weights `(1 - b1 - b2, b1, b2)`: more accurate than `o + t·d`,
    /// which matters for offsetting spawned rays.
    #[inline]
    pub fn point_at(&self, b1: f32, b2: f32) -> Vec3A {
        let b0 = 1.0 - b1 - b2;
        let [p0, p1, p2] = self.vertices();
        b0 * p0 + b1 * p1 + b2 * p2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

    #[test]
    fn triangle_hit_and_barycentrics() {
        let t = Triangle::new(vec3a(0.0, 0.0, -1.0), vec3a(1.0, 0.0, -1.0), vec3a(0.0, 1.0, -1.0));
        let d = vec3a(0.0, 0.0, -1.0);
        let r = Ray::new(vec3a(0.25, 0.5, 0.0), d);
        let h = t.intersect(&r, &WatertightRay::new(d)).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!((h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.5).abs() < 1e-6);
        let r = Ray::new(vec3a(0.75, 0.5, 0.0), d);
        assert!(t.intersect(&r, &WatertightRay::new(d)).is_none());
    }
}
