//! The file's primitives: analytic shapes, polygons, triangles, quads and meshes, each checked
//! and handed to the builder where it was defined.

use super::check::Check;
use super::context::Build;
use super::file::{self, Vec3Def};
use crate::geometry::{Cone, Triangle};
use crate::limits::MAX_POLYGON_VERTICES;
use crate::names::quote;
use crate::scene::builder::PolygonOutcome;
use crate::scene::error::SceneError;
use crate::scene::formats::mesh::{self, MeshCache, MeshKey, MeshStats};
use glam::Vec3A;
use std::collections::HashMap;
use toml::Spanned;

pub(super) fn sphere(t: &mut Build, s: &file::SphereDef) -> Result<(), SceneError> {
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
pub(super) struct ConeDef<'d> {
    pub(super) base: &'d Vec3Def,
    pub(super) r0: &'d Spanned<f32>,
    pub(super) apex: &'d Vec3Def,
    pub(super) r1: &'d Spanned<f32>,
    pub(super) inside_only: Option<bool>,
    pub(super) material: &'d Option<Spanned<String>>,
    pub(super) kind: &'static str,
}

pub(super) fn cone(t: &mut Build, c: ConeDef) -> Result<(), SceneError> {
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

pub(super) fn polygon(t: &mut Build, pd: &file::PolygonDef) -> Result<(), SceneError> {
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
        PolygonOutcome::NotSimple => t.b.warn(format!(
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

pub(super) fn triangle(t: &mut Build, td: &file::TriangleDef) -> Result<(), SceneError> {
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

pub(super) fn quad(t: &mut Build, q: &file::QuadDef) -> Result<(), SceneError> {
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
pub(super) fn meshes(defs: &[file::MeshDef], t: &mut Build) -> MeshCache {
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
            t.b.files().resolve(t.base, md.file.get_ref()).map_err(|e| t.check.err(md.file.span(), e))?;
        let mtl = match &md.mtl {
            Some(p) => {
                let path = t.b.files().resolve(t.base, p.get_ref()).map_err(|e| t.check.err(p.span(), e))?;
                // An MTL the scene names is a file it needs, as a mesh is.
                t.b.files().len(&path).map_err(|e| {
                    t.check.err(p.span(), format!("cannot read MTL \"{}\": {e}", quote(p.get_ref())))
                })?;
                Some(path)
            }
            None => None,
        };
        // A mesh's triangles are known by its file (not yet by their faces' lines).
        let mesh_file = t.b.source_file(&path.display().to_string());
        t.b.source(mesh_file, 0, 0);
        let stats = if uses.get(k).copied().unwrap_or(0) > 1 {
            // Several entries use this file: one mesh, shared, and an instance per entry.
            let id = match instanced.get(k) {
                Some(&(id, stats)) => Ok((id, stats)),
                None => {
                    mesh::load_obj_mesh(&path, m.is_none(), mtl.as_deref(), &mut cache, (&mut t.b, mesh_file))
                }
            };
            id.map(|(id, stats)| {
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
            t.b.inexact(mesh_file);
            t.b.warn(format!(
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
    placement(&md.translate, &md.rotate, &md.scale, "mesh", check)
}

/// `translate`, `rotate` (degrees about x, then y, then z) and `scale` as one transform: scale,
/// then rotate, then translate.
fn placement(
    translate: &Option<Vec3Def>,
    rotate: &Option<Vec3Def>,
    scale: &Option<Spanned<file::Num3>>,
    what: &str,
    check: &Check,
) -> Result<glam::Affine3A, SceneError> {
    let translate = translate
        .as_ref()
        .map(|t| check.vec3(t, &format!("{what} translate")))
        .transpose()?
        .unwrap_or(Vec3A::ZERO);
    let rotate =
        rotate.as_ref().map(|r| check.vec3(r, &format!("{what} rotate"))).transpose()?.unwrap_or(Vec3A::ZERO);
    let scale = match scale {
        Some(s) => {
            let v = check.triple(s.span(), s.get_ref().to_array(), &format!("{what} scale"))?;
            if v.x == 0.0 || v.y == 0.0 || v.z == 0.0 {
                return Err(check.err(s.span(), format!("{what} scale must not be zero on any axis")));
            }
            v
        }
        None => Vec3A::ONE,
    };
    let r = glam::Quat::from_rotation_z(rotate.z.to_radians())
        * glam::Quat::from_rotation_y(rotate.y.to_radians())
        * glam::Quat::from_rotation_x(rotate.x.to_radians());
    Ok(glam::Affine3A::from_scale_rotation_translation(scale.into(), r, translate.into()))
}

/// `[[gltf]]`: the file's nodes placed by the entry's transform; its materials, except those the
/// scene names itself; its camera and lights where the entry asks for them.
pub(super) fn gltf(t: &mut Build, g: &file::GltfDef) -> Result<(), SceneError> {
    let transform = placement(&g.translate, &g.rotate, &g.scale, "gltf", &t.check)?;
    let path = t.b.files().resolve(t.base, g.file.get_ref()).map_err(|e| t.check.err(g.file.span(), e))?;
    let opts = crate::scene::formats::gltf::GltfOptions { scene: g.scene_index, camera: None };
    let ids = &t.materials.ids;
    let overrides = |name: &str| ids.get(name).copied();
    let found =
        crate::scene::formats::gltf::read(&path, &mut t.b, transform, &opts, &overrides).map_err(|e| {
            t.check.err(g.file.span(), format!("cannot load glTF \"{}\": {e}", quote(g.file.get_ref())))
        })?;
    if g.use_camera.as_ref().is_some_and(|u| *u.get_ref()) {
        let Some((camera, _)) = found.camera else {
            return Err(t.check.err(g.file.span(), "use_camera = true, but the glTF scene has no camera"));
        };
        t.b.set_camera(camera);
    }
    if g.use_lights == Some(true) {
        for l in found.lights {
            t.b.add_light(l);
        }
    }
    for line in found.summary {
        t.b.note(line);
    }
    Ok(())
}
