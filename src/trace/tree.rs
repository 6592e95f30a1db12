//! The ray tree's words, which the tracer and its recorders share: what a ray is and where it
//! stands in the tree, a hit as the model sees it, what an eye ray brought back, rays counted.

use crate::color::Rgb;
use crate::material::Material;
use glam::Vec3A;

/// Rays cast, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub primary: u64,
    pub primary_hits: u64,
    pub reflected: u64,
    pub refracted: u64,
    pub shadow: u64,
    /// Pixels whose value came out NaN or infinite and were written black instead.
    pub nonfinite_pixels: u64,
}

impl RayCounts {
    pub fn add(&mut self, o: &RayCounts) {
        self.primary += o.primary;
        self.primary_hits += o.primary_hits;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.shadow += o.shadow;
        self.nonfinite_pixels += o.nonfinite_pixels;
    }

    pub fn total(&self) -> u64 {
        self.primary + self.reflected + self.refracted + self.shadow
    }
}

/// What a ray is: the eye's, or spawned by reflection or refraction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u16)]
pub enum RayKind {
    #[default]
    Primary,
    Reflected,
    Refracted,
}

/// Where a ray stands in the ray tree: its depth, its kind, and the branch of the primary hit it
/// descends from (`Primary` for the eye ray itself).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lineage {
    pub depth: u32,
    pub kind: RayKind,
    pub branch: RayKind,
}

/// A hit as the local model sees it: the point, `N` and `Ng` facing the ray, `V`, `μ`, the
/// material and its coefficients there (the tracer's and `explain`'s).
#[derive(Clone, Copy)]
pub struct At<'m> {
    pub p: Vec3A,
    pub n: Vec3A,
    pub ng: Vec3A,
    pub v: Vec3A,
    pub mu: f32,
    pub m: &'m Material,
    pub kd: Rgb,
    pub ks_tex: Rgb,
}

/// What a primary ray brought back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub color: Rgb,
    pub hit: bool,
}
