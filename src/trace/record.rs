//! Watching the tracer: a [`Recorder`] is told each step of a sample's ray tree as the tracer
//! takes it, the values the tracer computes and sums, so that what is recorded is what was
//! rendered. The term layers ([`Terms`]) and `glint explain`'s document are recorders; a render
//! without either uses [`NoRecord`], whose empty methods the compiler removes.
//!
//! The order of the calls: [`Recorder::ray`] for the eye ray, then for its hit [`Recorder::hit`],
//! the shadow rays' [`Recorder::blocker`]s and [`Recorder::light`] for each incident in the
//! scene's order of lights, [`Recorder::shaded`], [`Recorder::secondary`] and a
//! [`Recorder::spawned`] for each ray pushed; or [`Recorder::missed`]. Then [`Recorder::added`]
//! with what the ray adds to the sample. Pending rays are taken last pushed first, each begun
//! with [`Recorder::ray`]: a recorder that mirrors the pushes on a stack of its own knows each
//! ray's parent.

use super::tree::{At, Lineage, RayKind};
use crate::accel::Hit;
use crate::aov::Terms;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::light::Incident;
use crate::scene::Surface;

/// A ray about to be traced: the eye ray, or a pending one taken from the stack.
pub struct RayEvent<'a> {
    pub ray: &'a Ray,
    pub lineage: Lineage,
    /// The product of the `kr`/`kt` factors on the path down to it.
    pub weight: Rgb,
}

/// The ray's nearest hit as the model sees it.
pub struct HitEvent<'a> {
    pub hit: &'a Hit,
    pub surface: &'a Surface,
    /// `N`, `Ng` facing the ray, `V`, the material and its coefficients there.
    pub at: &'a At<'a>,
    /// `ka·Ia` (an unlit material's colour, `kd`).
    pub ambient: Rgb,
}

/// One incident of a light at the hit: a light, or one of an area light's points.
pub struct LightEvent<'a> {
    /// The light's index in the scene, from 0.
    pub light: usize,
    /// Its place among the light's incidents at this hit, and the light's number of points (1
    /// for a light that is not an area light).
    pub point: (u32, u32),
    pub incident: &'a Incident,
    pub at: &'a At<'a>,
    pub n_dot_l: f32,
    /// `ks`, from the Fresnel equation where the material uses it.
    pub ks_eff: Rgb,
    /// `S`; `None` where no shadow ray was traced (`N·L ≤ 0`, or no light arrives).
    pub shadow: Option<Rgb>,
    /// The weighted terms the tracer added: `S·Ip/d'·kd (N·L)` and `S·Ip/d'·ks (R·V)^n`.
    pub diffuse: Rgb,
    pub specular: Rgb,
}

/// What watches a sample's ray tree being traced. Every method does nothing unless overridden.
pub trait Recorder {
    /// Whether anything is recorded: where not, the tracer skips the steps only a recorder
    /// would see (the incidents that add nothing).
    const ACTIVE: bool = true;
    /// Whether every surface a shadow ray crosses is wanted: the tracer then always walks the
    /// shadow ray, not its short cut through the last opaque blocker (the same `S` either way).
    const BLOCKERS: bool = false;
    fn ray(&mut self, _e: &RayEvent) {}
    fn missed(&mut self, _background: Rgb) {}
    fn hit(&mut self, _e: &HitEvent) {}
    /// A surface the current shadow ray crosses, with its `kt`, before the [`Recorder::light`]
    /// of its incident.
    fn blocker(&mut self, _prim: u32, _sub: u32, _kt: Rgb) {}
    fn light(&mut self, _e: &LightEvent) {}
    /// The hit's local intensity, `ka·Ia + Σ local_i`, as the tracer summed it.
    fn shaded(&mut self, _local: Rgb) {}
    /// `kr_eff`, `kt_eff` and Fresnel's `F`, where secondary rays may be spawned (below the depth
    /// limit).
    fn secondary(&mut self, _kr: Rgb, _kt: Rgb, _fresnel: Option<f32>) {}
    /// A secondary ray of the current hit pushed, to be traced later.
    fn spawned(&mut self, _lineage: Lineage) {}
    /// What the current ray adds to the sample's colour: `weight · local` (the background where
    /// it missed), as the tracer adds it.
    fn added(&mut self, _c: Rgb) {}
}

/// Records nothing, at no cost.
pub struct NoRecord;

impl Recorder for NoRecord {
    const ACTIVE: bool = false;
}

/// The term layers' recorder: the terms of the model at the primary hit ([`Terms`]), each as the
/// tracer computed it.
#[derive(Clone, Debug, Default)]
pub struct TermRecorder {
    pub terms: Terms,
    /// The branch of the primary hit the current ray descends from.
    branch: RayKind,
    /// Per light, the sum of its incidents' `S` at the primary hit, and their number.
    shadows: Vec<Rgb>,
    points: Vec<u32>,
}

impl TermRecorder {
    /// Every term zero for a sample of a scene of `lights` lights, keeping the allocations.
    pub fn reset(&mut self, lights: usize) {
        self.terms.reset(lights);
        self.branch = RayKind::Primary;
        self.shadows.clear();
        self.shadows.resize(lights, Rgb::ZERO);
        self.points.clear();
        self.points.resize(lights, 1);
    }
}

impl Recorder for TermRecorder {
    fn ray(&mut self, e: &RayEvent) {
        self.branch = e.lineage.branch;
    }

    fn missed(&mut self, background: Rgb) {
        if self.branch == RayKind::Primary {
            self.terms.background = background;
        }
    }

    fn hit(&mut self, e: &HitEvent) {
        if self.branch == RayKind::Primary {
            let t = &mut self.terms;
            t.ambient = e.ambient;
            t.z = e.hit.t;
            t.n = e.at.n;
            t.albedo = e.at.kd;
        }
    }

    fn light(&mut self, e: &LightEvent) {
        if self.branch != RayKind::Primary {
            return;
        }
        let t = &mut self.terms;
        t.diffuse += e.diffuse;
        t.specular += e.specular;
        // An area light's points add up to its one layer.
        t.lights[e.light] += e.diffuse + e.specular;
        self.shadows[e.light] += e.shadow.unwrap_or(Rgb::ZERO);
        self.points[e.light] = e.point.1.max(1);
    }

    fn shaded(&mut self, _local: Rgb) {
        if self.branch == RayKind::Primary {
            // An area light's `S` is the mean of its points': their sum divided by their number,
            // which cannot pass 1 as a sum of shares `S/n` can.
            let mut s = Rgb::ZERO;
            for (sum, &n) in self.shadows.iter().zip(&self.points) {
                s += *sum / n as f32;
            }
            self.terms.shadow = s / self.shadows.len().max(1) as f32;
        }
    }

    fn added(&mut self, c: Rgb) {
        match self.branch {
            RayKind::Primary => {}
            RayKind::Reflected => self.terms.reflected += c,
            RayKind::Refracted => self.terms.refracted += c,
        }
    }
}
