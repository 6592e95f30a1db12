//! Shapes and their ray intersections: analytic spheres and watertight triangles.
//!
//! All directions passed here are unit vectors; the intersectors rely on it (`a = 1` in the sphere
//! quadratic). Distances `t` are therefore distances in scene units.

use glam::{Vec3, Vec3A, Vec3Swizzles, Vec4};
use std::ops::{Add, Mul, Sub};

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

/// A sphere, intersected analytically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3A,
    pub radius: f32,
    /// Only the inside is visible (NFF's negative radius): rays arriving from outside pass through.
    pub inside_only: bool,
}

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

/// A triangle by its three vertices; the outward (geometric) normal is `(p1 - p0) × (p2 - p0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
}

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

/// Where a ray meets a shape: distance and the barycentric weights of `p1` and `p2`
/// (triangles; zero for spheres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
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
        let (t0, t1) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            let (a, bb) = (c / q, q);
            if a < bb {
                (a, bb)
            } else {
                (bb, a)
            }
        };
        // Seen from inside only, the visible root is the far one, where the ray leaves the sphere.
        let t = if t0 > ray.tmin && !self.inside_only { t0 } else { t1 };
        (t > ray.tmin && t < ray.tmax).then_some(ShapeHit { t, b1: 0.0, b2: 0.0 })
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
    /// Measured (cachegrind, whole render at 1 thread, the cost 0.2 against no cut): the SPD rings
    /// 4.077G → 3.715G instructions, 26.1M → 23.8M mispredicts; its render at 1 thread 0.591 →
    /// 0.556 s (interleaved medians of 15); the tree within 0.2%. A cost of 0.08 or 0.15 cut the
    /// rings as well but the tree's cones too finely (+1.7%, +0.7%); 0.3 left the rings nearly
    /// whole.
    ///
    /// The boxes are weighed as `bounds` makes them, less its thousandth at each cut: the box of
    /// the end circles of radius `r0` and `r1` a length `l` apart along the axis `a` extends
    /// `max(e r0, l a + e r1) - min(-e r0, l a - e r1)` along each axis (`e` the circle extent, `a`
    /// taken positive), with no square root per piece (evaluated through `bounds`, the 36 boxes of
    /// the SPD rings' 4,200 cones were 13.4M instructions, a third of the BVH build).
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
    /// `(|w·m| - slack)² > (1.0001 R)² |m|²` where `|w·m|` exceeds the slack. Three square roots a
    /// test had been a tenth of the SPD rings' render: 11.2M tests, 2.8M passed on. The
    /// arithmetic is [`cone_bound`]'s, which `cone4` runs on four cones at once.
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
        let (tmin, tmax) = (ray.tmin as f64, ray.tmax as f64);
        // An origin outside the surface (`C > 0`) moving away from it (`B > 0`), on a quadratic
        // that opens upward (`A > 0`), meets it only behind: both roots are then negative as
        // computed below too (`q < 0`, so `q/A < 0` and `C/q < 0`; the near-parallel root
        // `-C/2B < 0`), and no root passes `t > tmin` for `tmin ≥ 0`. So this is the solve's own
        // answer, without its square root and divisions: the case of 1,169,148 of the SPD rings'
        // 2,784,898 solves, 980K of them from origins well off the surface (C > 1e-3 r²), such
        // as points on the spheres the cylinders join.
        if qc > 0.0 && qb > 0.0 && qa > 0.0 && tmin >= 0.0 {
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
        for t in roots {
            if !(t > tmin && t < tmax) {
                continue;
            }
            let s = so + t * sd;
            if !(0.0..=self.height as f64).contains(&s) {
                continue;
            }
            let tf = t as f32;
            if !(tf > ray.tmin && tf < ray.tmax) {
                continue;
            }
            if self.inside_only {
                // Visible only where the ray leaves through the surface (d along the outward normal).
                let w = ow + t * dw;
                if d.dot(w - k * (self.base_radius as f64 + k * s) * a) <= 0.0 {
                    continue;
                }
            }
            // This is the whole cone's hit. A piece reports it only when it lies in the piece's
            // own part of the axis, half open but for the last: every piece computes the same `s`
            // from the same numbers, so exactly one of them reports it, as the whole cone would
            // (and a cone that a shadow ray crosses twice still blocks it once).
            if self.pieces > 1 {
                let (s0, s1) = self.window();
                let last = self.piece + 1 == self.pieces;
                if (self.piece > 0 && s < s0) || (!last && s >= s1) {
                    return None;
                }
            }
            return Some(ShapeHit { t: tf, b1: 0.0, b2: 0.0 });
        }
        None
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
/// `p` and for every `n` whose coordinates are NaN or within ±2^23 (a unit normal's are). The
/// scalar `as i32` of each coordinate, saturating and NaN-checked, was 1.7% of mount's render
/// (cachegrind), one conversion instruction here.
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
    fn sphere_from_outside_and_inside() {
        let s = Sphere::new(vec3a(0.0, 0.0, -5.0), 1.0);
        let h = s.intersect(&Ray::new(Vec3A::ZERO, vec3a(0.0, 0.0, -1.0))).unwrap();
        assert!((h.t - 4.0).abs() < 1e-6);
        let h = s.intersect(&Ray::new(vec3a(0.0, 0.0, -5.0), vec3a(0.0, 0.0, -1.0))).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!(s.intersect(&Ray::new(Vec3A::ZERO, vec3a(0.0, 0.0, 1.0))).is_none());
    }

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
