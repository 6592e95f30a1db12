//! Lights: what arrives at a point from each, before visibility (the tracer casts the shadow ray).

use crate::color::Rgb;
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
    /// The light arriving at `p`; `None` where it is undefined (a point light exactly at `p`).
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
        }
    }

    pub fn intensity(&self) -> Rgb {
        match *self {
            Light::Point { intensity, .. }
            | Light::Directional { intensity, .. }
            | Light::Spot { intensity, .. } => intensity,
        }
    }
}
