//! From the TOML file model to the render model ("build smart"): defaults applied, every number
//! checked (finite, in range), material names resolved to ids once, meshes loaded, the BVH built.

use super::check::Check;
use super::context::{Build, Materials};
use super::file::{self, SceneFile};
use super::shapes::{cone, gltf, meshes, polygon, quad, sphere, triangle, ConeDef};
use super::view::{area_lights, camera, image, lights};
use crate::camera::Camera;
use crate::material::{Checker, Material};
use crate::names::quote;
use crate::scene::builder::SceneBuilder;
use crate::scene::error::{SceneError, Source};
use crate::scene::files::Files;
use crate::scene::model::Scene;
use crate::scene::report::LoadReport;
use crate::scene::reuse::Reuse;
use crate::scene::settings::RenderSettings;
use crate::scene::sources::Lines;
use glam::Vec3A;
use std::collections::HashMap;
use std::path::Path;
use toml::Spanned;

/// Parses the text into the file model; syntax errors, unknown keys, wrong types and missing
/// keys stop here, every one of them reported at once (serde's own check stops at the first).
pub fn parse(src: &Source) -> Result<SceneFile, SceneError> {
    let read = super::recover::read(src)?;
    match SceneError::collect(read.errors) {
        Some(e) => Err(e),
        None => Ok(read.file),
    }
}

/// [`parse`], but what can be read is kept: the file model of the rest of the file, and the
/// errors of what was taken out, for the build to report with its own.
pub fn read(src: &Source) -> Result<super::recover::Read, SceneError> {
    super::recover::read(src)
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
        let path = b.files().resolve(base, t.get_ref()).map_err(|e| check.err(t.span(), e))?;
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

/// Builds the render model from the file model (of what of the file could be read, and the
/// errors of the rest). `base` is the folder relative mesh paths start in. Every item is checked
/// even after one fails, and all the errors come back together, in file order.
/// Referenced files are read through `files`; the places of primitives are told by `lines` (of
/// `src`'s text, or of the file before `--set` was written into it).
pub fn build<'a>(
    read: super::recover::Read,
    src: &'a Source<'a>,
    lines: Lines<'a>,
    base: &'a Path,
    files: &Files,
    reuse: Option<&Reuse>,
) -> Result<(Scene, RenderSettings, LoadReport), SceneError> {
    let check = Check { src };
    let super::recover::Read { file: def, errors: read_errors, camera_removed, taken } = read;
    let mut errors = Vec::new();
    let camera = camera(&def, &check).unwrap_or_else(|e| {
        // Where the reader took `[camera]` out, it said why.
        if !camera_removed {
            errors.push(e);
        }
        // A stand-in, so that the rest of the file is still checked.
        Camera {
            eye: Vec3A::Z,
            forward: -Vec3A::Z,
            right: Vec3A::X,
            up: Vec3A::Y,
            fov: crate::camera::Fov::Vertical { tan_half: 0.5 },
            hither: 0.0,
            lens: None,
        }
    });
    let mut b = SceneBuilder::new(camera, files.clone());
    b.set_reuse(reuse.cloned());
    let file = b.source_file(src.file);
    let materials = Materials { ids: HashMap::new() };
    let mut t = Build { check, b, errors, materials, base, lines, file };
    if let Err(e) = image(&def.image, &mut t) {
        t.errors.push(e);
    }
    if let Some(ia) = &def.ambient.intensity {
        match t.check.rgb_def(ia, "ambient intensity") {
            Ok(v) => t.b.set_ambient(v),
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
    t.each(&def.gltf, gltf);
    area_lights(&def, &mut t);
    // The OBJ files as read are not needed any more: freed before the BVH build allocates (peak
    // memory for a 1M-triangle OBJ 7% lower).
    drop(cache);
    // What a table lacks once the reader took a key out of it follows from the reader's error.
    let taken: Vec<(usize, usize)> = taken.iter().map(|&at| src.line_col(at)).collect();
    t.errors.retain(|e| !e.position.is_some_and(|p| taken.contains(&p)));
    t.errors.extend(read_errors);
    match SceneError::collect(t.errors) {
        Some(e) => Err(e),
        None => Ok(t.b.finish()),
    }
}
