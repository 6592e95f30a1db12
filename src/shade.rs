//! The local illumination model, term by term, as pure functions of plain values.
//!
//! Notation of the classic model (Phong 1975; Whitted 1980; Foley et al., *Computer Graphics:
//! Principles and Practice*, §16.1-16.2): `ka`, `kd`, `ks` the ambient, diffuse and specular
//! coefficients, `n` the Phong exponent, `Ia` the ambient intensity, `Ip` a light's intensity,
//! `d'` its attenuation divisor. All vectors are unit vectors; colours are linear RGB.
//!
//! ```text
//! I = ka·Ia + Σ_i S_i · Ip_i / d'_i · ( kd (N·L_i) + ks (R_i·V)^n ) + kr·I_r + kt·I_t
//! ```
//! Nothing here sees the scene or the BVH: visibility `S_i` is the tracer's business.

use crate::color::{is_black, Rgb};
use glam::Vec3A;

/// The ambient term `ka · Ia`.
#[inline]
pub fn ambient(ka: Rgb, ia: Rgb) -> Rgb {
    ka * ia
}

/// Lambert's diffuse term `kd (N·L)`, zero when the light is behind the surface (`N·L ≤ 0`).
#[inline]
pub fn diffuse(kd: Rgb, n_dot_l: f32) -> Rgb {
    kd * n_dot_l.max(0.0)
}

/// The mirror direction of the light vector: `R = 2 (N·L) N - L`.
#[inline]
pub fn phong_reflect(n: Vec3A, l: Vec3A) -> Vec3A {
    2.0 * n.dot(l) * n - l
}

/// Phong's specular term `ks · max(0, R·V)^n`.
#[inline]
pub fn specular(ks: Rgb, r_dot_v: f32, n: f32) -> Rgb {
    ks * r_dot_v.max(0.0).powf(n)
}

/// OpenGL's spot factor: `max(-L·s, 0)^exponent` where `-L·s`, the cosine of the angle between the
/// spot's axis and the direction to the point, is at least `cos(cutoff)`; 0 outside the cone.
#[inline]
pub fn spot_factor(cos_angle: f32, cos_cutoff: f32, exponent: f32) -> f32 {
    if cos_angle < cos_cutoff {
        0.0
    } else {
        cos_angle.max(0.0).powf(exponent)
    }
}

/// glTF's spot cone (KHR_lights_punctual): full inside the inner cone, nothing outside the outer,
/// and between them `t²` with `t = (cos_angle - cos_outer) / (cos_inner - cos_outer)`, the
/// extension's smooth falloff.
#[inline]
pub fn spot_cone(cos_angle: f32, cos_outer: f32, cos_inner: f32) -> f32 {
    let t = ((cos_angle - cos_outer) / (cos_inner - cos_outer).max(1e-4)).clamp(0.0, 1.0);
    t * t
}

/// The attenuation divisor of a point light at distance `d`: `d' = kc + kl·d + kq·d²`.
#[inline]
pub fn attenuation(kc: f32, kl: f32, kq: f32, d: f32) -> f32 {
    kc + kl * d + kq * d * d
}

/// Which highlight the specular term uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Highlight {
    /// Phong's `(R·V)^n`, `R = 2 (N·L) N - L` (Phong 1975).
    #[default]
    Phong,
    /// Blinn's `(N·H)^n`, `H = normalize(L + V)` (Blinn 1977), as OpenGL's fixed-function lighting
    /// and the MTL specification use it.
    Blinn,
}

/// The unit half vector of `L` and `V`: `H = (L + V) / |L + V|` (`N` when they cancel).
#[inline]
pub fn half_vector(l: Vec3A, v: Vec3A, n: Vec3A) -> Vec3A {
    (l + v).try_normalize().unwrap_or(n)
}

/// The cosine the highlight is raised to the power `n` of: `R·V` (Phong) or `N·H` (Blinn).
#[inline]
pub fn highlight_cos(h: Highlight, n: Vec3A, l: Vec3A, v: Vec3A) -> f32 {
    match h {
        Highlight::Phong => phong_reflect(n, l).dot(v),
        Highlight::Blinn => n.dot(half_vector(l, v, n)),
    }
}

/// What a surface does with the light that reaches it, as the local model's terms see it: `kd`,
/// the specular coefficient in effect `ks_eff` (the constant `ks`, or with the Fresnel equation
/// `F(angle between L and N)`), the exponent `n` and the highlight's form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lobe {
    pub kd: Rgb,
    pub ks_eff: Rgb,
    pub n: f32,
    pub highlight: Highlight,
}

/// The unit vectors at a shading point: the normal `N`, towards the light `L`, towards the
/// viewer `V`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vectors {
    pub n: Vec3A,
    pub l: Vec3A,
    pub v: Vec3A,
}

/// One light's local contribution:
/// `local = S · Ip / d' · ( kd (N·L) + ks_eff · max(0, R·V)^n )` (or `(N·H)^n` with Blinn's
/// highlight), `S` the light's visibility and `ip_over_d` its `Ip / d'`; zero unless `N·L > 0`.
///
/// Returned as the two weighted terms (diffuse, specular) so that callers can keep them apart.
/// With `ks_eff = 0` the specular term is exactly 0, whatever `(R·V)^n` would be (even where a
/// huge `n` would overflow it to infinity, and `0·∞` would be NaN).
#[inline]
pub fn local(s: Rgb, ip_over_d: Rgb, lobe: &Lobe, vectors: &Vectors) -> (Rgb, Rgb) {
    let (Lobe { kd, ks_eff, n: n_exp, highlight }, Vectors { n, l, v }) = (*lobe, *vectors);
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return (Rgb::ZERO, Rgb::ZERO);
    }
    let w = s * ip_over_d;
    // A surface without a highlight (`ks = 0`, as most SPD materials) skips `(R·V)^n`: a `powf`
    // per light and hit, about a tenth of the tree scene's render, for a term that is zero.
    let specular = if is_black(ks_eff) {
        Rgb::ZERO
    } else {
        w * specular(ks_eff, highlight_cos(highlight, n, l, v), n_exp)
    };
    (w * diffuse(kd, n_dot_l), specular)
}

/// The Fresnel reflectance of unpolarised light at a smooth dielectric boundary,
///
/// `F = ½ [ sin²(φ-θ)/sin²(φ+θ) + tan²(φ-θ)/tan²(φ+θ) ]`, `sin θ = sin φ / μ`,
///
/// with `cos_phi = cos φ` (φ the angle of incidence) and `mu` the relative index (transmitted side
/// over incident side). Evaluated in the algebraically equal cosine form of the amplitude ratios,
/// `r_s = (cos φ - μ cos θ)/(cos φ + μ cos θ)`, `r_p = (μ cos φ - cos θ)/(μ cos φ + cos θ)`,
/// `F = (r_s² + r_p²)/2`, which has no 0/0 at normal incidence, where it gives the limit
/// `((μ-1)/(μ+1))²`. Total internal reflection (`sin θ > 1`) gives 1.
/// (Hecht, *Optics*, §4.6; Cook and Torrance 1982 give the same formula.)
pub fn fresnel(cos_phi: f32, mu: f32) -> f32 {
    // Matched indices: no boundary, nothing reflected, even at grazing incidence, where the
    // formula is 0/0 (and the branch below would call it total internal reflection).
    if mu == 1.0 {
        return 0.0;
    }
    let cos_phi = cos_phi.clamp(0.0, 1.0);
    let sin2_theta = (1.0 - cos_phi * cos_phi) / (mu * mu);
    if sin2_theta >= 1.0 {
        return 1.0;
    }
    let cos_theta = (1.0 - sin2_theta).sqrt();
    let rs = (cos_phi - mu * cos_theta) / (cos_phi + mu * cos_theta);
    let rp = (mu * cos_phi - cos_theta) / (mu * cos_phi + cos_theta);
    (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
}

/// The mirror direction of the incoming direction `d` about the normal `n`: `d - 2 (d·n) n`.
#[inline]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    (d - 2.0 * d.dot(n) * n).normalize()
}

/// The side of a surface a ray meets: the shading normal `ns` and geometric normal `ng` turned to
/// face the ray along `d`, and the relative index `μ` it sees: `ior` entering (`d·ng < 0`),
/// `1/ior` leaving. The geometric normal decides the side.
#[inline]
pub fn facing(d: Vec3A, ns: Vec3A, ng: Vec3A, ior: f32) -> (Vec3A, Vec3A, f32) {
    if d.dot(ng) < 0.0 {
        (ns, ng, ior)
    } else {
        (-ns, -ng, 1.0 / ior)
    }
}

/// The weights of the secondary rays at a hit and the refracted direction: `kr_eff = kr`,
/// `kt_eff = kt`, or with the Fresnel equation `kr·F` and `kt·(1 - F)`, `F = fresnel(N·V, μ)`;
/// under total internal reflection (no refracted direction) `kt_eff` goes to `kr_eff`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Secondary {
    pub kr: Rgb,
    pub kt: Rgb,
    /// `F`, where the Fresnel equation was used.
    pub fresnel: Option<f32>,
    /// The refracted direction, where a ray is transmitted (`kt_eff` not zero).
    pub refracted: Option<Vec3A>,
}

/// [`Secondary`] for a ray along `d` meeting a surface of normal `n` (facing the ray) with
/// relative index `mu`.
#[inline]
pub fn secondary(kr: Rgb, kt: Rgb, use_fresnel: bool, d: Vec3A, n: Vec3A, mu: f32) -> Secondary {
    let (mut kr, mut kt, f) = if use_fresnel {
        let f = fresnel(n.dot(-d), mu);
        (kr * f, kt * (1.0 - f), Some(f))
    } else {
        (kr, kt, None)
    };
    let mut refracted = None;
    if !is_black(kt) {
        match refract(d, n, 1.0 / mu) {
            Some(t) => refracted = Some(t),
            // Total internal reflection: the transmitted share goes to the reflected ray.
            None => {
                kr += kt;
                kt = Rgb::ZERO;
            }
        }
    }
    Secondary { kr, kt, fresnel: f, refracted: refracted.filter(|_| !is_black(kt)) }
}

/// Snell's law: the refracted direction of the incoming unit direction `d` at a surface whose unit
/// normal `n` faces the incoming ray (`d·n < 0`), with `eta = n_incident / n_transmitted`.
/// `None` under total internal reflection.
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((eta * d + (eta * cos_i - cos_t) * n).normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With `ks = 0` the specular term is 0 even where `(R·V)^n` overflows: a viewer on the
    /// mirror direction sees `R·V = |R|²`, which rounds above 1 for some `L`, and `n = 10^30`
    /// takes that to infinity (`0·∞` would be NaN).
    #[test]
    fn no_highlight_without_ks() {
        let n = Vec3A::Z;
        let mut over = None;
        for i in 1..2000 {
            let l = Vec3A::new(0.37 * i as f32 / 2000.0, 0.21, 0.9).normalize();
            let r = phong_reflect(n, l);
            if r.dot(r) > 1.0 {
                over = Some((l, r));
                break;
            }
        }
        let (l, v) = over.expect("some L whose mirror direction has |R|² > 1 in f32");
        assert_eq!(specular(Rgb::ONE, v.dot(phong_reflect(n, l)), 1e30).x, f32::INFINITY);
        let kd = Rgb::new(0.5, 0.25, 1.0);
        let lobe = Lobe { kd, ks_eff: Rgb::ZERO, n: 1e30, highlight: Highlight::Phong };
        let (d, sp) = local(Rgb::ONE, Rgb::ONE, &lobe, &Vectors { n, l, v });
        assert_eq!(sp, Rgb::ZERO);
        assert_eq!(d, kd * n.dot(l));
    }

    #[test]
    fn fresnel_limits() {
        let f0 = fresnel(1.0, 1.5);
        assert!((f0 - 0.04).abs() < 1e-6);
        assert_eq!(fresnel(0.1, 1.0 / 1.5), 1.0);
        assert!((fresnel(0.0, 1.5) - 1.0).abs() < 1e-6);
    }
}
