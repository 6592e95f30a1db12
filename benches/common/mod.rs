//! What the benches share: the repository's paths, the generated 1M-triangle mesh, and the ray
//! sets (primary rays through pixel centres, one shadow ray per hit).

#![allow(dead_code)]

use glint::geometry::{offset_ray_origin, Ray};
use glint::scene::{Input, LoadOptions, LoadTimes, RenderSettings, Scene, SceneError};
use std::path::{Path, PathBuf};

pub fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The largest OBJ in `../shared/models`.
pub fn largest_shared_mesh() -> Option<PathBuf> {
    let dir = std::fs::read_dir(repo("../shared/models")).ok()?;
    dir.flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .max_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
}

/// A height field of 1024 × 512 quads (1,048,576 triangles), rolling hills seen from above at an
/// angle, lit by one light: a generated mesh that fills the frame.
pub fn million() -> Scene {
    use glam::Vec3A;
    let (nx, nz) = (1024usize, 512usize);
    let h = |x: f32, z: f32| 0.08 * (x * 9.0).sin() * (z * 7.0).cos() + 0.05 * (x * 23.0 + z * 17.0).sin();
    let p = |i: usize, j: usize| {
        let (x, z) = (i as f32 / nx as f32 * 2.0 - 1.0, j as f32 / nz as f32 - 0.5);
        Vec3A::new(x, h(x, z), z)
    };
    let cam = glint::camera::Camera::look_at(Vec3A::new(0.0, 0.9, 1.1), Vec3A::ZERO, Vec3A::Y, 50.0).unwrap();
    let mut b = glint::scene::SceneBuilder::new(cam, Default::default());
    let m = b.default_material();
    for j in 0..nz {
        for i in 0..nx {
            let (a, bb, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            b.add_triangle(glint::geometry::Triangle::new(a, bb, c), None, None, m);
            b.add_triangle(glint::geometry::Triangle::new(a, c, d), None, None, m);
        }
    }
    b.add_light(glint::light::Light::Directional {
        direction: Vec3A::new(-0.3, -1.0, -0.4).normalize(),
        intensity: glint::color::Rgb::ONE,
    });
    b.set_ambient(glint::color::Rgb::splat(0.1));
    b.finish().0
}

/// The primary rays of a `w × h` pinhole view, through the pixel centres.
pub fn primary_rays(scene: &Scene, w: u32, h: u32) -> Vec<Ray> {
    let raster = scene.camera.raster(w, h, false);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| scene.camera.primary_ray(&raster, x as f32 + 0.5, y as f32 + 0.5))
        .collect()
}

/// One shadow ray per primary hit, towards the scene's first light, leaving the surface on the
/// light's side.
pub fn shadow_rays(scene: &Scene, primary: &[Ray]) -> Vec<Ray> {
    let Some(light) = scene.lights.first() else { return Vec::new() };
    primary
        .iter()
        .filter_map(|r| {
            let hit = scene.accel.closest_hit(r)?;
            let s = scene.surface(&hit, r);
            let inc = light.illuminate(s.p)?;
            let side = if s.ng.dot(inc.l) >= 0.0 { s.ng } else { -s.ng };
            let o = offset_ray_origin(s.p, side);
            let tmax =
                if inc.distance.is_finite() { inc.distance - (o - s.p).length() } else { f32::INFINITY };
            Some(Ray::segment(o, inc.l, tmax))
        })
        .collect()
}

/// The scene file at `path`, through the library's one loader, with its load times.
pub fn load(path: &Path) -> Result<(Scene, RenderSettings, LoadTimes), SceneError> {
    glint::scene::load(Input::Path(path), &LoadOptions::default())
        .map(|(s, settings, r)| (s, settings, r.times))
}

/// How many of `rays` hit something, their nearest hits found [`PACKET`] consecutive rays at a
/// time (`Accel::closest_hits`), as the render traces its eye rays.
pub fn hits_in_packets(scene: &Scene, rays: &[Ray]) -> usize {
    use glint::accel::PACKET;
    rays.chunks(PACKET)
        .map(|c| {
            let mut packet = [c[0]; PACKET];
            packet[..c.len()].copy_from_slice(c);
            let mut found = [None; PACKET];
            scene.accel.closest_hits(&packet, (1u32 << c.len()) - 1, &mut found);
            found.iter().filter(|h| h.is_some()).count()
        })
        .sum()
}
