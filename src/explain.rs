//! `glint explain`: one pixel as the render makes it, every sample with its whole ray tree and,
//! at every hit, each term of the model with its value: why the pixel has its colour.
//!
//! The pixel's eye rays are the render's ([`render::pixel_samples`]), each traced by the render's
//! own tracer with a recorder watching ([`crate::trace::Recorder`]): every value in the document
//! is one the tracer computed, each sample's colour the render's value for it, and the pixel's
//! colour the samples summed as the render sums them (the document's `sum`), bit for bit.

use crate::accel::NO_SUB;
use crate::color::{is_black, Rgb};
use crate::geometry::{Ray, Shape};
use crate::light::{AreaShape, Light};
use crate::render::{self, PixelSamples, View};
use crate::scene::{RenderSettings, Scene, Window};
use crate::shade;
use crate::trace::{HitEvent, LightEvent, Lineage, RayEvent, RayKind, Recorder, Tracer};
use glam::Vec3A;
use serde::Serialize;

/// A pixel explained: the `--json` document of `glint explain`.
#[derive(Clone, Debug, Serialize)]
pub struct PixelExplanation {
    pub pixel: [u32; 2],
    /// Exactly the value the render's EXR holds for the pixel.
    pub color: [f32; 3],
    /// The eye rays the pixel rests on, each once; the pixel is about `Σ weight · color`.
    pub samples: Vec<SampleExplanation>,
    /// How the render sums them, exactly.
    pub sum: PixelSum,
}

/// The render's sum for the pixel: `color = (Σ_k w_k · samples[i_k].color) / divisor`, `(i_k,
/// w_k)` the `terms` in order, added to zero one after another in f32, bit for bit. (A point
/// that several squares of an adaptive pixel share is added once for each.)
#[derive(Clone, Debug, Serialize)]
pub struct PixelSum {
    pub terms: Vec<(usize, f32)>,
    pub divisor: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct SampleExplanation {
    /// The image point of the eye ray.
    pub position: [f32; 2],
    /// Its share of the pixel.
    pub weight: f32,
    /// The render's value for this eye ray.
    pub color: [f32; 3],
    pub ray: RayNode,
}

/// A ray and what it brings back.
#[derive(Clone, Debug, Serialize)]
pub struct RayNode {
    /// `primary`, `reflected` or `refracted`.
    pub kind: &'static str,
    pub depth: u32,
    pub origin: [f32; 3],
    pub direction: [f32; 3],
    /// The product of the `kr`/`kt` factors on the path down to this ray.
    pub weight: [f32; 3],
    /// What the ray returns (the background where it missed).
    pub color: [f32; 3],
    pub hit: Option<Box<HitNode>>,
}

/// The model's terms at a hit.
#[derive(Clone, Debug, Serialize)]
pub struct HitNode {
    pub t: f32,
    pub point: [f32; 3],
    /// The shading normal, facing the ray.
    pub normal: [f32; 3],
    pub shape: &'static str,
    /// Where the primitive was defined: `FILE:LINE:COL` (a mesh's triangle: its face's line; the
    /// mesh file alone where degenerate triangles were dropped from it).
    pub source: String,
    pub material: String,
    /// `ka·Ia`.
    pub ambient: [f32; 3],
    pub lights: Vec<LightEntry>,
    /// `F` where the material uses the Fresnel equation for `kr` and `kt`.
    pub fresnel: Option<f32>,
    /// The weights used: `kr_eff`, `kt_eff` (total internal reflection moves `kt` to `kr`; zero
    /// where no ray is spawned, at the depth limit).
    pub kr: [f32; 3],
    pub kt: [f32; 3],
    pub reflected: Option<Box<RayNode>>,
    pub refracted: Option<Box<RayNode>>,
}

/// One light's entry at a hit: a point light's, a directional or spot light's terms, or an area
/// light's points.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum LightEntry {
    Point(LightTerm),
    Area(AreaTerm),
}

impl LightEntry {
    /// The light's number, from 1.
    pub fn light(&self) -> usize {
        match self {
            LightEntry::Point(t) => t.light,
            LightEntry::Area(a) => a.light,
        }
    }

    /// What the light adds to the local intensity.
    pub fn local(&self) -> [f32; 3] {
        match self {
            LightEntry::Point(t) => t.local,
            LightEntry::Area(a) => a.local,
        }
    }
}

/// An area light at a hit: one entry for each of its points, each shaped as a point light's.
#[derive(Clone, Debug, Serialize)]
pub struct AreaTerm {
    pub light: usize,
    /// `parallelogram` or `sphere`.
    pub area: &'static str,
    pub samples: u32,
    /// The whole light's `Ip` (each point has `Ip/samples`).
    pub intensity: [f32; 3],
    /// The mean of the points' `S` (0 for a point with no shadow ray): the `shadow` layer's
    /// share of this light.
    pub shadow: [f32; 3],
    /// The sum of the points' `local`.
    pub local: [f32; 3],
    pub points: Vec<LightTerm>,
}

/// One light's line at a hit: a point, directional or spot light, or one of an area light's
/// points.
#[derive(Clone, Debug, Serialize)]
pub struct LightTerm {
    /// Numbered from 1, as the `light<k>` layers.
    pub light: usize,
    #[serde(rename = "L")]
    pub l: [f32; 3],
    /// `None` for a light at infinity.
    pub distance: Option<f32>,
    /// `Ip` as it arrives (times a spot light's cone factor).
    pub intensity: [f32; 3],
    /// `d'`.
    pub attenuation: f32,
    pub n_dot_l: f32,
    /// `S_i`; `None` where no shadow ray was traced (`N·L ≤ 0`, or no light arrives).
    pub shadow: Option<[f32; 3]>,
    /// The surfaces the shadow ray crossed, in the order met, each with its `kt`.
    pub blockers: Vec<Blocker>,
    /// `kd (N·L)`.
    pub diffuse: [f32; 3],
    /// `R·V` (Blinn's highlight: `N·H`).
    pub r_dot_v: f32,
    /// `ks (R·V)^n`, `ks` from the Fresnel equation where the material uses it.
    pub specular: [f32; 3],
    /// `S_i · Ip / d' · (diffuse + specular)`.
    pub local: [f32; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct Blocker {
    pub source: String,
    pub kt: [f32; 3],
}

fn a3(v: Vec3A) -> [f32; 3] {
    v.to_array()
}

/// Explains pixel `(x, y)` of the scene as `render` renders it with `settings` (its sampling,
/// depth and every other setting, including a window, which must hold the pixel).
pub fn explain(scene: &Scene, settings: &RenderSettings, x: u32, y: u32) -> Result<PixelExplanation, String> {
    let img = *settings;
    let inside = |w: Window| (w.x0..w.x1).contains(&x) && (w.y0..w.y1).contains(&y);
    if x >= img.width || y >= img.height {
        return Err(format!("pixel {x},{y} is outside the {}x{} image", img.width, img.height));
    }
    if let Some(w) = img.window.filter(|&w| !inside(w)) {
        return Err(format!(
            "pixel {x},{y} is outside the window rendered (--crop or --tile): columns {}..{}, rows {}..{}",
            w.x0, w.x1, w.y0, w.y1
        ));
    }
    let color = pixel_color(scene, &img, x, y)?;
    let view = View::new(scene, &img);
    let PixelSamples { samples: eye, sum, divisor } = render::pixel_samples(scene, &img, &view, x, y)?;
    let mut tracer = Tracer::new(scene, img.max_depth.min(crate::limits::MAX_DEPTH));
    let mut tree = Tree { scene, nodes: Vec::new(), pending: Vec::new(), current: 0, blockers: Vec::new() };
    let samples = eye
        .into_iter()
        .map(|e| {
            let ray = view.eye_ray(e.position[0], e.position[1]);
            let sample = tracer.trace_primary_recorded(ray, &mut tree);
            SampleExplanation {
                position: e.position,
                weight: e.weight,
                color: sample.color.to_array(),
                ray: tree.finish(),
            }
        })
        .collect();
    Ok(PixelExplanation { pixel: [x, y], color, samples, sum: PixelSum { terms: sum, divisor } })
}

/// The render's value of pixel `(x, y)`: a window of that one pixel, rendered.
fn pixel_color(scene: &Scene, settings: &RenderSettings, x: u32, y: u32) -> Result<[f32; 3], String> {
    let one = RenderSettings {
        threads: Some(1),
        window: Some(Window { x0: x, x1: x + 1, y0: y, y1: y + 1 }),
        layers: Default::default(),
        ..*settings
    };
    let p = render::render(scene, &one, None)?.0.get(0, 0);
    Ok([p[0], p[1], p[2]])
}

/// A ray of the tree as it is recorded: its node, the local intensity at its hit (the
/// background where it missed) and its children's places among the nodes.
struct Recorded {
    node: RayNode,
    local: Rgb,
    reflected: Option<usize>,
    refracted: Option<usize>,
}

/// The recorder that builds a sample's ray tree: a node per ray, the tracer's pending rays
/// mirrored on a stack of their parents.
struct Tree<'a> {
    scene: &'a Scene,
    nodes: Vec<Recorded>,
    /// The node of the hit that pushed each pending ray, in the tracer's order.
    pending: Vec<usize>,
    /// The node being shaded.
    current: usize,
    /// The surfaces the current shadow ray crossed.
    blockers: Vec<Blocker>,
}

impl Tree<'_> {
    /// Where a primitive was defined, `FILE:LINE:COL`: for a mesh's triangle, its face's line.
    fn source(&self, prim: u32, sub: u32) -> String {
        match self.scene.origin_of(prim, sub) {
            Some(origin) => self.scene.sources.describe_origin(origin),
            None => "(unknown)".into(),
        }
    }

    fn hit_node(&mut self) -> Option<&mut HitNode> {
        self.nodes.get_mut(self.current).and_then(|n| n.node.hit.as_deref_mut())
    }

    /// The tree of the sample just traced, each ray's colour what it returns: `local + kt·I_t +
    /// kr·I_r` (to float rounding of the render's sum along each path).
    fn finish(&mut self) -> RayNode {
        fn build(nodes: &mut [Option<Recorded>], i: usize) -> RayNode {
            let Some(Recorded { mut node, local, reflected, refracted }) = nodes[i].take() else {
                unreachable!("each node is one ray's, built once")
            };
            let mut color = local;
            if let Some(h) = node.hit.as_deref_mut() {
                if let Some(r) = refracted.map(|r| build(nodes, r)) {
                    color += Rgb::from(h.kt) * Rgb::from(r.color);
                    h.refracted = Some(Box::new(r));
                }
                if let Some(r) = reflected.map(|r| build(nodes, r)) {
                    color += Rgb::from(h.kr) * Rgb::from(r.color);
                    h.reflected = Some(Box::new(r));
                }
            }
            node.color = color.to_array();
            node
        }
        let mut nodes: Vec<Option<Recorded>> = self.nodes.drain(..).map(Some).collect();
        build(&mut nodes, 0)
    }
}

impl Recorder for Tree<'_> {
    const BLOCKERS: bool = true;

    fn ray(&mut self, e: &RayEvent) {
        let Lineage { depth, kind, .. } = e.lineage;
        if depth == 0 {
            self.nodes.clear();
            self.pending.clear();
        }
        let at = self.nodes.len();
        if depth > 0 {
            let parent = self.pending.pop().unwrap_or(0);
            let p = &mut self.nodes[parent];
            match kind {
                RayKind::Reflected => p.reflected = Some(at),
                RayKind::Refracted | RayKind::Primary => p.refracted = Some(at),
            }
        }
        let kind = match kind {
            RayKind::Primary => "primary",
            RayKind::Reflected => "reflected",
            RayKind::Refracted => "refracted",
        };
        let Ray { origin, dir, .. } = *e.ray;
        let node = RayNode {
            kind,
            depth,
            origin: a3(origin),
            direction: a3(dir),
            weight: e.weight.to_array(),
            color: [0.0; 3],
            hit: None,
        };
        self.nodes.push(Recorded { node, local: Rgb::ZERO, reflected: None, refracted: None });
        self.current = at;
    }

    fn missed(&mut self, background: Rgb) {
        if let Some(n) = self.nodes.get_mut(self.current) {
            n.local = background;
        }
    }

    fn hit(&mut self, e: &HitEvent) {
        let scene = self.scene;
        let h = e.hit;
        let hit = HitNode {
            t: h.t,
            point: a3(e.surface.p),
            normal: a3(e.at.n),
            shape: shape_name(scene, h),
            source: self.source(h.prim, h.sub),
            material: scene.material_names.get(e.surface.material as usize).cloned().unwrap_or_default(),
            ambient: e.ambient.to_array(),
            lights: Vec::new(),
            fresnel: None,
            kr: [0.0; 3],
            kt: [0.0; 3],
            reflected: None,
            refracted: None,
        };
        if let Some(n) = self.nodes.get_mut(self.current) {
            n.node.hit = Some(Box::new(hit));
        }
    }

    fn blocker(&mut self, prim: u32, sub: u32, kt: Rgb) {
        let source = self.source(prim, sub);
        self.blockers.push(Blocker { source, kt: kt.to_array() });
    }

    fn light(&mut self, e: &LightEvent) {
        let at = e.at;
        let inc = e.incident;
        let lit = e.shadow.is_some();
        let r_dot_v = shade::highlight_cos(at.m.highlight, at.n, inc.l, at.v);
        let term = LightTerm {
            light: e.light + 1,
            l: a3(inc.l),
            distance: inc.distance.is_finite().then_some(inc.distance),
            intensity: inc.ip.to_array(),
            attenuation: inc.attenuation,
            n_dot_l: e.n_dot_l,
            shadow: e.shadow.map(|s| s.to_array()),
            blockers: std::mem::take(&mut self.blockers),
            diffuse: if lit { shade::diffuse(at.kd, e.n_dot_l).to_array() } else { [0.0; 3] },
            r_dot_v,
            specular: if lit && !is_black(e.ks_eff) {
                shade::specular(e.ks_eff, r_dot_v, at.m.n).to_array()
            } else {
                [0.0; 3]
            },
            local: (e.diffuse + e.specular).to_array(),
        };
        let light = &self.scene.lights[e.light];
        let Some(h) = self.hit_node() else { return };
        let Light::Area(a) = light else {
            h.lights.push(LightEntry::Point(term));
            return;
        };
        let same = matches!(h.lights.last(), Some(LightEntry::Area(t)) if t.light == e.light + 1);
        if !same {
            h.lights.push(LightEntry::Area(AreaTerm {
                light: e.light + 1,
                area: match a.shape {
                    AreaShape::Parallelogram { .. } => "parallelogram",
                    AreaShape::Sphere { .. } => "sphere",
                },
                samples: a.samples,
                intensity: a.intensity.to_array(),
                shadow: [0.0; 3],
                local: [0.0; 3],
                points: Vec::new(),
            }));
        }
        if let Some(LightEntry::Area(area)) = h.lights.last_mut() {
            area.points.push(term);
            // The tracer adds an area light's points up first, then the sum; its `S` is their
            // mean.
            let (mut sv, mut local) = (Rgb::ZERO, Rgb::ZERO);
            for p in &area.points {
                sv += Rgb::from(p.shadow.unwrap_or([0.0; 3]));
                local += Rgb::from(p.local);
            }
            area.shadow = (sv / a.samples.max(1) as f32).to_array();
            area.local = local.to_array();
        }
    }

    fn shaded(&mut self, local: Rgb) {
        if let Some(n) = self.nodes.get_mut(self.current) {
            n.local = local;
        }
    }

    fn secondary(&mut self, kr: Rgb, kt: Rgb, fresnel: Option<f32>) {
        if let Some(h) = self.hit_node() {
            (h.kr, h.kt, h.fresnel) = (kr.to_array(), kt.to_array(), fresnel);
        }
    }

    fn spawned(&mut self, _lineage: Lineage) {
        self.pending.push(self.current);
    }
}

/// What kind of primitive a hit is on.
fn shape_name(scene: &Scene, h: &crate::accel::Hit) -> &'static str {
    if h.sub != NO_SUB {
        return "triangle";
    }
    match scene.accel.shape_at(h) {
        Some(Shape::Sphere(_)) => "sphere",
        Some(Shape::Triangle(_)) => "triangle",
        Some(Shape::Cone(c)) if c.base_radius == c.apex_radius => "cylinder",
        Some(Shape::Cone(_)) => "cone",
        None => "primitive",
    }
}
