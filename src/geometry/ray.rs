//! Rays, what a hit of a shape reports, and the offset that keeps a spawned ray off the surface it
//! starts on.
//!
//! All directions passed to the intersectors are unit vectors; they rely on it (`a = 1` in the
//! sphere quadratic). Distances `t` are therefore distances in scene units.

use glam::Vec3A;

/// A ray: origin, unit direction, and the open interval `(tmin, tmax)` of accepted distances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3A, dir: Vec3A) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax: f32::INFINITY }
    }

    pub fn segment(origin: Vec3A, dir: Vec3A, tmax: f32) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax }
    }

    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + t * self.dir
    }

    /// A ray that can be traced: finite origin and direction, a non-empty interval.
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.dir.is_finite() && self.dir != Vec3A::ZERO && self.tmin < self.tmax
    }
}

/// (triangles; zero for spheres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

/// Moves a point off a surface along the geometric normal `n` (pointing to the side the new ray
/// leaves into), by a few hundred units in the last place of each coordinate, so that the spawned
/// ray cannot re-hit the surface it starts on through rounding of the hit point.
///
/// Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing Gems
/// ch. 6 (2019): integer ULP offsets far from the origin, a small absolute offset near it.
pub fn offset_ray_origin(p: Vec3A, n: Vec3A) -> Vec3A {
    #[cfg(target_arch = "x86_64")]
    {
        offset_ray_origin_sse2(p, n)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        offset_ray_origin_scalar(p, n)
    }
}

const OFFSET_ORIGIN: f32 = 1.0 / 32.0;
const OFFSET_FLOAT_SCALE: f32 = 1.0 / 65536.0;
const OFFSET_INT_SCALE: f32 = 256.0;

/// [`offset_ray_origin`] a coordinate at a time, as the paper writes it.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn offset_ray_origin_scalar(p: Vec3A, n: Vec3A) -> Vec3A {
    let of_i = (OFFSET_INT_SCALE * n).to_array().map(|c| c as i32);
    let pa = p.to_array();
    let mut out = [0.0f32; 3];
    for k in 0..3 {
        let bits = pa[k].to_bits() as i32;
        let moved = f32::from_bits(
            (if pa[k] < 0.0 { bits.wrapping_sub(of_i[k]) } else { bits.wrapping_add(of_i[k]) }) as u32,
        );
        out[k] = if pa[k].abs() < OFFSET_ORIGIN { pa[k] + OFFSET_FLOAT_SCALE * n[k] } else { moved };
    }
    Vec3A::from_array(out)
}

/// [`offset_ray_origin_scalar`] in the three lanes of one SSE2 register: the same bits for every
/// `p` and for every `n` whose coordinates are NaN or within ±2^23 (a unit normal's are). Why: the
/// scalar `as i32` of each coordinate is saturating and NaN-checked, a branchy sequence each;
/// here it is one conversion instruction for all three.
#[cfg(target_arch = "x86_64")]
fn offset_ray_origin_sse2(p: Vec3A, n: Vec3A) -> Vec3A {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of every x86_64 CPU (the target's baseline); plain register arithmetic.
    unsafe {
        let (p, n) = (__m128::from(p), __m128::from(n));
        let scaled = _mm_mul_ps(_mm_set1_ps(OFFSET_INT_SCALE), n);
        // Truncated toward zero as `as i32` does; a NaN lane gives 0, as `as i32` does.
        let of_i = _mm_and_si128(_mm_cvttps_epi32(scaled), _mm_castps_si128(_mm_cmpord_ps(scaled, scaled)));
        // bits ± of_i: minus where p < 0, as (of_i ^ m) - m with m all ones there.
        let m = _mm_castps_si128(_mm_cmplt_ps(p, _mm_setzero_ps()));
        let step = _mm_sub_epi32(_mm_xor_si128(of_i, m), m);
        let moved = _mm_castsi128_ps(_mm_add_epi32(_mm_castps_si128(p), step));
        let near = _mm_add_ps(p, _mm_mul_ps(_mm_set1_ps(OFFSET_FLOAT_SCALE), n));
        let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), p);
        let small = _mm_cmplt_ps(abs, _mm_set1_ps(OFFSET_ORIGIN));
        Vec3A::from(_mm_or_ps(_mm_and_ps(small, near), _mm_andnot_ps(small, moved)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

    #[test]
    fn offset_origin_lanes_equal_the_scalar_form() {
        // Coordinates of every kind: zeros, tiny, near the 1/32 threshold on both sides, large,
        // negative, subnormal, infinite, NaN; and normals' coordinates across [-1, 1] and NaN.
        let mut rng = crate::test_rng::Rng(0x9e37_79b9_7f4a_7c15);
        let specials = [
            0.0f32,
            -0.0,
            1.0 / 32.0,
            -1.0 / 32.0,
            f32::from_bits((1.0f32 / 32.0).to_bits() - 1),
            1e-40,
            -1e-40,
            3.5,
            -1234.5,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let pick = |rng: &mut crate::test_rng::Rng, normal: bool| {
            let u = rng.f();
            match (rng.f() * 4.0) as u32 {
                0 if !normal => specials[(u * specials.len() as f32) as usize % specials.len()],
                0 => [f32::NAN, -0.0, 0.0, 1.0, -1.0][(u * 5.0) as usize % 5],
                1 if !normal => (u - 0.5) * 0.1,
                _ if normal => 2.0 * u - 1.0,
                _ => (u - 0.5) * 2e4,
            }
        };
        for _ in 0..200_000 {
            let p = Vec3A::new(pick(&mut rng, false), pick(&mut rng, false), pick(&mut rng, false));
            let n = Vec3A::new(pick(&mut rng, true), pick(&mut rng, true), pick(&mut rng, true));
            let (a, b) = (offset_ray_origin(p, n), offset_ray_origin_scalar(p, n));
            let bits = |v: Vec3A| v.to_array().map(f32::to_bits);
            assert_eq!(bits(a), bits(b), "p {p} n {n}");
        }
    }

    #[test]
    fn offset_moves_along_normal() {
        for p in [vec3a(0.0, 0.0, 0.0), vec3a(100.0, -3.0, 7.0), vec3a(-1e4, 1e4, 0.5)] {
            let n = vec3a(0.0, 1.0, 0.0);
            let q = offset_ray_origin(p, n);
            assert!(q.y > p.y);
            assert_eq!(q.x, p.x);
        }
    }
}
