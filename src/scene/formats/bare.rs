//! A bare OBJ as a scene: its MTL materials (or a neutral grey plastic), a camera framing its
//! bounds from a three-quarter view, a key and a fill light at infinity, some ambient light and a
//! neutral grey background.

use super::mesh::{self, MeshCache};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::light::Light;
use crate::material::Material;
use crate::scene::builder::SceneBuilder;
use crate::scene::error::SceneError;
use crate::scene::files::Files;
use glam::Vec3A;
use std::path::Path;

/// Reads the OBJ at `path` (and `mtl` instead of its own mtllib, if given) through `files` into a
/// builder with the camera, lights and background of a bare OBJ.
pub fn read(path: &Path, mtl: Option<&Path>, files: &Files) -> Result<SceneBuilder, SceneError> {
    let label = path.display().to_string();
    let placeholder = Camera::look_at(Vec3A::Z, Vec3A::ZERO, Vec3A::Y, 35.0)
        .ok_or_else(|| SceneError::whole(&label, "cannot set up a camera"))?;
    let mut b = SceneBuilder::new(placeholder, files.clone());
    let mut cache = MeshCache::default();
    let obj = mesh::cached_obj(path, true, mtl, &mut cache, &mut b)
        .map_err(|e| SceneError::whole(&label, format!("cannot load mesh: {e}")))?;
    // No MTL named at all: a neutral grey plastic for every face.
    let material = (!obj.mtl_named).then(|| {
        b.add_material(Material {
            ka: Rgb::splat(0.6),
            kd: Rgb::splat(0.6),
            ks: Rgb::splat(0.3),
            n: 40.0,
            highlight: crate::shade::Highlight::Blinn,
            ..Material::default()
        })
    });
    let default = if material.is_none() && obj.needs_default() { b.default_material() } else { 0 };
    let file = b.source_file(&label);
    b.source(file, 0, 0);
    let stats = mesh::add_triangles(&obj, &glam::Affine3A::IDENTITY, material, default, &mut b);
    // The file as read is not needed any more: freed before the BVH build allocates.
    drop((obj, cache));
    if stats.dropped > 0 {
        b.inexact(file);
        b.warn(format!("{label}: dropped {} degenerate triangle(s)", stats.dropped));
    }
    let (lo, hi) =
        b.scene_bounds().ok_or_else(|| SceneError::whole(&label, "the mesh has no triangles to render"))?;
    b.frame(lo, hi).map_err(|e| SceneError::whole(&label, e))?;
    b.set_background(Rgb::splat(0.18));
    auto_lights(&mut b);
    Ok(b)
}

/// The lights of a bare mesh: a key and a fill light at infinity, some ambient light.
pub fn auto_lights(b: &mut SceneBuilder) {
    b.set_ambient(Rgb::splat(0.12));
    b.add_light(Light::Directional {
        direction: -Vec3A::new(-0.6, 1.0, 0.8).normalize(),
        intensity: Rgb::splat(0.85),
    });
    b.add_light(Light::Directional {
        direction: -Vec3A::new(1.0, 0.3, 0.4).normalize(),
        intensity: Rgb::splat(0.3),
    });
}
