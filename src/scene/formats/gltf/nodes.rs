//! The node hierarchy of a glTF scene onto the builder: each node's transform (TRS or matrix)
//! times its parents'; a mesh placed by one node flattened into the scene, a mesh placed by
//! several read once and instanced; every triangle primitive (lists, strips, fans; other modes
//! a warning); the first camera (or the one named); the KHR_lights_punctual lights.

use super::file::{check_accessor, open, Doc};
use super::materials;
use crate::camera::Camera;
use crate::color::Rgb;
use crate::geometry::Triangle;
use crate::light::Light;
use crate::scene::builder::{SceneBuilder, TriangleSink};
use crate::scene::error::SceneError;
use crate::scene::files::Files;
use crate::scene::model::MeshGeom;
use glam::{Affine3A, Mat4, Vec3A};
use std::collections::HashMap;
use std::path::Path;

/// Which of the file's scenes and cameras to use (`--scene-index`, `--camera`).
#[derive(Clone, Debug, Default)]
pub struct GltfOptions {
    pub scene: Option<usize>,
    pub camera: Option<String>,
}

/// What a glTF file brought besides its geometry.
pub struct Found {
    /// The camera and, where it says one, the aspect ratio (width / height) it was made for.
    pub camera: Option<(Camera, Option<f32>)>,
    pub lights: Vec<Light>,
    /// What the file holds, for `glint check`.
    pub summary: Vec<String>,
}

/// A node placed in the scene: its index and its transform to the world.
struct Placed<'a> {
    node: gltf::Node<'a>,
    to_world: Affine3A,
}

/// The nodes of the scene, depth first, with their world transforms.
fn walk<'a>(scene: &gltf::Scene<'a>, place: Affine3A) -> Result<Vec<Placed<'a>>, String> {
    let mut out = Vec::new();
    let mut seen = vec![false; scene.nodes().map(|n| n.index() + 1).max().unwrap_or(0)];
    let mut stack: Vec<(gltf::Node, Affine3A)> = scene.nodes().map(|n| (n, place)).collect();
    stack.reverse();
    while let Some((node, parent)) = stack.pop() {
        let i = node.index();
        if seen.len() <= i {
            seen.resize(i + 1, false);
        }
        if std::mem::replace(&mut seen[i], true) {
            return Err(format!(
                "nodes[{i}]: appears twice in the scene's hierarchy (a node has one parent)"
            ));
        }
        let local = Affine3A::from_mat4(Mat4::from_cols_array_2d(&node.transform().matrix()));
        let to_world = parent * local;
        if !to_world.is_finite() {
            return Err(format!("nodes[{i}]: its transform is not finite"));
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, to_world));
        }
        out.push(Placed { node, to_world });
    }
    Ok(out)
}

/// The triangles of one primitive, as vertex index triples, from its mode; `None` for modes that
/// are not triangles.
fn triangles(mode: gltf::mesh::Mode, indices: &[u32]) -> Option<Vec<[u32; 3]>> {
    use gltf::mesh::Mode;
    let n = indices.len();
    Some(match mode {
        Mode::Triangles => indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i], indices[i + 1], indices[i + 2]]
                } else {
                    [indices[i + 1], indices[i], indices[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => {
            (1..n.saturating_sub(1)).map(|i| [indices[0], indices[i], indices[i + 1]]).collect()
        }
        _ => return None,
    })
}

/// Reads the file's materials once each, by index; those named as an override names them are
/// the override's.
struct Materials<'o> {
    ids: HashMap<usize, (u32, u32)>,
    overrides: &'o dyn Fn(&str) -> Option<u32>,
}

impl Materials<'_> {
    fn get(&mut self, mat: gltf::Material, d: &Doc, b: &mut SceneBuilder) -> Result<(u32, u32), String> {
        let Some(i) = mat.index() else { return Ok((b.default_material(), 0)) };
        if let Some(&id) = self.ids.get(&i) {
            return Ok(id);
        }
        let name = mat.name().map(str::to_string).unwrap_or_else(|| format!("materials[{i}]"));
        let id = match (self.overrides)(&name) {
            Some(id) => (id, 0),
            None => {
                let (m, set) = materials::material(&mat, d, b).map_err(|e| format!("materials[{i}]: {e}"))?;
                let id = b.add_material(m);
                b.name_material(id, &name);
                (id, set)
            }
        };
        self.ids.insert(i, id);
        Ok(id)
    }
}

/// The triangles of mesh `mesh` into `sink`, transformed by `to_world`; returns (added, dropped).
fn add_mesh(
    mesh: &gltf::Mesh,
    d: &Doc,
    to_world: &Affine3A,
    mats: &mut Materials,
    b: &mut SceneBuilder,
    into: Option<&mut MeshGeom>,
) -> Result<(usize, usize), String> {
    let mut local = MeshGeom::default();
    let (mut added, mut dropped) = (0, 0);
    let linear = to_world.matrix3;
    let normal_m = linear.inverse().transpose();
    let mirrored = linear.determinant() < 0.0;
    for prim in mesh.primitives() {
        let at = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
        let (material, set) = mats.get(prim.material(), d, b)?;
        for (_, a) in prim.attributes() {
            check_accessor(&a, &d.buffers).map_err(|e| format!("{at}: {e}"))?;
        }
        if let Some(a) = prim.indices() {
            check_accessor(&a, &d.buffers).map_err(|e| format!("{at}: {e}"))?;
        }
        let reader = prim.reader(|buf| d.buffers.get(buf.index()).map(|v| &v[..]));
        let Some(positions) = reader.read_positions() else { return Err(format!("{at}: has no POSITION")) };
        let positions: Vec<Vec3A> = positions.map(|p| to_world.transform_point3a(Vec3A::from(p))).collect();
        let normals: Option<Vec<Vec3A>> = reader
            .read_normals()
            .map(|ns| ns.map(|n| (normal_m * Vec3A::from(n)).normalize_or_zero()).collect());
        let uvs: Option<Vec<[f32; 2]>> =
            reader.read_tex_coords(set).map(|t| t.into_f32().map(|[u, v]| [u, 1.0 - v]).collect());
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..positions.len() as u32).collect(),
        };
        let Some(tris) = triangles(prim.mode(), &indices) else {
            b.warn(format!("{at}: mode {:?} is not rendered: glint renders triangles only", prim.mode()));
            continue;
        };
        let n = positions.len();
        for mut t in tris {
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= n) {
                return Err(format!("{at}: index {bad} is out of range ({n} vertices)"));
            }
            if mirrored {
                t.swap(1, 2);
            }
            let [i, j, k] = t.map(|i| i as usize);
            let ns = normals.as_ref().and_then(|ns| Some([*ns.get(i)?, *ns.get(j)?, *ns.get(k)?]));
            let ns = ns.filter(|ns| ns.iter().all(|n| n.is_finite() && *n != Vec3A::ZERO));
            let uv = uvs.as_ref().and_then(|u| Some([*u.get(i)?, *u.get(j)?, *u.get(k)?]));
            let tri = Triangle::new(positions[i], positions[j], positions[k]);
            let ok = match into {
                Some(_) => local.add_triangle(tri, ns, uv, material),
                None => b.add_triangle(tri, ns, uv, material),
            };
            if ok {
                added += 1;
            } else {
                dropped += 1;
            }
        }
    }
    if let Some(geom) = into {
        *geom = local;
    }
    Ok((added, dropped))
}

/// The camera of a placed node, and the aspect ratio it was made for.
fn camera_of(cam: &gltf::Camera, to_world: &Affine3A) -> Result<(Camera, Option<f32>), String> {
    let eye = to_world.transform_point3a(Vec3A::ZERO);
    let forward = to_world.transform_vector3a(-Vec3A::Z);
    let up = to_world.transform_vector3a(Vec3A::Y);
    let at = format!("cameras[{}]", cam.index());
    match cam.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let camera = Camera::look_at(eye, eye + forward, up, p.yfov().to_degrees());
            let camera = camera.ok_or_else(|| format!("{at}: a degenerate view or yfov {}", p.yfov()))?;
            let aspect = p.aspect_ratio().map(|a| check_aspect(a, &format!("{at}.perspective.aspectRatio")));
            Ok((camera, aspect.transpose()?))
        }
        gltf::camera::Projection::Orthographic(o) => {
            let camera = Camera::orthographic(eye, eye + forward, up, 2.0 * o.ymag());
            let camera = camera.ok_or_else(|| format!("{at}: a degenerate view or ymag {}", o.ymag()))?;
            let aspect = (o.ymag() != 0.0).then(|| (o.xmag() / o.ymag()).abs());
            let aspect = aspect.map(|a| check_aspect(a, &format!("{at}.orthographic.xmag / ymag")));
            Ok((camera, aspect.transpose()?))
        }
    }
}

/// An aspect ratio (width / height) that makes an image of the default width, 640 pixels, inside
/// the image limits.
fn check_aspect(a: f32, at: &str) -> Result<f32, String> {
    let side = crate::limits::MAX_IMAGE_SIDE as f32;
    let (lo, hi) = (640.0 / side, 640.0);
    match a.is_finite() && (lo..=hi).contains(&a) {
        true => Ok(a),
        false => Err(format!(
            "{at}: {a:e} would make a 640-pixel-wide image {:e} pixels high: it must lie between {lo} and {hi}",
            640.0 / a
        )),
    }
}

/// The light of a placed node: colour times intensity as `Ip`, the inverse square law as
/// attenuation (0, 0, 1); `range` is not used (the extension lets renderers ignore it). Negative
/// or non-finite colours and intensities are errors; a spot whose inner cone is wider than its
/// outer one is a warning (its edge is then hard).
fn light_of(
    l: &gltf::khr_lights_punctual::Light,
    to_world: &Affine3A,
    warnings: &mut Vec<String>,
) -> Result<Light, String> {
    use gltf::khr_lights_punctual::Kind;
    let at = format!("extensions.KHR_lights_punctual.lights[{}]", l.index());
    let [r, g, bl] = l.color();
    if !(l.color().iter().all(|c| c.is_finite() && *c >= 0.0)) {
        return Err(format!("{at}.color: must be finite and not negative, not {:?}", l.color()));
    }
    if !(l.intensity().is_finite() && l.intensity() >= 0.0) {
        return Err(format!("{at}.intensity: must be finite and not negative, not {}", l.intensity()));
    }
    let intensity = Rgb::new(r, g, bl) * l.intensity();
    let position = to_world.transform_point3a(Vec3A::ZERO);
    let direction = to_world.transform_vector3a(-Vec3A::Z).normalize_or_zero();
    Ok(match l.kind() {
        Kind::Directional => Light::Directional { direction, intensity },
        Kind::Point => Light::Point { position, intensity, kc: 0.0, kl: 0.0, kq: 1.0 },
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            let right = std::f32::consts::FRAC_PI_2;
            if !(0.0..=right).contains(&outer_cone_angle) || !(0.0..=right).contains(&inner_cone_angle) {
                return Err(format!(
                    "{at}.spot: the cone angles must lie between 0 and π/2, not inner {inner_cone_angle}, outer {outer_cone_angle}"
                ));
            }
            if inner_cone_angle > outer_cone_angle {
                warnings.push(format!(
                    "{at}.spot: innerConeAngle {inner_cone_angle} is wider than outerConeAngle {outer_cone_angle}: the cone's edge is hard, at the outer angle"
                ));
            }
            Light::Spot {
                position,
                direction,
                cos_cutoff: outer_cone_angle.cos(),
                exponent: 0.0,
                cos_inner: Some(inner_cone_angle.cos()),
                intensity,
                kc: 0.0,
                kl: 0.0,
                kq: 1.0,
            }
        }
    })
}

/// Reads the glTF file at `path` into `b`, every node placed by `place` first; materials whose
/// names `overrides` knows take its ids. The gltf crate runs behind a guard that turns a panic
/// inside it into an error (the accessors are checked first, so that none is known to happen).
pub fn read(
    path: &Path,
    b: &mut SceneBuilder,
    place: Affine3A,
    opts: &GltfOptions,
    overrides: &dyn Fn(&str) -> Option<u32>,
) -> Result<Found, String> {
    crate::scene::formats::guard::guarded("glTF (gltf)", || read_unguarded(path, b, place, opts, overrides))?
}

fn read_unguarded(
    path: &Path,
    b: &mut SceneBuilder,
    place: Affine3A,
    opts: &GltfOptions,
    overrides: &dyn Fn(&str) -> Option<u32>,
) -> Result<Found, String> {
    let d = open(path, b.files())?;
    let count = d.doc.scenes().len();
    let scene = match opts.scene {
        Some(i) => d
            .doc
            .scenes()
            .nth(i)
            .ok_or_else(|| format!("--scene-index {i}: the file has {count} scene(s), from 0"))?,
        None => d.doc.default_scene().or_else(|| d.doc.scenes().next()).ok_or("the file has no scene")?,
    };
    let placed = walk(&scene, place)?;
    let mut uses: HashMap<usize, usize> = HashMap::new();
    for p in &placed {
        if let Some(m) = p.node.mesh() {
            *uses.entry(m.index()).or_default() += 1;
        }
    }
    let file = b.source_file(&path.display().to_string());
    b.source(file, 0, 0);
    let mut mats = Materials { ids: HashMap::new(), overrides };
    let mut instanced: HashMap<usize, u32> = HashMap::new();
    let (mut triangles, mut dropped, mut instances) = (0, 0, 0);
    for p in &placed {
        let Some(mesh) = p.node.mesh() else { continue };
        if uses[&mesh.index()] == 1 {
            let (a, dr) = add_mesh(&mesh, &d, &p.to_world, &mut mats, b, None)?;
            triangles += a;
            dropped += dr;
            continue;
        }
        let id = match instanced.get(&mesh.index()) {
            Some(&id) => id,
            None => {
                let mut geom = MeshGeom::default();
                let (a, dr) = add_mesh(&mesh, &d, &Affine3A::IDENTITY, &mut mats, b, Some(&mut geom))?;
                triangles += a * uses[&mesh.index()];
                dropped += dr;
                let id = b.add_mesh(geom, file);
                instanced.insert(mesh.index(), id);
                id
            }
        };
        b.add_instance(id, p.to_world, None);
        instances += 1;
    }
    if dropped > 0 {
        b.inexact(file);
        b.warn(format!("{}: dropped {dropped} degenerate triangle(s)", path.display()));
    }
    let cameras: Vec<&Placed> = placed.iter().filter(|p| p.node.camera().is_some()).collect();
    let camera = match chosen(&cameras, opts.camera.as_deref())? {
        Some(p) => Some(camera_of(&p.node.camera().ok_or("a camera node lost its camera")?, &p.to_world)?),
        None => None,
    };
    let mut lights = Vec::new();
    let mut warnings = Vec::new();
    for p in &placed {
        if let Some(l) = p.node.light() {
            lights.push(light_of(&l, &p.to_world, &mut warnings)?);
        }
    }
    for w in warnings {
        b.warn(w);
    }
    let mut summary = vec![
        format!("glTF: scene {} of {count}, {} node(s)", scene.index(), placed.len()),
        format!(
            "glTF: {} mesh(es), {} of them instanced ({instances} instance(s)), {triangles} triangle(s) placed",
            uses.len(),
            instanced.len()
        ),
        format!("glTF: {} camera(s), {} light(s)", cameras.len(), lights.len()),
    ];
    summary.extend(summary_of(&placed, &cameras));
    Ok(Found { camera, lights, summary })
}

/// The camera asked for (`--camera NAME`: by its node's or its own name), else the first.
fn chosen<'p, 'a>(cameras: &[&'p Placed<'a>], name: Option<&str>) -> Result<Option<&'p Placed<'a>>, String> {
    let Some(name) = name else { return Ok(cameras.first().copied()) };
    let named = |p: &&&Placed| {
        p.node.name() == Some(name)
            || p.node.camera().and_then(|c| c.name().map(str::to_string)).as_deref() == Some(name)
    };
    match cameras.iter().find(named).copied() {
        Some(p) => Ok(Some(p)),
        None => {
            let names: Vec<String> =
                cameras.iter().filter_map(|p| p.node.name().map(|n| format!("\"{n}\""))).collect();
            Err(format!(
                "--camera {name}: no camera of that name (the scene's: {})",
                if names.is_empty() { "none".into() } else { names.join(", ") }
            ))
        }
    }
}

/// `glint check`'s lines for each camera and light, by node.
fn summary_of(placed: &[Placed], cameras: &[&Placed]) -> Vec<String> {
    let named = |p: &Placed, what: String| {
        format!("glTF: {what} at nodes[{}] \"{}\"", p.node.index(), p.node.name().unwrap_or(""))
    };
    let mut summary = Vec::new();
    for p in cameras {
        let kind = p.node.camera().map_or("", |c| match c.projection() {
            gltf::camera::Projection::Perspective(_) => "perspective",
            gltf::camera::Projection::Orthographic(_) => "orthographic",
        });
        summary.push(named(p, format!("{kind} camera")));
    }
    for p in placed.iter().filter(|p| p.node.light().is_some()) {
        use gltf::khr_lights_punctual::Kind;
        let kind = p.node.light().map_or("", |l| match l.kind() {
            Kind::Directional => "directional",
            Kind::Point => "point",
            Kind::Spot { .. } => "spot",
        });
        summary.push(named(p, format!("{kind} light")));
    }
    summary
}

/// A glTF file as a scene of its own: its camera (or one framing it, as for a bare OBJ), the
/// image 640 pixels wide at the camera's aspect ratio, its lights (or a bare OBJ's), no ambient
/// light where it has lights of its own (glTF has none), a neutral grey background.
pub fn bare(path: &Path, files: &Files, opts: &GltfOptions) -> Result<SceneBuilder, SceneError> {
    let label = path.display().to_string();
    let placeholder = Camera::look_at(Vec3A::Z, Vec3A::ZERO, Vec3A::Y, 35.0)
        .ok_or_else(|| SceneError::whole(&label, "cannot set up a camera"))?;
    let mut b = SceneBuilder::new(placeholder, files.clone());
    let found =
        read(path, &mut b, Affine3A::IDENTITY, opts, &|_| None).map_err(|e| SceneError::whole(&label, e))?;
    b.set_background(Rgb::splat(0.18));
    let had_camera = found.camera.is_some();
    let aspect = match found.camera {
        Some((camera, aspect)) => {
            b.set_camera(camera);
            aspect
        }
        None => None,
    };
    if let Some(a) = aspect.filter(|a| a.is_finite() && *a > 0.0) {
        let s = b.settings_mut();
        s.aspect = Some(a);
        (s.width, s.height) = s.one_side(Some(640), None).unwrap_or((640, 480));
    }
    if !had_camera {
        let (lo, hi) = b
            .scene_bounds()
            .ok_or_else(|| SceneError::whole(&label, "the scene has no triangles to frame"))?;
        b.frame(lo, hi).map_err(|e| SceneError::whole(&label, e))?;
    }
    if found.lights.is_empty() {
        crate::scene::formats::bare::auto_lights(&mut b);
    } else {
        for l in found.lights {
            b.add_light(l);
        }
    }
    for line in found.summary {
        b.note(line);
    }
    Ok(b)
}
