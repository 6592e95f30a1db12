//! `glint explain`: one pixel as the render makes it, every sample with its whole ray tree and,
//! at every hit, each term of the model with its value: why the pixel has its colour.
//!
//! The pixel's colour is the render's own (a one-pixel window of it, which equals the full
//! render there); its samples are the render's, with the render's weights. Each sample's tree is
//! traced again here, recursively, with the tracer's rules (the same surfaces, shading functions,
//! ray offsets and shadow segments), so that its colours agree with the render's to float
//! rounding: the render sums the same products along each path in another order.

use crate::accel::{Hit, Visit, NO_SUB};
use crate::color::{is_black, Rgb};
use crate::geometry::{Ray, Shape};
use crate::light::{AreaShape, Incident, Light};
use crate::render::{self, RenderOptions};
use crate::scene::{Sampling, Scene, Window};
use crate::shade;
use crate::trace::{shadow_segment, spawned_ray, At};
use glam::Vec3A;
use serde::Serialize;
use std::cell::RefCell;
use std::collections::HashMap;

/// A pixel explained: the `--json` document of `glint explain`.
#[derive(Clone, Debug, Serialize)]
pub struct PixelExplanation {
    pub pixel: [u32; 2],
    /// Exactly the value the render's EXR holds for the pixel.
    pub color: [f32; 3],
    /// The pixel's colour is `Σ weight · color` over these.
    pub samples: Vec<SampleExplanation>,
}

#[derive(Clone, Debug, Serialize)]
pub struct SampleExplanation {
    /// The image point of the eye ray.
    pub position: [f32; 2],
    pub weight: f32,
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

/// Explains pixel `(x, y)` of the scene as `render` renders it (its sampling, depth and every
/// setting of `scene.image`, including a crop, which must hold the pixel).
pub fn explain(scene: &Scene, x: u32, y: u32) -> Result<PixelExplanation, String> {
    let img = scene.image;
    let inside = |w: Window| (w.x0..w.x1).contains(&x) && (w.y0..w.y1).contains(&y);
    if x >= img.width || y >= img.height {
        return Err(format!("pixel {x},{y} is outside the {}x{} image", img.width, img.height));
    }
    if let Some(w) = img.crop.filter(|&w| !inside(w)) {
        return Err(format!(
            "pixel {x},{y} is outside the window rendered (--crop or --tile): columns {}..{}, rows {}..{}",
            w.x0, w.x1, w.y0, w.y1
        ));
    }
    let color = pixel_color(scene, x, y)?;
    let raster = render::raster_for(scene, &img);
    let (fx, fy) = (x as f32, y as f32);
    let places: Vec<([f32; 2], f32)> = match img.sampling {
        Sampling::Centre => vec![([fx + 0.5, fy + 0.5], 1.0)],
        Sampling::Stratified => (0..img.samples)
            .map(|s| {
                let (ox, oy) = render::sample_offset(x, y, s, img.samples);
                ([fx + ox, fy + oy], 1.0 / img.samples as f32)
            })
            .collect(),
        Sampling::Corners => [[fx, fy], [fx + 1.0, fy], [fx, fy + 1.0], [fx + 1.0, fy + 1.0]]
            .into_iter()
            .map(|p| (p, 0.25))
            .collect(),
        Sampling::Adaptive => render::pixel_points(scene, &raster, x, y)?,
    };
    let max_depth = img.max_depth.min(crate::limits::MAX_DEPTH);
    let tracer = Explainer { scene, max_depth, faces: Default::default() };
    let samples = places
        .into_iter()
        .map(|(position, weight)| {
            let ray = scene.camera.primary_ray(&raster, position[0], position[1]);
            let node = tracer.primary(ray);
            SampleExplanation { position, weight, color: node.color, ray: node }
        })
        .collect();
    Ok(PixelExplanation { pixel: [x, y], color, samples })
}

/// The render's value of pixel `(x, y)`: a window of that one pixel, rendered.
fn pixel_color(scene: &Scene, x: u32, y: u32) -> Result<[f32; 3], String> {
    let opts = RenderOptions {
        threads: Some(1),
        window: Some(Window { x0: x, x1: x + 1, y0: y, y1: y + 1 }),
        layers: Some(Default::default()),
        ..Default::default()
    };
    let p = render::render(scene, &opts)?.0.get(0, 0);
    Ok([p[0], p[1], p[2]])
}

/// The tracer's recursion, recorded.
struct Explainer<'a> {
    scene: &'a Scene,
    max_depth: u32,
    /// For each mesh file met, the line of the face of each of its triangles, read once.
    faces: RefCell<HashMap<u32, Option<Vec<u32>>>>,
}

impl Explainer<'_> {
    /// Where a primitive was defined, `FILE:LINE:COL`: for a mesh's triangle, its face's line.
    fn source(&self, prim: u32, sub: u32) -> String {
        let sources = &self.scene.sources;
        let Some(origin) = self.scene.origin_of(prim, sub) else { return "(unknown)".into() };
        let line = origin.triangle.and_then(|k| {
            let mut faces = self.faces.borrow_mut();
            let lines = faces
                .entry(origin.place.file)
                .or_insert_with(|| face_lines(&sources.files[origin.place.file as usize]));
            lines.as_ref().and_then(|l| l.get(k as usize).copied())
        });
        match line {
            Some(line) => format!("{}:{line}:1", sources.files[origin.place.file as usize]),
            None => sources.describe(origin.place),
        }
    }

    fn primary(&self, ray: Ray) -> RayNode {
        if !ray.is_valid() {
            // The render never traces a non-finite eye ray: it sees nothing, not the background.
            return RayNode {
                kind: "primary",
                depth: 0,
                origin: a3(ray.origin),
                direction: a3(ray.dir),
                weight: [1.0; 3],
                color: [0.0; 3],
                hit: None,
            };
        }
        self.ray("primary", ray, 0, Rgb::ONE)
    }

    fn ray(&self, kind: &'static str, ray: Ray, depth: u32, weight: Rgb) -> RayNode {
        let scene = self.scene;
        let hit = scene.accel.closest_hit(&ray);
        let (color, hit) = match hit {
            None => (scene.image.background, None),
            Some(h) => {
                let node = self.hit(&ray, &h, depth, weight);
                (node.0, Some(Box::new(node.1)))
            }
        };
        RayNode {
            kind,
            depth,
            origin: a3(ray.origin),
            direction: a3(ray.dir),
            weight: weight.to_array(),
            color: color.to_array(),
            hit,
        }
    }

    /// The terms at hit `h` of `ray` (`Tracer::shade_hit`, recorded), and what the ray returns.
    fn hit(&self, ray: &Ray, h: &Hit, depth: u32, weight: Rgb) -> (Rgb, HitNode) {
        let scene = self.scene;
        let s = scene.surface(h, ray);
        let m = &scene.materials[s.material as usize];
        let (n, ng, mu) = shade::facing(ray.dir, s.ns, s.ng, m.ior);
        let v = -ray.dir;
        let (ka, kd, ks_tex) = m.coefficients_at(s.uv, &scene.textures);
        let mut node = HitNode {
            t: h.t,
            point: a3(s.p),
            normal: a3(n),
            shape: shape_name(scene, h),
            source: self.source(h.prim, h.sub),
            material: scene.material_names.get(s.material as usize).cloned().unwrap_or_default(),
            ambient: [0.0; 3],
            lights: Vec::new(),
            fresnel: None,
            kr: [0.0; 3],
            kt: [0.0; 3],
            reflected: None,
            refracted: None,
        };
        if m.unlit {
            node.ambient = kd.to_array(); // MTL's illum 0: kd, no lighting, no rays
            return (kd, node);
        }
        let ambient = m.ambient_term(ka, scene.ambient);
        node.ambient = ambient.to_array();
        let mut local_sum = ambient;
        let at = At { p: s.p, n, ng, v, mu, m, kd, ks_tex };
        for (i, light) in scene.lights.iter().enumerate() {
            let mut points = Vec::new();
            light.for_each_incident(s.p, i, |inc, share| {
                points.push((self.light_term(i, &inc, &at), share));
            });
            match light {
                Light::Area(a) => {
                    let mut area = AreaTerm {
                        light: i + 1,
                        area: match a.shape {
                            AreaShape::Parallelogram { .. } => "parallelogram",
                            AreaShape::Sphere { .. } => "sphere",
                        },
                        samples: a.samples,
                        intensity: a.intensity.to_array(),
                        shadow: [0.0; 3],
                        local: [0.0; 3],
                        points: Vec::with_capacity(points.len()),
                    };
                    let (mut sv, mut local) = (Rgb::ZERO, Rgb::ZERO);
                    for (term, share) in points {
                        sv += Rgb::from(term.shadow.unwrap_or([0.0; 3])) * share;
                        local += Rgb::from(term.local);
                        area.points.push(term);
                    }
                    (area.shadow, area.local) = (sv.to_array(), local.to_array());
                    // The tracer adds an area light's points up first, then the sum.
                    local_sum += local;
                    node.lights.push(LightEntry::Area(area));
                }
                _ => {
                    for (term, _) in points {
                        local_sum += Rgb::from(term.local);
                        node.lights.push(LightEntry::Point(term));
                    }
                }
            }
        }
        let mut color = local_sum;
        if depth < self.max_depth {
            let shade::Secondary { kr, kt, fresnel, refracted } =
                shade::secondary(m.kr, m.kt, m.fresnel, ray.dir, n, mu);
            node.fresnel = fresnel;
            node.kr = kr.to_array();
            node.kt = kt.to_array();
            if let Some(dir) = refracted {
                if let Some(r) = self.spawn(s.p, -ng, dir, weight * kt, "refracted", depth + 1) {
                    color += kt * Rgb::from(r.color);
                    node.refracted = Some(Box::new(r));
                }
            }
            if !is_black(kr) {
                let dir = shade::reflect(ray.dir, n);
                if let Some(r) = self.spawn(s.p, ng, dir, weight * kr, "reflected", depth + 1) {
                    color += kr * Rgb::from(r.color);
                    node.reflected = Some(Box::new(r));
                }
            }
        }
        (color, node)
    }

    /// One incident's terms at a hit (the body of `Tracer::shade_hit`'s light loop, recorded).
    fn light_term(&self, i: usize, inc: &Incident, at: &At) -> LightTerm {
        let At { p, n, ng, v, mu, m, kd, ks_tex } = *at;
        let n_dot_l = n.dot(inc.l);
        let ks = if m.fresnel { Rgb::splat(shade::fresnel(n_dot_l, mu)) } else { ks_tex };
        let r_dot_v = shade::highlight_cos(m.highlight, n, inc.l, v);
        let lit = n_dot_l > 0.0 && !is_black(inc.ip_over_d);
        let mut term = LightTerm {
            light: i + 1,
            l: a3(inc.l),
            distance: inc.distance.is_finite().then_some(inc.distance),
            intensity: inc.ip.to_array(),
            attenuation: inc.attenuation,
            n_dot_l,
            shadow: None,
            blockers: Vec::new(),
            diffuse: if lit { shade::diffuse(kd, n_dot_l).to_array() } else { [0.0; 3] },
            r_dot_v,
            specular: if lit && !is_black(ks) {
                shade::specular(ks, r_dot_v, m.n).to_array()
            } else {
                [0.0; 3]
            },
            local: [0.0; 3],
        };
        if lit {
            let (sv, blockers) = self.transmission(p, ng, inc.l, inc.distance);
            term.shadow = Some(sv.to_array());
            term.blockers = blockers;
            if !is_black(sv) {
                let lobe = shade::Lobe { kd, ks_eff: ks, n: m.n, highlight: m.highlight };
                let (d, sp) = shade::local(sv, inc.ip_over_d, &lobe, &shade::Frame { n, l: inc.l, v });
                term.local = (d + sp).to_array();
            }
        }
        term
    }

    /// A spawned ray traced, unless the tracer would not trace it (`Tracer::spawn`).
    fn spawn(
        &self,
        p: Vec3A,
        side: Vec3A,
        dir: Vec3A,
        weight: Rgb,
        kind: &'static str,
        depth: u32,
    ) -> Option<RayNode> {
        spawned_ray(p, side, dir, weight).map(|ray| self.ray(kind, ray, depth, weight))
    }

    /// `S` towards a light and the surfaces that make it (`Tracer::transmission`, recorded).
    fn transmission(&self, p: Vec3A, ng: Vec3A, l: Vec3A, distance: f32) -> (Rgb, Vec<Blocker>) {
        let scene = self.scene;
        let ray = match shadow_segment(p, ng, l, distance) {
            Ok(ray) => ray,
            Err(s) => return (s, Vec::new()),
        };
        let mut s = Rgb::ONE;
        let mut blockers = Vec::new();
        let blocked = scene.accel.occluded_by_at(&ray, |prim, sub, _| {
            let kt = scene.materials[scene.material_of(prim, sub) as usize].kt;
            s *= kt;
            blockers.push(Blocker { source: self.source(prim, sub), kt: kt.to_array() });
            if is_black(s) {
                Visit::Stop
            } else {
                Visit::Continue
            }
        });
        (if blocked { Rgb::ZERO } else { s }, blockers)
    }
}

/// The line of the face of each triangle of an OBJ file, in file order: a face of `n` corners
/// makes `n - 2` triangles (a fan, as the readers triangulate). `None` where the file cannot
/// be read again.
fn face_lines(path: &str) -> Option<Vec<u32>> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("f") {
            let corners = words.count();
            out.extend(std::iter::repeat_n(i as u32 + 1, corners.saturating_sub(2)));
        }
    }
    Some(out)
}

/// What kind of primitive a hit is on.
fn shape_name(scene: &Scene, h: &Hit) -> &'static str {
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
