//! From the TOML file model to the render model ("build smart"): defaults applied, every number
//! checked (finite, in range), material names resolved to ids once, meshes loaded, the BVH built.

use super::check::Check;
use super::file::{self, SceneFile, Vec3Def};
use crate::camera::Camera;
use crate::geometry::{Cone, Triangle};
use crate::light::Light;
use crate::limits::MAX_POLYGON_VERTICES;
use crate::material::{Checker, Material};
use crate::names::{closest_name, quote};
use crate::scene::builder::{BuildNotes, PolygonOutcome, SceneBuilder};
use crate::scene::error::{SceneError, Source};
use crate::scene::files::Files;
use crate::scene::model::Scene;
use crate::scene::obj::mesh::{self, MeshCache, MeshKey, MeshStats};
use crate::scene::settings::{ImageField, Sampling};
use crate::scene::sources::Lines;
use glam::{Vec3, Vec3A};
use std::collections::HashMap;
use std::path::Path;
use toml::Spanned;

/// Parses the text into the file model; syntax errors, unknown keys and wrong types stop here.
/// Every unknown key is reported at once (serde's own check stops at the first).
pub fn parse(src: &Source) -> Result<SceneFile, SceneError> {
    toml::from_str::<SceneFile>(src.text).map_err(|e| {
        if e.message().starts_with("unknown field") {
            if let Some(all) = SceneError::collect(super::schema::unknown_keys(src)) {
                return all;
            }
        }
        let span = e.span().unwrap_or(0..0);
        // toml's message can run to several lines ("invalid string" / "expected ..."): one line.
        let parts: Vec<&str> = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        let msg = if parts.is_empty() { "invalid scene".to_string() } else { parts.join("; ") };
        src.error(span, msg)
    })
}

/// Resolves material names to ids.
struct Materials<'a> {
    ids: HashMap<&'a str, u32>,
}

impl Materials<'_> {
    fn resolve(
        &self,
        name: &Option<Spanned<String>>,
        builder: &mut SceneBuilder,
        check: &Check,
    ) -> Result<u32, SceneError> {
        match name {
            None => Ok(builder.default_material()),
            Some(n) => self.ids.get(n.get_ref().as_str()).copied().ok_or_else(|| {
                let mut msg = format!("unknown material \"{}\"", quote(n.get_ref()));
                if let Some(best) = closest_name(n.get_ref(), self.ids.keys().copied()) {
                    msg.push_str(&format!(" (did you mean \"{best}\"?)"));
                }
                check.err(n.span(), msg)
            }),
        }
    }
}

fn material(
    def: &file::MaterialDef,
    check: &Check,
    name: &str,
    b: &mut SceneBuilder,
    base: &Path,
) -> Result<Material, SceneError> {
    let mut m = Material::default();
    let what = |k: &str| format!("material \"{name}\": {k}");
    let scale = match &def.uv_scale {
        None => [1.0, 1.0],
        Some(v) => {
            let s = match v.get_ref().0[..] {
                [s] => [s, s],
                [u, w] => [u, w],
                _ => {
                    return Err(
                        check.err(v.span(), format!("{} takes a number or two ([u, v])", what("uv_scale")))
                    )
                }
            };
            if !s.iter().all(|x| x.is_finite()) {
                return Err(check.err(v.span(), format!("{} must be finite numbers", what("uv_scale"))));
            }
            s
        }
    };
    let mut texture = |t: &Option<Spanned<String>>,
                       key: &str|
     -> Result<Option<crate::texture::TextureRef>, SceneError> {
        let Some(t) = t else { return Ok(None) };
        let path = b.files.resolve(base, t.get_ref()).map_err(|e| check.err(t.span(), e))?;
        let id = b.texture(&path).map_err(|e| {
            check.err(t.span(), format!("{}: cannot read texture \"{}\": {e}", what(key), quote(t.get_ref())))
        })?;
        Ok(Some(crate::texture::TextureRef { id, scale, offset: [0.0, 0.0] }))
    };
    m.ka_texture = texture(&def.ka_texture, "ka_texture")?;
    m.kd_texture = texture(&def.kd_texture, "kd_texture")?;
    m.ks_texture = texture(&def.ks_texture, "ks_texture")?;
    if let Some(kd) = &def.kd {
        m.kd = check.rgb_def(kd, &what("kd"))?;
    }
    m.ka = match &def.ka {
        Some(ka) => check.rgb_def(ka, &what("ka"))?,
        None => m.kd,
    };
    if let Some(ks) = &def.ks {
        m.ks = check.coef(ks, &what("ks"))?;
    }
    if let Some(n) = &def.n {
        m.n = check.non_negative(n, &what("n"))?;
    }
    if let Some(kr) = &def.kr {
        m.kr = check.coef(kr, &what("kr"))?;
    }
    if let Some(kt) = &def.kt {
        m.kt = check.coef(kt, &what("kt"))?;
    }
    if let Some(ior) = &def.ior {
        m.ior = check.finite(ior, &what("ior"))?;
        if m.ior <= 0.0 {
            return Err(check.err(ior.span(), format!("{} must be positive, not {}", what("ior"), m.ior)));
        }
    }
    m.fresnel = def.fresnel.unwrap_or(false);
    if let Some(h) = &def.highlight {
        m.highlight = match h.get_ref().as_str() {
            "phong" => crate::shade::Highlight::Phong,
            "blinn" => crate::shade::Highlight::Blinn,
            other => {
                return Err(check.err(
                    h.span(),
                    format!(
                        "{}: unknown \"{}\" (use \"phong\" or \"blinn\")",
                        what("highlight"),
                        quote(other)
                    ),
                ))
            }
        };
    }
    if let Some(c) = &def.checker {
        let squares = check.finite(&c.squares, &what("checker.squares"))?;
        if squares <= 0.0 {
            return Err(check.err(c.squares.span(), format!("{} must be positive", what("checker.squares"))));
        }
        let kd = check.rgb_def(&c.kd, &what("checker.kd"))?;
        let ka = match &c.ka {
            Some(ka) => check.rgb_def(ka, &what("checker.ka"))?,
            None => kd,
        };
        m.checker = Some(Checker { squares, ka, kd });
    }
    Ok(m)
}

/// The camera of the file, checked.
fn camera(def: &SceneFile, check: &Check) -> Result<Camera, SceneError> {
    let Some(cam) = &def.camera else {
        return Err(check.err(0..0, "missing [camera] section (eye, look_at, fov)"));
    };
    let cam_span = cam.span();
    let cam = cam.get_ref();
    let eye = check.vec3(&cam.eye, "camera eye")?;
    let look_at = check.vec3(&cam.look_at, "camera look_at")?;
    let up = match &cam.up {
        Some(u) => check.direction(u, "camera up")?,
        None => Vec3A::Y,
    };
    if eye == look_at {
        return Err(check.err(cam.look_at.span(), "camera look_at must differ from eye"));
    }
    let hither = match &cam.hither {
        Some(h) => check.non_negative(h, "camera hither")?,
        None => 0.0,
    };
    let (key, fov) = match (&cam.fov, &cam.angle) {
        (Some(f), None) => ("fov", f),
        (None, Some(a)) => ("angle", a),
        (Some(_), Some(a)) => return Err(check.err(a.span(), "camera takes fov or angle, not both")),
        (None, None) => return Err(check.err(cam_span, "camera needs fov (vertical field of view, degrees)")),
    };
    let deg = check.finite(fov, &format!("camera {key}"))?;
    if !(deg > 0.0 && deg < 180.0) {
        return Err(check.err(
            fov.span(),
            format!("camera {key} must be between 0 and 180 degrees (exclusive), not {deg}"),
        ));
    }
    let camera = if key == "fov" {
        Camera::look_at(eye, look_at, up, deg).map(|mut c| {
            c.hither = hither;
            c
        })
    } else {
        Camera::nff(eye, look_at, up, deg, hither)
    };
    let camera = camera.ok_or_else(|| {
        let span = cam.up.as_ref().map_or(cam_span, |u| u.span());
        check.err(span, "camera up must not be parallel to the view direction")
    })?;
    Ok(camera)
}

/// The build of one file: its checks, the builder, and every error found so far (each item is
/// checked even after one fails, so that one run reports every independent mistake).
struct Build<'a> {
    check: Check<'a>,
    b: SceneBuilder,
    errors: Vec<SceneError>,
    materials: Materials<'a>,
    /// The folder relative paths start in.
    base: &'a Path,
    /// The file's lines and its id among the scene's sources: where each entry was defined.
    lines: Lines<'a>,
    file: u32,
}

impl<'a> Build<'a> {
    /// Runs `f` on each item, keeping its error and going on.
    fn each<T>(&mut self, items: &[T], mut f: impl FnMut(&mut Self, &T) -> Result<(), SceneError>) {
        for item in items {
            if let Err(e) = f(self, item) {
                self.errors.push(e);
            }
        }
    }

    /// The primitives added from now on come from the entry at byte `offset` of the file.
    fn source(&mut self, offset: usize) {
        let (line, col) = self.lines.at(offset);
        self.b.source(self.file, line, col);
    }

    fn material(&mut self, name: &Option<Spanned<String>>) -> Result<u32, SceneError> {
        self.materials.resolve(name, &mut self.b, &self.check)
    }
}

/// Builds the render model from the file model. `base` is the folder relative mesh paths start in.
/// Every item is checked even after one fails, and all the errors come back together.
/// Referenced files are read through `files`; the places of primitives are told by `lines` (of
/// `src`'s text, or of the file before `--set` was written into it).
pub fn build<'a>(
    def: SceneFile,
    src: &'a Source<'a>,
    lines: Lines<'a>,
    base: &'a Path,
    files: &Files,
) -> Result<(Scene, BuildNotes), SceneError> {
    let check = Check { src };
    let mut errors = Vec::new();
    let camera = camera(&def, &check).unwrap_or_else(|e| {
        errors.push(e);
        // A stand-in, so that the rest of the file is still checked.
        Camera {
            eye: Vec3A::Z,
            forward: -Vec3A::Z,
            right: Vec3A::X,
            up: Vec3A::Y,
            fov: crate::camera::Fov::Vertical { tan_half: 0.5 },
            hither: 0.0,
        }
    });
    let mut b = SceneBuilder::new(camera);
    b.files = files.clone();
    let file = b.sources.file(src.file);
    let materials = Materials { ids: HashMap::new() };
    let mut t = Build { check, b, errors, materials, base, lines, file };
    if let Err(e) = image(&def.image, &mut t) {
        t.errors.push(e);
    }
    if let Some(ia) = &def.ambient.intensity {
        match t.check.rgb_def(ia, "ambient intensity") {
            Ok(v) => t.b.ambient = v,
            Err(e) => t.errors.push(e),
        }
    }
    for (name, m) in &def.material {
        // A material in error still gets its name, so that its users do not report it unknown.
        let mat = material(m, &t.check, name, &mut t.b, base).unwrap_or_else(|e| {
            t.errors.push(e);
            Material::default()
        });
        let id = t.b.add_material(mat);
        t.b.name_material(id, name);
        t.materials.ids.insert(name.as_str(), id);
    }
    lights(&def, &mut t);
    t.each(&def.sphere, sphere);
    t.each(&def.cylinder, |t, c| {
        cone(
            t,
            ConeDef {
                base: &c.base,
                r0: &c.radius,
                apex: &c.apex,
                r1: &c.radius,
                inside_only: c.inside_only,
                material: &c.material,
                kind: "cylinder",
            },
        )
    });
    t.each(&def.cone, |t, c| {
        cone(
            t,
            ConeDef {
                base: &c.base,
                r0: &c.base_radius,
                apex: &c.apex,
                r1: &c.apex_radius,
                inside_only: c.inside_only,
                material: &c.material,
                kind: "cone",
            },
        )
    });
    t.each(&def.polygon, polygon);
    t.each(&def.triangle, triangle);
    t.each(&def.quad, quad);
    let cache = meshes(&def.mesh, &mut t);
    // The OBJ files as read are not needed any more: freed before the BVH build allocates (peak
    // memory for a 1M-triangle OBJ 7% lower).
    drop(cache);
    match SceneError::collect(t.errors) {
        Some(e) => Err(e),
        None => Ok(t.b.finish()),
    }
}

/// The `[image]` table onto the builder's settings, checked.
fn image(img: &file::ImageDef, t: &mut Build) -> Result<(), SceneError> {
    let (check, b) = (&t.check, &mut t.b);
    if let Some(w) = &img.width {
        b.image.width = *w.get_ref();
    }
    if let Some(h) = &img.height {
        b.image.height = *h.get_ref();
    }
    if let Some(s) = &img.samples {
        b.image.samples = *s.get_ref();
    }
    b.sampling_given = img.sampling.is_some();
    b.image.sampling = match &img.sampling {
        None => Sampling::for_samples(b.image.samples),
        Some(m) => Sampling::parse(m.get_ref()).map_err(|e| check.err(m.span(), e))?,
    };
    if let Some(t) = &img.threshold {
        b.image.adaptive.threshold = check.finite(t, "image threshold")?;
    }
    if let Some(d) = &img.adaptive_depth {
        b.image.adaptive.depth = *d.get_ref();
    }
    if let Some(d) = &img.max_depth {
        b.image.max_depth = *d.get_ref();
        if let Some(w) = b.image.cap_depth() {
            let (line, col) = check.src.line_col(d.span().start);
            b.warnings.push(format!("{}:{line}:{col}: {w}", check.src.file));
        }
    }
    if let Some(list) = &img.aov {
        for name in list.get_ref() {
            b.image.aov.add_name(name).map_err(|e| check.err(list.span(), e))?;
        }
    }
    if let Some(bg) = &img.background {
        b.image.background = check.rgb_def(bg, "image background")?;
    }
    if let Err((field, msg)) = b.image.validate() {
        let span = match field {
            ImageField::Width => img.width.as_ref().map(|v| v.span()),
            ImageField::Height => img.height.as_ref().map(|v| v.span()),
            ImageField::Samples => {
                img.samples.as_ref().map(|v| v.span()).or(img.sampling.as_ref().map(|v| v.span()))
            }
            ImageField::Threshold => img.threshold.as_ref().map(|v| v.span()),
            ImageField::AdaptiveDepth => img.adaptive_depth.as_ref().map(|v| v.span()),
        };
        return Err(check.err(span.unwrap_or(0..0), msg));
    }
    Ok(())
}

/// A light's `attenuation` (kc, kl, kq), checked: `[1, 0, 0]` when not given.
fn attenuation(check: &Check, a: &Option<Vec3Def>, what: &str) -> Result<(f32, f32, f32), SceneError> {
    match a {
        Some(a) => {
            let v = check.rgb_def(a, &format!("{what} attenuation"))?;
            if v == Vec3::ZERO {
                return Err(
                    check.err(a.span(), format!("{what} attenuation must not be all zero (d' would be 0)"))
                );
            }
            Ok((v.x, v.y, v.z))
        }
        None => Ok((1.0, 0.0, 0.0)),
    }
}

/// Lights in file order by kind: point lights, then directional lights, then spot lights.
fn lights(def: &SceneFile, t: &mut Build) {
    t.each(&def.point_light, |t, l| {
        let position = t.check.vec3(&l.position, "point_light position")?;
        let intensity = t.check.rgb_def(&l.intensity, "point_light intensity")?;
        let (kc, kl, kq) = attenuation(&t.check, &l.attenuation, "point_light")?;
        t.b.lights.push(Light::Point { position, intensity, kc, kl, kq });
        Ok(())
    });
    t.each(&def.directional_light, |t, l| {
        let direction = t.check.direction(&l.direction, "directional_light direction")?;
        let intensity = t.check.rgb_def(&l.intensity, "directional_light intensity")?;
        t.b.lights.push(Light::Directional { direction, intensity });
        Ok(())
    });
    t.each(&def.spot_light, |t, l| {
        let check = &t.check;
        let position = check.vec3(&l.position, "spot_light position")?;
        let direction = check.direction(&l.direction, "spot_light direction")?;
        let cutoff = check.finite(&l.cutoff, "spot_light cutoff")?;
        if !(cutoff > 0.0 && cutoff <= 90.0) {
            return Err(check.err(
                l.cutoff.span(),
                format!("spot_light cutoff is a half-angle in (0, 90] degrees, not {cutoff}"),
            ));
        }
        let exponent = match &l.exponent {
            Some(e) => check.non_negative(e, "spot_light exponent")?,
            None => 0.0,
        };
        let intensity = check.rgb_def(&l.intensity, "spot_light intensity")?;
        let (kc, kl, kq) = attenuation(check, &l.attenuation, "spot_light")?;
        let cos_cutoff = cutoff.to_radians().cos();
        t.b.lights.push(Light::Spot { position, direction, cos_cutoff, exponent, intensity, kc, kl, kq });
        Ok(())
    });
}

fn sphere(t: &mut Build, s: &file::SphereDef) -> Result<(), SceneError> {
    let center = t.check.vec3(&s.center, "sphere center")?;
    let radius = t.check.finite(&s.radius, "sphere radius")?;
    if radius <= 0.0 {
        return Err(t.check.err(s.radius.span(), format!("sphere radius must be positive, not {radius}")));
    }
    let m = t.material(&s.material)?;
    t.source(s.center.span().start);
    t.b.add_sphere(center, radius, s.inside_only.unwrap_or(false), m);
    Ok(())
}

/// A `[[cylinder]]` or `[[cone]]` as the keys they share: a cylinder's one radius is both.
struct ConeDef<'d> {
    base: &'d Vec3Def,
    r0: &'d Spanned<f32>,
    apex: &'d Vec3Def,
    r1: &'d Spanned<f32>,
    inside_only: Option<bool>,
    material: &'d Option<Spanned<String>>,
    kind: &'static str,
}

fn cone(t: &mut Build, c: ConeDef) -> Result<(), SceneError> {
    let kind = c.kind;
    let b0 = t.check.vec3(c.base, &format!("{kind} base"))?;
    let b1 = t.check.vec3(c.apex, &format!("{kind} apex"))?;
    let radius = |r: &Spanned<f32>| t.check.non_negative(r, &format!("{kind} radius"));
    let (v0, v1) = (radius(c.r0)?, radius(c.r1)?);
    let cone = Cone::new(b0, v0, b1, v1, c.inside_only.unwrap_or(false)).ok_or_else(|| {
        if b0 == b1 {
            t.check.err(c.apex.span(), format!("{kind} apex must differ from its base"))
        } else {
            t.check.err(c.r0.span(), format!("{kind} radii must not both be zero"))
        }
    })?;
    let m = t.material(c.material)?;
    t.source(c.base.span().start);
    t.b.add_cone(cone, m);
    Ok(())
}

fn polygon(t: &mut Build, pd: &file::PolygonDef) -> Result<(), SceneError> {
    let check = &t.check;
    let span = pd.vertices.span();
    if pd.vertices.get_ref().len() > MAX_POLYGON_VERTICES {
        return Err(check.err(span, format!("a polygon may have at most {MAX_POLYGON_VERTICES} vertices")));
    }
    let verts = pd
        .vertices
        .get_ref()
        .iter()
        .map(|v| check.triple(span.clone(), *v, "polygon vertices"))
        .collect::<Result<Vec<_>, _>>()?;
    let normals = match &pd.normals {
        Some(n) => {
            if n.get_ref().len() != verts.len() {
                return Err(check.err(
                    n.span(),
                    format!("polygon has {} vertices but {} normals", verts.len(), n.get_ref().len()),
                ));
            }
            let unit = |v: &[f32; 3]| {
                check
                    .triple(n.span(), *v, "polygon normals")?
                    .try_normalize()
                    .ok_or_else(|| check.err(n.span(), "polygon normals must not be zero vectors"))
            };
            Some(n.get_ref().iter().map(unit).collect::<Result<Vec<_>, _>>()?)
        }
        None => None,
    };
    let m = t.material(&pd.material)?;
    t.source(span.start);
    match t.b.add_polygon(&verts, normals.as_deref(), m) {
        PolygonOutcome::Added => {}
        PolygonOutcome::NotSimple => t.b.warnings.push(format!(
            "{}: a polygon is not simple (self-intersecting); triangulated as well as possible",
            t.check.src.file
        )),
        PolygonOutcome::Degenerate => {
            return Err(t
                .check
                .err(span, "degenerate polygon: fewer than three distinct vertices or no area"))
        }
    }
    Ok(())
}

fn triangle(t: &mut Build, td: &file::TriangleDef) -> Result<(), SceneError> {
    let check = &t.check;
    let span = td.vertices.span();
    let v = td.vertices.get_ref();
    let p = [
        check.triple(span.clone(), v[0], "triangle vertices")?,
        check.triple(span.clone(), v[1], "triangle vertices")?,
        check.triple(span.clone(), v[2], "triangle vertices")?,
    ];
    let normals = match &td.normals {
        Some(n) => {
            let ns = n.get_ref();
            let mut out = [Vec3A::ZERO; 3];
            for k in 0..3 {
                out[k] = check
                    .triple(n.span(), ns[k], "triangle normals")?
                    .try_normalize()
                    .ok_or_else(|| check.err(n.span(), "triangle normals must not be zero vectors"))?;
            }
            Some(out)
        }
        None => None,
    };
    let uv = match &td.uv {
        Some(u) => {
            if !u.get_ref().iter().flatten().all(|x| x.is_finite()) {
                return Err(check.err(u.span(), "triangle uv must be finite numbers"));
            }
            Some(*u.get_ref())
        }
        None => None,
    };
    let m = t.material(&td.material)?;
    t.source(span.start);
    if !t.b.add_triangle(Triangle::new(p[0], p[1], p[2]), normals, uv, m) {
        return Err(t.check.err(span, "degenerate triangle: its vertices are collinear (zero area)"));
    }
    Ok(())
}

fn quad(t: &mut Build, q: &file::QuadDef) -> Result<(), SceneError> {
    let c = t.check.vec3(&q.corner, "quad corner")?;
    let e1 = t.check.vec3(&q.edge1, "quad edge1")?;
    let e2 = t.check.vec3(&q.edge2, "quad edge2")?;
    let m = t.material(&q.material)?;
    t.source(q.corner.span().start);
    let t1 = Triangle::new(c, c + e1, c + e1 + e2);
    let t2 = Triangle::new(c, c + e1 + e2, c + e2);
    let ok1 = t.b.add_triangle(t1, None, Some([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), m);
    let ok2 = ok1 && t.b.add_triangle(t2, None, Some([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), m);
    if !ok2 {
        return Err(t.check.err(q.edge2.span(), "degenerate quad: edge1 and edge2 are parallel or zero"));
    }
    Ok(())
}

/// The `[[mesh]]` entries. A file used by several entries becomes one shared mesh with an
/// instance per entry; a file used once is flattened into the scene's own BVH (no second level to
/// traverse). Returns the files as read, for the caller to free.
fn meshes(defs: &[file::MeshDef], t: &mut Build) -> MeshCache {
    // Each entry's key, made once (it canonicalises the path, asking the file system).
    let keyed: Vec<(&file::MeshDef, MeshKey)> = defs
        .iter()
        .map(|md| {
            let mtl = md.mtl.as_ref().map(|p| t.base.join(p.get_ref()));
            (md, MeshKey::new(&t.base.join(md.file.get_ref()), md.material.is_none(), mtl.as_deref()))
        })
        .collect();
    let mut uses: HashMap<MeshKey, usize> = HashMap::new();
    for (_, k) in &keyed {
        *uses.entry(k.clone()).or_default() += 1;
    }
    let mut cache = MeshCache::default();
    let mut instanced: HashMap<MeshKey, (u32, MeshStats)> = HashMap::new();
    t.each(&keyed, |t, (md, k)| {
        // Without a material the mesh's MTL materials are used.
        let m = match &md.material {
            Some(_) => Some(t.material(&md.material)?),
            None => None,
        };
        let transform = mesh_transform(md, &t.check)?;
        let path =
            t.b.files.resolve(t.base, md.file.get_ref()).map_err(|e| t.check.err(md.file.span(), e))?;
        let mtl = match &md.mtl {
            Some(p) => {
                let path = t.b.files.resolve(t.base, p.get_ref()).map_err(|e| t.check.err(p.span(), e))?;
                // An MTL the scene names is a file it needs, as a mesh is.
                t.b.files.len(&path).map_err(|e| {
                    t.check.err(p.span(), format!("cannot read MTL \"{}\": {e}", quote(p.get_ref())))
                })?;
                Some(path)
            }
            None => None,
        };
        // A mesh's triangles are known by its file (not yet by their faces' lines).
        let mesh_file = t.b.sources.file(&path.display().to_string());
        t.b.source(mesh_file, 0, 0);
        let stats = if uses.get(k).copied().unwrap_or(0) > 1 {
            // Several entries use this file: one mesh, shared, and an instance per entry.
            let id = match instanced.get(k) {
                Some(&(id, stats)) => Ok((id, stats)),
                None => mesh::load_obj_mesh(&path, m.is_none(), mtl.as_deref(), &mut cache, &mut t.b),
            };
            id.map(|(id, stats)| {
                t.b.sources.mesh(id, mesh_file);
                instanced.insert(k.clone(), (id, stats));
                t.b.add_instance(id, transform, m);
                stats
            })
        } else {
            mesh::load_obj(&path, &transform, m, mtl.as_deref(), &mut cache, &mut t.b)
        }
        .map_err(|e| {
            t.check.err(md.file.span(), format!("cannot load mesh \"{}\": {e}", quote(md.file.get_ref())))
        })?;
        if stats.dropped > 0 {
            t.b.sources.inexact.push(mesh_file);
            t.b.warnings.push(format!(
                "{}: mesh \"{}\": dropped {} degenerate triangle(s) (zero area or non-finite vertices)",
                t.check.src.file,
                md.file.get_ref(),
                stats.dropped
            ));
        }
        Ok(())
    });
    cache
}

fn mesh_transform(md: &file::MeshDef, check: &Check) -> Result<glam::Affine3A, SceneError> {
    let translate =
        md.translate.as_ref().map(|t| check.vec3(t, "mesh translate")).transpose()?.unwrap_or(Vec3A::ZERO);
    let rotate = md.rotate.as_ref().map(|r| check.vec3(r, "mesh rotate")).transpose()?.unwrap_or(Vec3A::ZERO);
    let scale = match &md.scale {
        Some(s) => {
            let v = check.triple(s.span(), s.get_ref().to_array(), "mesh scale")?;
            if v.x == 0.0 || v.y == 0.0 || v.z == 0.0 {
                return Err(check.err(s.span(), "mesh scale must not be zero on any axis"));
            }
            v
        }
        None => Vec3A::ONE,
    };
    // Scale, then rotate about x, then y, then z (degrees), then translate.
    let r = glam::Quat::from_rotation_z(rotate.z.to_radians())
        * glam::Quat::from_rotation_y(rotate.y.to_radians())
        * glam::Quat::from_rotation_x(rotate.x.to_radians());
    Ok(glam::Affine3A::from_scale_rotation_translation(scale.into(), r, translate.into()))
}
