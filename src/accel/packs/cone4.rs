//! Four cones' bound test at once: the cylinders around their axes that [`Cone::misses_bound`]
//! rejects rays by, as structure of arrays, tested in the lanes of glam's `Vec4`, as `sphere4`
//! tests spheres. The lanes a ray may meet go on to each cone's own double-precision solve.
//!
//! Why: thin cylinders, cut into pieces for the BVH, lie about three to a leaf, and a leaf tested
//! them one at a time, though only a quarter of the bound tests pass.
//!
//! Exactness: each lane runs [`cone_bound`], the scalar test's own arithmetic, on the same `f32`
//! values, so a lane rejects exactly the rays the scalar test rejects.

use crate::geometry::{cone_bound, Cone, Ray};
use glam::Vec4;

/// Four cones' bounds: base and axis coordinates, and the bound radius, lane `k` for cone `k`.
/// Unused lanes hold zeros and are masked off by the caller's lane count. 112 bytes.
#[derive(Clone, Copy, Debug)]
pub struct Cone4 {
    base: [Vec4; 3],
    axis: [Vec4; 3],
    r: Vec4,
}

impl Cone4 {
    /// Up to four cones, lane `k` holding `cones[k]`'s bound.
    pub fn new(cones: &[Cone]) -> Cone4 {
        let mut p = Cone4 { base: [Vec4::ZERO; 3], axis: [Vec4::ZERO; 3], r: Vec4::ZERO };
        for (lane, c) in cones.iter().take(4).enumerate() {
            for k in 0..3 {
                p.base[k][lane] = c.base[k];
                p.axis[k][lane] = c.axis[k];
            }
            p.r[lane] = c.bound_radius();
        }
        p
    }

    /// The lanes of `mask` whose cone the ray may meet: those `Cone::misses_bound` does not
    /// reject, lane for lane.
    #[inline(always)]
    pub fn may_meet(&self, ray: &Ray, mask: u32) -> u32 {
        let w = [0, 1, 2].map(|k| Vec4::splat(ray.origin[k]) - self.base[k]);
        let d = [0, 1, 2].map(|k| Vec4::splat(ray.dir[k]));
        let (gap, rhs) = cone_bound(w, d, self.axis, self.r);
        let missed = gap.cmpgt(Vec4::ZERO) & (gap * gap).cmpgt(rhs);
        mask & !missed.bitmask()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use glam::Vec3A;

    /// Every lane rejects what the scalar test rejects: cones and rays at scales 1e-3 to 1e3,
    /// rays aimed to pass each axis just inside or outside the bound radius, from on and off the
    /// surface, and rays with NaN or infinite parts (never rejected, as in the scalar test).
    #[test]
    fn lanes_match_the_scalar_test() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let (mut rejected, mut passed) = (0, 0);
        for case in 0..40_000 {
            let scale = 10f32.powf(rng.f() * 6.0 - 3.0);
            let cones: Vec<Cone> = (0..4)
                .filter_map(|_| {
                    let base = rng.v(4.0 * scale);
                    let apex = base + rng.v(2.0 * scale);
                    let r0 = (0.01 + rng.f()) * scale * 0.2;
                    let r1 = if rng.f() < 0.5 { r0 } else { rng.f() * scale * 0.2 };
                    Cone::new(base, r0, apex, r1, rng.f() < 0.2)
                })
                .collect();
            if cones.is_empty() {
                continue;
            }
            let lanes = 1 + case % cones.len();
            let pack = Cone4::new(&cones[..lanes]);
            let c0 = cones[case % lanes];
            let (base, axis) = (Vec3A::from(c0.base), Vec3A::from(c0.axis));
            let along = base + axis * c0.height * (rng.f() * 1.4 - 0.2);
            let off = axis.any_orthonormal_vector();
            let edge = along + off * c0.base_radius.max(c0.apex_radius) * (1.0 + (rng.f() - 0.5) * 4e-4);
            let origin = match case % 3 {
                0 => rng.v(20.0 * scale),
                1 => edge,
                _ => along + rng.v(scale),
            };
            let aim = match case % 3 {
                0 => edge,
                1 => edge + axis.cross(off) * scale,
                _ => rng.v(8.0 * scale),
            };
            let Some(dir) = (aim - origin).try_normalize() else { continue };
            let mut ray = Ray::new(origin, dir);
            match case % 97 {
                0 => ray.dir.x = f32::NAN,
                1 => ray.origin.y = f32::INFINITY,
                _ => {}
            }
            let got = pack.may_meet(&ray, (1 << lanes) - 1);
            for (lane, c) in cones[..lanes].iter().enumerate() {
                let want = !c.misses_bound(&ray);
                assert_eq!(got & (1 << lane) != 0, want, "case {case} lane {lane}");
                if want {
                    passed += 1;
                } else {
                    rejected += 1;
                }
            }
            // Lanes outside the mask are never reported.
            assert_eq!(pack.may_meet(&ray, 0), 0);
        }
        assert!(rejected > 10_000 && passed > 10_000, "rejected {rejected}, passed {passed}");
    }
}
