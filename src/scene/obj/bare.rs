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
    let mut b = SceneBuilder::new(placeholder);
    b.files = files.clone();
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
    let file = b.sources.file(&label);
    b.source(file, 0, 0);
    let stats = mesh::add_triangles(&obj, &glam::Affine3A::IDENTITY, material, default, &mut b);
    // The file as read is not needed any more: freed before the BVH build allocates.
    drop((obj, cache));
    if stats.dropped > 0 {
        b.sources.inexact.push(file);
        b.warnings.push(format!("{label}: dropped {} degenerate triangle(s)", stats.dropped));
    }
    let (lo, hi) = crate::accel::bounds(&b.top.shapes)
        .ok_or_else(|| SceneError::whole(&label, "the mesh has no triangles to render"))?;
    let aspect = b.image.width as f32 / b.image.height as f32;
    b.camera = auto_camera(lo, hi, aspect)
        .ok_or_else(|| SceneError::whole(&label, "the mesh's bounds are not finite"))?;
    b.image.background = Rgb::splat(0.18);
    auto_lights(&mut b);
    Ok(b)
}

/// The lights of a bare mesh: a key and a fill light at infinity, some ambient light.
pub fn auto_lights(b: &mut SceneBuilder) {
    b.ambient = Rgb::splat(0.12);
    b.lights.push(Light::Directional {
        direction: -Vec3A::new(-0.6, 1.0, 0.8).normalize(),
        intensity: Rgb::splat(0.85),
    });
    b.lights.push(Light::Directional {
        direction: -Vec3A::new(1.0, 0.3, 0.4).normalize(),
        intensity: Rgb::splat(0.3),
    });
}

/// The camera of a bare OBJ: from the front right and above (a three-quarter view), a 35°
/// vertical field of view, as close as shows the whole box `lo..hi` in an image of `aspect`
/// (width / height) with a margin. `None` if the box is not finite.
pub fn auto_camera(lo: Vec3A, hi: Vec3A, aspect: f32) -> Option<Camera> {
    let center = (lo + hi) * 0.5;
    let fov = 35.0f32;
    let view = Vec3A::new(0.8, 0.55, 1.2).normalize();
    let d = framing_distance(lo, hi, view, fov, aspect);
    Camera::look_at(center + d * view, center, Vec3A::Y, fov)
}

/// How far from the centre of the box `lo..hi`, along `view` (unit, from the centre towards the
/// eye), a camera with vertical field of view `fov` degrees sees all eight corners within the
/// middle 1/1.08 of an image of `aspect`, both ways. Fitting the corners rather than the
/// bounding sphere frames flat models as well as round ones: a 1M-triangle height field filled
/// 11% of a 640 × 480 frame inside its bounding sphere.
fn framing_distance(lo: Vec3A, hi: Vec3A, view: Vec3A, fov: f32, aspect: f32) -> f32 {
    let center = (lo + hi) * 0.5;
    let forward = -view;
    let right = forward.cross(Vec3A::Y).normalize();
    let up = right.cross(forward);
    let tan_v = (fov.to_radians() * 0.5).tan() / 1.08;
    let tan_h = tan_v * if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
    let size = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let mut d = 0.0f32;
    for c in crate::geometry::box_corners(lo, hi) {
        let r = c - center;
        // The corner's depth in front of the eye is `d - r·view`; it fits when its offsets
        // across the view are at most `tan` times that depth.
        let need = (r.dot(right).abs() / tan_h).max(r.dot(up).abs() / tan_v);
        d = d.max(r.dot(view) + need);
    }
    // Never inside the box, whatever its shape.
    d.max(size)
}
