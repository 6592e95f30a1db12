//! Lights: what arrives at a point from each, before visibility (the tracer casts the shadow ray).

use crate::color::Rgb;
use crate::sampling::{concentric, scramble, stratum, unit_pair};
use crate::shade;
use glam::Vec3A;

/// A light of the scene; a closed set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// A point light in the scene with attenuation `d' = kc + kl·d + kq·d²`.
    Point { position: Vec3A, intensity: Rgb, kc: f32, kl: f32, kq: f32 },
    /// A light at infinity; `direction` is the unit direction in which its light travels.
    Directional { direction: Vec3A, intensity: Rgb },
    /// OpenGL's spot light: a point light whose light is confined to a cone around the unit
    /// `direction` `s`, of half-angle `cutoff` (`cos_cutoff` its cosine), and concentrated by
    /// `exponent`: the spot factor is `max(-L·s, 0)^exponent` inside the cone, 0 outside
    /// (glLight, OpenGL 1.x specification §2.13.1), times the attenuation `1/d'`. With
    /// `cos_inner`, glTF's cone instead: [`shade::spot_cone`] between the outer cone
    /// (`cos_cutoff`) and the inner one.
    Spot {
        position: Vec3A,
        direction: Vec3A,
        cos_cutoff: f32,
        exponent: f32,
        cos_inner: Option<f32>,
        intensity: Rgb,
        kc: f32,
        kl: f32,
        kq: f32,
    },
    /// An area light: `samples` point lights spread over its shape, each of `intensity/samples`
    /// ([`AreaLight`]).
    Area(AreaLight),
}

/// The shape an area light's points are spread over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaShape {
    /// The parallelogram `corner + u·edge1 + v·edge2`, `u, v ∈ [0, 1]`.
    Parallelogram { corner: Vec3A, edge1: Vec3A, edge2: Vec3A },
    /// A sphere. Seen from a point outside it, its light comes from its silhouette, the disc of
    /// the tangent points (a uniformly bright sphere looks like a uniformly bright disc); from a
    /// point inside it, from its whole surface.
    Sphere { center: Vec3A, radius: f32 },
}

/// A light of extent, as Cook, Porter and Carpenter's distributed ray tracing samples one: from
/// each shading point, `samples` points stratified over the shape (equal-area cells, jittered by
/// a hash of the shading point, so deterministic), each a point light of `Ip/samples` with its own
/// `L`, `d'`, shadow ray and highlight. The model's terms stay as taught, one set per point; the
/// shadow's penumbra is where some of the points are hidden.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    pub shape: AreaShape,
    /// The whole light's `Ip`.
    pub intensity: Rgb,
    pub kc: f32,
    pub kl: f32,
    pub kq: f32,
    /// Points per shading point, at least 1.
    pub samples: u32,
}

impl AreaLight {
    /// The seed of the points taken from `p` for the scene's light `index`: a hash of the point's
    /// coordinates, so that the render and `glint explain` take the same points.
    #[inline]
    pub fn seed(p: Vec3A, index: usize) -> u64 {
        let [x, y, z] = p.to_array().map(f32::to_bits);
        scramble(((x as u64) << 32 | y as u64) ^ scramble((z as u64) << 32 | index as u64))
    }

    /// Point `j` of the `samples` taken from `p` with `seed`.
    pub fn point(&self, p: Vec3A, j: u32, seed: u64) -> Vec3A {
        let h = scramble(seed ^ (j as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let (ja, jb) = unit_pair(h);
        let (a, b) = stratum(j, self.samples, ja, jb);
        match self.shape {
            AreaShape::Parallelogram { corner, edge1, edge2 } => corner + a * edge1 + b * edge2,
            AreaShape::Sphere { center, radius } => {
                let to = center - p;
                let d = to.length();
                if d.is_nan() || d <= radius {
                    // Inside (or on) the sphere: its whole surface, by equal-area (z, φ).
                    let z = 1.0 - 2.0 * a;
                    let rho = (1.0 - z * z).max(0.0).sqrt();
                    let phi = std::f32::consts::TAU * b;
                    return center + radius * Vec3A::new(rho * phi.cos(), rho * phi.sin(), z);
                }
                let w = to / d;
                let (t, s) = orthonormal(w);
                let ratio = radius / d;
                let disc = center - (radius * ratio) * w;
                let rho = radius * (1.0 - ratio * ratio).max(0.0).sqrt();
                let (x, y) = concentric(a, b);
                disc + rho * (x * t + y * s)
            }
        }
    }

    /// Every point's incident at `p` (the scene's light `index`), each with its share `1/samples`
    /// of the light.
    #[inline(always)]
    pub fn for_each_point(&self, p: Vec3A, index: usize, mut f: impl FnMut(Incident, f32)) {
        let seed = Self::seed(p, index);
        let share = 1.0 / self.samples.max(1) as f32;
        for j in 0..self.samples {
            if let Some(inc) = self.point_light(self.point(p, j, seed)).illuminate(p) {
                f(inc, share);
            }
        }
    }

    /// The point light standing for point `at` of this light: `Ip/samples` and the light's
    /// attenuation.
    #[inline]
    pub fn point_light(&self, at: Vec3A) -> Light {
        let AreaLight { intensity, kc, kl, kq, samples, .. } = *self;
        Light::Point { position: at, intensity: intensity / samples.max(1) as f32, kc, kl, kq }
    }
}

/// Two unit vectors that make an orthonormal frame with the unit `n` (Duff et al. 2017).
fn orthonormal(n: Vec3A) -> (Vec3A, Vec3A) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3A::new(b, sign + n.y * n.y * a, -n.y))
}

/// What arrives at a point from one light, unoccluded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    /// `L`, the unit vector from the point towards the light.
    pub l: Vec3A,
    /// Distance to the light (`INFINITY` for a light at infinity): where a shadow ray ends.
    pub distance: f32,
    /// `Ip / d'`.
    pub ip_over_d: Rgb,
    /// `Ip` as it arrives: times a spot light's cone factor.
    pub ip: Rgb,
    /// `d'` (1 for a light at infinity).
    pub attenuation: f32,
}

impl Light {
    /// Every incident of this light at `p` (the scene's light `index`), each with its share of
    /// the light (`1/samples` for an area light's points, 1 for the other lights): what the
    /// tracer casts a shadow ray for and shades.
    #[inline(always)]
    pub fn for_each_incident(&self, p: Vec3A, index: usize, mut f: impl FnMut(Incident, f32)) {
        match self {
            Light::Area(a) => a.for_each_point(p, index, f),
            _ => {
                if let Some(inc) = self.illuminate(p) {
                    f(inc, 1.0);
                }
            }
        }
    }

    /// The light arriving at `p` from a point light, a light at infinity or a spot light; `None`
    /// where it is undefined (a point light exactly at `p`), and for an area light, whose light
    /// arrives from its points ([`Light::for_each_incident`]).
    #[inline]
    pub fn illuminate(&self, p: Vec3A) -> Option<Incident> {
        match *self {
            Light::Point { position, intensity, kc, kl, kq } => {
                let to = position - p;
                let d = to.length();
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                let dp = shade::attenuation(kc, kl, kq, d);
                Some(Incident {
                    l: to / d,
                    distance: d,
                    ip_over_d: intensity / dp,
                    ip: intensity,
                    attenuation: dp,
                })
            }
            Light::Directional { direction, intensity } => Some(Incident {
                l: -direction,
                distance: f32::INFINITY,
                ip_over_d: intensity,
                ip: intensity,
                attenuation: 1.0,
            }),
            Light::Spot { position, direction, cos_cutoff, exponent, cos_inner, intensity, kc, kl, kq } => {
                let to = position - p;
                let d = to.length();
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                let l = to / d;
                let factor = match cos_inner {
                    None => shade::spot_factor(-l.dot(direction), cos_cutoff, exponent),
                    Some(inner) => shade::spot_cone(-l.dot(direction), cos_cutoff, inner),
                };
                let dp = shade::attenuation(kc, kl, kq, d);
                Some(Incident {
                    l,
                    distance: d,
                    ip_over_d: intensity * (factor / dp),
                    ip: intensity * factor,
                    attenuation: dp,
                })
            }
            Light::Area(_) => None,
        }
    }

    pub fn intensity(&self) -> Rgb {
        match *self {
            Light::Point { intensity, .. }
            | Light::Directional { intensity, .. }
            | Light::Spot { intensity, .. }
            | Light::Area(AreaLight { intensity, .. }) => intensity,
        }
    }
}
