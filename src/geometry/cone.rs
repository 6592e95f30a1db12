//! Open cones and cylinders (NFF's `c`), solved in double precision, and the pieces a long thin
//! one is cut into for the BVH.

use super::ray::{Ray, ShapeHit};
use glam::{DVec3, Vec3, Vec3A, Vec4};
use std::ops::{Add, Mul, Sub};

/// A cone or cylinder around the axis from `base` to `apex`, its radius varying linearly from
/// `base_radius` to `apex_radius` (equal for a cylinder); open ended, no caps, as NFF defines it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// `Vec3` rather than `Vec3A` here, as in `Triangle`: a `Shape` stays at 48 bytes.
    pub base: Vec3,
    /// Unit vector from `base` towards the apex.
    pub axis: Vec3,
    /// Distance from `base` to the apex along the axis.
    pub height: f32,
    pub base_radius: f32,
    pub apex_radius: f32,
    /// Only the inside is visible (NFF's negative radii).
    pub inside_only: bool,
    /// Which of the cone's `pieces` BVH items this one is (see [`Cone::piece_count`]): 0 of 1 for
    /// the whole cone, as [`Cone::new`] makes it.
    pub(crate) piece: u8,
    pub(crate) pieces: u8,
}

/// The most pieces a cone is cut into for the BVH ([`Cone::piece_count`]).
pub const MAX_PIECES: u8 = 8;
/// What a piece costs beside its box's surface area, as a share of the whole cone's box area: the
/// item the BVH holds and the test a ray makes of it. Measured on the SPD rings and tree (see
/// `piece_count`).
pub const PIECE_COST: f32 = 0.2;

impl Cone {
    /// A cone from its two end circles; `None` when the ends coincide or a radius is negative.
    pub fn new(
        base: Vec3A,
        base_radius: f32,
        apex: Vec3A,
        apex_radius: f32,
        inside_only: bool,
    ) -> Option<Self> {
        let d = apex - base;
        let height = d.length();
        let ok = height > 0.0 && height.is_finite() && base_radius >= 0.0 && apex_radius >= 0.0;
        let ok = ok && (base_radius > 0.0 || apex_radius > 0.0);
        let (base, axis) = (Vec3::from(base), Vec3::from(d / height));
        ok.then_some(Cone { base, axis, height, base_radius, apex_radius, inside_only, piece: 0, pieces: 1 })
    }

    /// The whole cone this one is a piece of (itself when whole).
    pub fn whole(&self) -> Cone {
        Cone { piece: 0, pieces: 1, ..*self }
    }

    /// Into how many pieces along its axis the BVH cuts this cone: the count, up to
    /// [`MAX_PIECES`], whose boxes cost least, a piece costing its box's surface area (what the
    /// surface area heuristic takes as the chance that a ray enters the box) plus a fixed
    /// [`PIECE_COST`] of the whole cone's. A thin cylinder lying diagonally fills a small part of
    /// its box, so that most rays that enter the box miss it; the pieces' boxes hug it closer.
    /// Ernst and Greiner, "Early Split Clipping for Bounding Volume Hierarchies" (2007), cut
    /// triangles' boxes the same way.
    ///
    /// The cost 0.2 is where the SPD rings gain most (9% fewer instructions) without cutting the
    /// SPD tree's cones too finely.
    ///
    /// The boxes are weighed as `bounds` makes them, less its thousandth at each cut: the box of
    /// the end circles of radius `r0` and `r1` a length `l` apart along the axis `a` extends
    /// `max(e r0, l a + e r1) - min(-e r0, l a - e r1)` along each axis (`e` the circle extent, `a`
    /// taken positive), with no square root per piece (evaluated through `bounds`, the boxes were
    /// a third of the BVH build).
    pub fn piece_count(&self) -> u8 {
        let axis = Vec3A::from(self.axis);
        let e = self.circle_extent();
        let a = axis.abs();
        let area = |l: f32, r0: f32, r1: f32| {
            let ext = (e * r0).max(l * a + e * r1) - (-e * r0).min(l * a - e * r1);
            ext.x * ext.y + ext.y * ext.z + ext.z * ext.x
        };
        let (h, r0) = (self.height, self.base_radius);
        let slope = (self.apex_radius - r0) / h;
        let whole = area(h, r0, self.apex_radius);
        if !(whole > 0.0 && whole.is_finite()) {
            return 1;
        }
        let cost = |k: u8| {
            let l = h / k as f32;
            let r = |i: u8| r0 + slope * (l * i as f32);
            (0..k).map(|i| area(l, r(i), r(i + 1)) + PIECE_COST * whole).sum::<f32>()
        };
        let mut best = (1, cost(1));
        for k in 2..=MAX_PIECES {
            let c = cost(k);
            if c < best.1 {
                best = (k, c);
            }
        }
        best.0
    }

    /// Piece `piece` of `pieces` of this cone's whole.
    pub(crate) fn piece(&self, piece: u8, pieces: u8) -> Cone {
        Cone { piece, pieces, ..*self }
    }

    /// The axial range `[s0, s1]` of this piece: its equal part of the height.
    fn window(&self) -> (f64, f64) {
        let (h, n) = (self.height as f64, self.pieces as f64);
        (h * self.piece as f64 / n, h * (self.piece as f64 + 1.0) / n)
    }

    /// The slope `k = (apex_radius - base_radius) / height`: `r(s) = base_radius + k·s`.
    #[inline]
    fn slope(&self) -> f64 {
        (self.apex_radius as f64 - self.base_radius as f64) / self.height as f64
    }

    /// Ray-cone intersection, the nearest root in `(tmin, tmax)` whose axial position lies
    /// between the ends.
    ///
    /// With `o` the origin relative to `base`, `a` the axis, `s(t) = (o + t·d)·a` the axial
    /// position and `r(s) = r0 + k·s` the radius there, the surface is
    /// `|o + t·d - s(t)·a|² = r(s(t))²`: a quadratic `A t² + 2B t + C = 0` with
    /// `A = |d⊥|² - k²(d·a)²`, `B = o⊥·d - k (d·a) r(o·a)`, `C = |o⊥|² - r(o·a)²`, where `⊥` is the part
    /// perpendicular to the axis. Solved in double precision: `C` cancels for origins on the surface
    /// (every spawned ray), and the form `q = -(B + sign(B)√Δ)`, roots `q/A` and `C/q`, avoids the
    /// second cancellation.
    ///
    /// A ray that passes farther from the axis line than the larger radius misses: that is decided
    /// first in single precision (`misses_bound`), since most rays that enter a thin cylinder's box
    /// miss it (the SPD rings: the double-precision solve was 28% of the render).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<ShapeHit> {
        if self.misses_bound(ray) {
            return None;
        }
        self.solve(ray)
    }

    /// True when the ray's line passes provably farther from the axis line than
    /// `R = max(base_radius, apex_radius)`, so that it cannot meet the cone, which lies inside that
    /// infinite cylinder. With `w` the origin relative to the base and `m = d × a`, the distance of
    /// the lines is `|w·m| / |m|`; the test is `|w·m| > R|m|`, made conservative by a slack for
    /// single precision's rounding and a relative margin of 1e-4 on `R` that covers the
    /// double-precision solve's own rounding (and the squares' and `R²|m|²`'s). The slack's bound,
    /// with `u = ε/2`: `w` is the solve's own input (it converts the same f32 difference); each
    /// component of `m` is within `2u|d|` of the exact cross product (`|a| = 1`), which moves
    /// `w·m` by at most `2u |w|₁ |d|` and `R|m|` by at most `2√3 u R |d|`; the dot product's own
    /// rounding is within `3u |w| |m|`. In all within `2.5 ε (|w|₁ + R) |d|₁`; the slack is
    /// `8 ε (|w|₁ + R) |d|₁`, three times that. Near-parallel rays (`m → 0`) are never rejected by
    /// it: the slack then dominates. NaN compares false: not rejected.
    ///
    /// Without a square root: the slack takes the sums of magnitudes `|w|₁` and `|d|₁` (at most √3
    /// times the lengths, a slack still far below the margin), and the test is squared,
    /// `(|w·m| - slack)² > (1.0001 R)² |m|²` where `|w·m|` exceeds the slack: three square roots a
    /// test had been a tenth of the SPD rings' render. The arithmetic is [`cone_bound`]'s, which
    /// `cone4` runs on four cones at once.
    #[inline]
    pub(crate) fn misses_bound(&self, ray: &Ray) -> bool {
        let w = (ray.origin - Vec3A::from(self.base)).to_array();
        let (gap, rhs) = cone_bound(w, ray.dir.to_array(), self.axis.to_array(), self.bound_radius());
        gap > 0.0 && gap * gap > rhs
    }

    /// The radius of [`Cone::misses_bound`]'s cylinder: the larger one, with its margin.
    pub(crate) fn bound_radius(&self) -> f32 {
        1.0001 * self.base_radius.max(self.apex_radius)
    }

    /// The double-precision solve of [`Cone::intersect`], without the single-precision rejection.
    pub fn solve(&self, ray: &Ray) -> Option<ShapeHit> {
        let q = self.quadratic(ray)?;
        for t in q.roots {
            let Some((tf, s)) = self.accept(&q, t, ray) else { continue };
            // This is the whole cone's hit. A piece reports it only when it lies in the piece's
            // own part of the axis, half open but for the last: every piece computes the same `s`
            // from the same numbers, so exactly one of them reports it, as the whole cone would.
            if self.pieces > 1 && !self.in_window(s) {
                return None;
            }
            return Some(ShapeHit { t: tf, b1: 0.0, b2: 0.0 });
        }
        None
    }

    /// How many times the ray crosses the surface within `(tmin, tmax)`: 0, 1 or 2 (an open
    /// surface; seen from inside only, the crossings where the ray leaves). A piece counts the
    /// whole cone's crossings that lie in its own part of the axis, so the pieces' counts sum to
    /// the whole cone's.
    pub fn crossings(&self, ray: &Ray) -> u32 {
        let Some(q) = self.quadratic(ray) else { return 0 };
        let mut n = 0;
        for t in q.roots {
            if let Some((_, s)) = self.accept(&q, t, ray) {
                n += u32::from(self.pieces <= 1 || self.in_window(s));
            }
        }
        n
    }

    /// Whether axial position `s` lies in this piece's part of the axis (half open but for the
    /// last piece).
    #[inline(always)]
    fn in_window(&self, s: f64) -> bool {
        let (s0, s1) = self.window();
        let last = self.piece + 1 == self.pieces;
        !((self.piece > 0 && s < s0) || (!last && s >= s1))
    }

    /// The quadratic of the ray against the whole cone, its roots in order (`NaN` for none);
    /// `None` where it has no root ahead.
    #[inline(always)]
    fn quadratic(&self, ray: &Ray) -> Option<Quadratic> {
        let a = self.axis.as_dvec3();
        let o = (ray.origin - Vec3A::from(self.base)).as_dvec3();
        let d = ray.dir.as_dvec3();
        let k = self.slope();
        let so = o.dot(a);
        let sd = d.dot(a);
        let ow = o - so * a;
        let dw = d - sd * a;
        let ro = self.base_radius as f64 + k * so;
        let qa = dw.length_squared() - k * k * sd * sd;
        let qb = ow.dot(dw) - k * sd * ro;
        let qc = ow.length_squared() - ro * ro;
        // An origin outside the surface (`C > 0`) moving away from it (`B > 0`), on a quadratic
        // that opens upward (`A > 0`), meets it only behind: both roots are then negative as
        // computed below too (`q < 0`, so `q/A < 0` and `C/q < 0`; the near-parallel root
        // `-C/2B < 0`), and no root passes `t > tmin` for `tmin ≥ 0`. So this is the solve's own
        // answer, without its square root and divisions (four solves in ten in the SPD rings).
        if qc > 0.0 && qb > 0.0 && qa > 0.0 && ray.tmin >= 0.0 {
            return None;
        }
        let mut roots = [f64::NAN; 2];
        if qa.abs() < 1e-12 * (qb.abs() + 1e-300) {
            // Ray parallel to a generator line of the cone: one root.
            if qb != 0.0 {
                roots[0] = -qc / (2.0 * qb);
            }
        } else {
            let disc = qb * qb - qa * qc;
            if disc < 0.0 {
                return None;
            }
            let q = -(qb + disc.sqrt().copysign(qb));
            let (r0, r1) = (q / qa, if q != 0.0 { qc / q } else { q / qa });
            roots = if r0 < r1 { [r0, r1] } else { [r1, r0] };
        }
        Some(Quadratic { roots, so, sd, ow, dw, d, a, k })
    }

    /// Root `t` of `q` as a hit of the whole cone: within the ray's interval (in double and in
    /// single precision), between the ends, and seen from inside only where the ray leaves.
    /// Gives the hit's `t` and its axial position.
    #[inline(always)]
    fn accept(&self, q: &Quadratic, t: f64, ray: &Ray) -> Option<(f32, f64)> {
        if !(t > ray.tmin as f64 && t < ray.tmax as f64) {
            return None;
        }
        let s = q.so + t * q.sd;
        if !(0.0..=self.height as f64).contains(&s) {
            return None;
        }
        let tf = t as f32;
        if !(tf > ray.tmin && tf < ray.tmax) {
            return None;
        }
        if self.inside_only {
            // Visible only where the ray leaves through the surface (d along the outward normal).
            let w = q.ow + t * q.dw;
            if q.d.dot(w - q.k * (self.base_radius as f64 + q.k * s) * q.a) <= 0.0 {
                return None;
            }
        }
        Some((tf, s))
    }

    /// The point on the surface nearest `p`, and the outward unit normal there: the gradient of
    /// `|x⊥|² - r(s)²`, proportional to `x⊥ - k·r(s)·a`.
    pub fn surface_at(&self, p: Vec3A) -> (Vec3A, Vec3A) {
        let k = self.slope() as f32;
        let (base, axis) = (Vec3A::from(self.base), Vec3A::from(self.axis));
        let rel = p - base;
        let s = rel.dot(axis).clamp(0.0, self.height);
        let w = rel - s * axis;
        let r = self.base_radius + k * s;
        let radial = w.try_normalize().unwrap_or_else(|| axis.any_orthonormal_vector());
        let on = base + s * axis + r * radial;
        let n = (radial - k * axis).normalize();
        (on, n)
    }

    /// Texture coordinates: `u` the angle around the axis over 2π, `v` the axial position over the
    /// height (0 at the base).
    pub fn uv_at(&self, p: Vec3A) -> [f32; 2] {
        let (base, axis) = (Vec3A::from(self.base), Vec3A::from(self.axis));
        let rel = p - base;
        let s = rel.dot(axis);
        let w = rel - s * axis;
        let e1 = axis.any_orthonormal_vector();
        let e2 = axis.cross(e1);
        let u = 0.5 + w.dot(e2).atan2(w.dot(e1)) / std::f32::consts::TAU;
        [u.rem_euclid(1.0), s / self.height]
    }

    /// How far a circle of radius 1 around the axis extends along each axis: `√(1 - a_i²)`.
    fn circle_extent(&self) -> Vec3A {
        let axis = Vec3A::from(self.axis);
        Vec3A::from_array((Vec3A::ONE - axis * axis).max(Vec3A::ZERO).to_array().map(f32::sqrt))
    }

    /// Bounds: the union of the boxes of the two end circles; a circle of radius `r` around an
    /// axis `a` extends `r·√(1 - a_i²)` along axis `i`.
    ///
    /// A piece's are those of its part of the axis, widened at each cut by a thousandth of the
    /// piece's length so that rounding leaves no gap between neighbours.
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let (base, axis) = (Vec3A::from(self.base), Vec3A::from(self.axis));
        let e = self.circle_extent();
        let (s0, s1, r0, r1) = if self.pieces > 1 {
            let (s0, s1) = self.window();
            let margin = (s1 - s0) * 1e-3;
            let (s0, s1) = ((s0 - margin).max(0.0), (s1 + margin).min(self.height as f64));
            let r = |s: f64| (self.base_radius as f64 + self.slope() * s) as f32;
            (s0 as f32, s1 as f32, r(s0), r(s1))
        } else {
            (0.0, self.height, self.base_radius, self.apex_radius)
        };
        let (p0, p1) = (base + s0 * axis, base + s1 * axis);
        let (b0, b1) = (p0 - e * r0, p0 + e * r0);
        let (a0, a1) = (p1 - e * r1, p1 + e * r1);
        (b0.min(a0), b1.max(a1))
    }
}

/// The lane arithmetic [`cone_bound`] needs: `f32` for one cone, `Vec4` for four (`cone4`).
pub(crate) trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    fn splat(v: f32) -> Self;
    fn abs(self) -> Self;
}

impl Lane for f32 {
    fn splat(v: f32) -> f32 {
        v
    }
    fn abs(self) -> f32 {
        f32::abs(self)
    }
}

impl Lane for Vec4 {
    fn splat(v: f32) -> Vec4 {
        Vec4::splat(v)
    }
    fn abs(self) -> Vec4 {
        Vec4::abs(self)
    }
}

/// The two sides of [`Cone::misses_bound`]'s test, which rejects where `gap > 0` and
/// `gap² > rhs`: `gap = |w·m| - slack` and `rhs = r²|m|²`, with `w` the ray's origin relative to
/// the base, `d` its direction, `a` the axis, `r` the [`Cone::bound_radius`] and `m = d × a`.
/// Written once for both lane types, so that a lane of `cone4` computes exactly what the scalar
/// test does (the same operations in the same order, no fused multiply-add).
#[inline(always)]
pub(crate) fn cone_bound<T: Lane>(w: [T; 3], d: [T; 3], a: [T; 3], r: T) -> (T, T) {
    let m = [d[1] * a[2] - d[2] * a[1], d[2] * a[0] - d[0] * a[2], d[0] * a[1] - d[1] * a[0]];
    let dot = |u: [T; 3], v: [T; 3]| (u[0] * v[0] + u[1] * v[1]) + u[2] * v[2];
    let sum = |u: [T; 3]| (u[0].abs() + u[1].abs()) + u[2].abs();
    let slack = T::splat(8.0 * f32::EPSILON) * (sum(w) + r) * sum(d);
    (dot(w, m).abs() - slack, r * r * dot(m, m))
}

/// The ray's quadratic against a cone, with what the roots' checks need.
struct Quadratic {
    roots: [f64; 2],
    so: f64,
    sd: f64,
    ow: DVec3,
    dw: DVec3,
    d: DVec3,
    a: DVec3,
    k: f64,
}
