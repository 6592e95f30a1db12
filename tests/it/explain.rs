//! `glint explain`: its invariants on scenes with every term, its colour against the render's for
//! every sampling mode, its terms against the layers and against the independent reference
//! model, its sources, its errors.

use crate::run::root;
use crate::run::Pair;

use crate::common;

use common::{Light, Mat, Prim, RefScene};
use glint::explain::{explain, LightEntry, RayNode};
use glint::scene::{Input, LoadOptions, Sampling, Scene};
use std::path::Path;
use std::process::Command;

fn load_toml(text: &str, dir: &Path) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(Input::toml(text, "t.toml", dir), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .into_pair()
}

/// A scene with every term: a mirror, glass with the Fresnel equation (a sphere, and a
/// tetrahedron inside which rays meet faces beyond the critical angle), a transparent sphere
/// casting a coloured shadow, three kinds of light with attenuation, a mesh placed twice.
const EVERY_TERM: &str = r#"
[image]
width = 40
height = 30
max_depth = 6
background = [0.1, 0.2, 0.4]

[camera]
eye = [0.0, 1.5, 5.0]
look_at = [0.0, 0.7, 0.0]
fov = 50.0

[ambient]
intensity = [0.1, 0.1, 0.1]

[material.floor]
kd = [0.7, 0.7, 0.6]
checker = { squares = 6, kd = [0.2, 0.2, 0.3] }

[material.mirror]
kd = [0.1, 0.1, 0.1]
ks = 0.5
n = 60.0
kr = 0.8

[material.glass]
kd = [0.0, 0.0, 0.0]
ks = 0.4
n = 100.0
kr = 1.0
kt = 1.0
ior = 1.5
fresnel = true

[material.tinted]
kd = [0.1, 0.3, 0.1]
kt = [0.6, 0.8, 0.6]
ior = 1.0

[material.plastic]
kd = [0.8, 0.3, 0.1]
ks = 0.6
n = 30.0
highlight = "blinn"

[[point_light]]
position = [3.0, 5.0, 4.0]
intensity = [0.9, 0.8, 0.7]
attenuation = [1.0, 0.05, 0.01]

[[directional_light]]
direction = [-1.0, -2.0, -0.5]
intensity = [0.3, 0.3, 0.4]

[[spot_light]]
position = [-2.0, 4.0, 2.0]
direction = [0.4, -1.0, -0.4]
cutoff = 35.0
exponent = 4.0
intensity = [0.6, 0.6, 0.6]

[[quad]]
corner = [-4.0, 0.0, 4.0]
edge1 = [8.0, 0.0, 0.0]
edge2 = [0.0, 0.0, -8.0]
material = "floor"

[[sphere]]
center = [-1.0, 0.8, -0.5]
radius = 0.8
material = "mirror"

[[sphere]]
center = [0.6, 0.6, 0.6]
radius = 0.6
material = "glass"

[[sphere]]
center = [1.2, 1.6, -0.6]
radius = 0.4
material = "tinted"

[[mesh]]
file = "tet.obj"
material = "plastic"
translate = [-0.2, 0.0, 1.6]
scale = 0.5

[[mesh]]                 # the same file again (so both are instances), in glass: a prism
file = "tet.obj"         # whose faces reflect some rays inside it totally
material = "glass"
translate = [1.6, 0.0, 1.8]
scale = 0.9
"#;

const TET: &str = "v 0 0 0\nv 1 0 0\nv 0 0 -1\nv 0.3 1 -0.3\nf 1 2 4\nf 2 3 4\nf 3 1 4\nf 1 3 2\n";

fn every_term() -> (tempfile::TempDir, Scene, glint::scene::RenderSettings) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tet.obj"), TET).unwrap();
    let (s, settings) = load_toml(EVERY_TERM, dir.path());
    (dir, s, settings)
}

fn close(a: [f32; 3], b: [f32; 3], what: &str) {
    for k in 0..3 {
        let tol = 2e-5 * a[k].abs().max(b[k].abs()).max(1.0);
        assert!((a[k] - b[k]).abs() <= tol, "{what}: {a:?} vs {b:?}");
    }
}

/// Every invariant of the document down a ray tree; counts the terms seen.
fn check_ray(r: &RayNode, seen: &mut [usize; 6]) {
    let Some(h) = &r.hit else { return };
    let mut want = h.ambient;
    for entry in &h.lights {
        let LightEntry::Point(l) = entry else { panic!("no area lights here") };
        match l.shadow {
            None => assert_eq!(l.local, [0.0; 3], "no shadow ray, no light"),
            Some(s) => {
                let expect: [f32; 3] = std::array::from_fn(|k| {
                    s[k] * l.intensity[k] / l.attenuation * (l.diffuse[k] + l.specular[k])
                });
                close(l.local, expect, "local = S Ip / d' (diffuse + specular)");
                let product =
                    l.blockers.iter().fold([1.0f32; 3], |p, b| std::array::from_fn(|k| p[k] * b.kt[k]));
                close(s, product, "S is the product of the blockers' kt");
                if !l.blockers.is_empty() && s != [0.0; 3] {
                    seen[0] += 1; // a transparent shadow
                }
            }
        }
        want = std::array::from_fn(|k| want[k] + l.local[k]);
    }
    for (child, w) in [(&h.reflected, h.kr), (&h.refracted, h.kt)] {
        if let Some(c) = child {
            for k in 0..3 {
                want[k] += w[k] * c.color[k];
            }
            check_ray(c, seen);
        }
    }
    close(r.color, want, "color = ambient + sum(local) + kr reflected + kt refracted");
    seen[1] += h.reflected.is_some() as usize;
    seen[2] += h.refracted.is_some() as usize;
    seen[3] += h.fresnel.is_some() as usize;
    // Total internal reflection: a Fresnel material whose kt went to kr.
    seen[4] +=
        (h.fresnel.is_some() && h.kt == [0.0; 3] && h.refracted.is_none() && h.kr != [0.0; 3]) as usize;
    // A mesh's triangle names its face's line: the faces are lines 5 to 8 of tet.obj.
    let face = h.source.rsplit_once("tet.obj:").map(|(_, at)| at.to_string());
    if let Some(at) = face {
        assert!(["5:1", "6:1", "7:1", "8:1"].contains(&at.as_str()), "{}", h.source);
        seen[5] += 1;
    }
}

#[test]
fn every_pixel_keeps_the_invariants_and_the_render_colour() {
    let (_dir, scene, settings) = every_term();
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    let mut seen = [0usize; 6];
    for y in 0..30 {
        for x in 0..40 {
            let e = explain(&scene, &settings, x, y).unwrap();
            let p = film.get(x, y);
            assert_eq!(e.color, [p[0], p[1], p[2]], "({x}, {y}) is the render's colour");
            assert_eq!(render_sum(&e), e.color, "({x}, {y}): the render's sum of the samples");
            for s in &e.samples {
                check_ray(&s.ray, &mut seen);
            }
        }
    }
    let [shadows, reflected, refracted, fresnel, tir, mesh] = seen;
    assert!(shadows > 0 && reflected > 0 && refracted > 0 && fresnel > 0 && tir > 0 && mesh > 0, "{seen:?}");
}

#[test]
fn every_sampling_mode_gives_the_exr_value() {
    let (_dir, scene, mut settings) = every_term();
    for (sampling, samples) in
        [(Sampling::Centre, 1), (Sampling::Stratified, 5), (Sampling::Corners, 1), (Sampling::Adaptive, 1)]
    {
        (settings.sampling, settings.samples) = (sampling, samples);
        let film = glint::render::render(&scene, &settings, None).unwrap().0;
        for (x, y) in [(0, 0), (13, 17), (20, 9), (39, 29), (25, 22)] {
            let e = explain(&scene, &settings, x, y).unwrap();
            let p = film.get(x, y);
            assert_eq!(e.color, [p[0], p[1], p[2]], "{sampling:?} ({x}, {y})");
            let n = match sampling {
                Sampling::Centre => 1,
                Sampling::Stratified => 5,
                Sampling::Corners => 4,
                Sampling::Adaptive => e.samples.len().max(4),
            };
            assert_eq!(e.samples.len(), n, "{sampling:?}");
            let total: f32 = e.samples.iter().map(|s| s.weight).sum();
            assert!((total - 1.0).abs() < 1e-6, "{sampling:?}: weights sum to {total}");
            let sum: [f32; 3] =
                std::array::from_fn(|k| e.samples.iter().map(|s| s.weight * s.color[k]).sum::<f32>());
            close(sum, e.color, "pixel = sum of weight * color");
            assert_eq!(render_sum(&e), e.color, "{sampling:?} ({x}, {y}): the render's sum, bit for bit");
        }
    }
}

/// The pixel as the document's `sum` says the render makes it: its terms added to zero in order
/// in f32, then divided.
fn render_sum(e: &glint::explain::PixelExplanation) -> [f32; 3] {
    let mut sum = [0.0f32; 3];
    for &(i, w) in &e.sum.terms {
        for (s, c) in sum.iter_mut().zip(e.samples[i].color) {
            *s += w * c;
        }
    }
    sum.map(|v| v / e.sum.divisor)
}

#[test]
fn stratified_samples_sum_exactly_where_the_weights_do_not() {
    // 3 and 5 samples: a weight of 1/3 or 1/5 is not exact, so Σ weight·color misses the
    // render's value by an ULP on some pixels; the document's own sum never does.
    let (_dir, scene, mut settings) = every_term();
    for n in [3, 5, 7] {
        (settings.sampling, settings.samples) = (Sampling::Stratified, n);
        let film = glint::render::render(&scene, &settings, None).unwrap().0;
        for y in (0..30).step_by(3) {
            for x in 0..40 {
                let e = explain(&scene, &settings, x, y).unwrap();
                let p = film.get(x, y);
                assert_eq!(render_sum(&e), [p[0], p[1], p[2]], "{n} samples, ({x}, {y})");
            }
        }
    }
}

#[test]
fn the_terms_are_the_layers_of_a_one_sample_render() {
    let (_dir, scene, mut settings) = every_term();
    settings.layers = glint::aov::AovSet::all();
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    for (x, y) in [(13, 17), (20, 20), (25, 22), (8, 25)] {
        let e = explain(&scene, &settings, x, y).unwrap();
        let h = e.samples[0].ray.hit.as_ref().expect("a hit");
        let layer = |name: &str| -> [f32; 3] {
            let v = film.layer(name, x, y).unwrap();
            [v[0], v[1], v[2]]
        };
        close(h.ambient, layer("ambient"), "ambient layer");
        for l in &h.lights {
            close(l.local(), layer(&format!("light{}", l.light())), "light layer");
        }
        let reflected =
            h.reflected.as_ref().map_or([0.0; 3], |r| std::array::from_fn(|k| h.kr[k] * r.color[k]));
        close(reflected, layer("reflected"), "reflected layer");
        close(h.normal, layer("N"), "N layer");
    }
}

#[test]
fn colours_follow_the_reference_model() {
    let mut s = RefScene {
        w: 32,
        h: 24,
        eye: [0.0, 1.5, 5.0],
        look: [0.0, 0.8, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 45.0,
        bg: [0.1, 0.2, 0.4],
        ia: [0.15, 0.15, 0.15],
        max_depth: 4,
        mats: vec![
            Mat::matte("floor", [0.6, 0.6, 0.5]),
            Mat { kr: [0.7; 3], ks: [0.4; 3], n: 40.0, ..Mat::matte("mirror", [0.1, 0.1, 0.1]) },
            Mat { kr: [0.2; 3], kt: [0.8; 3], ior: 1.5, ..Mat::matte("glass", [0.0; 3]) },
        ],
        prims: vec![],
        lights: vec![
            Light::Point { pos: [3.0, 5.0, 4.0], ip: [0.9, 0.8, 0.7], att: [1.0, 0.05, 0.01] },
            Light::Dir { dir: [-1.0, -2.0, -0.5], ip: [0.3, 0.3, 0.4] },
        ],
        nff: false,
        hither: 0.0,
    };
    let (a, b, c, d) = ([-6.0, 0.0, 6.0], [6.0, 0.0, 6.0], [6.0, 0.0, -6.0], [-6.0, 0.0, -6.0]);
    s.prims = vec![
        Prim::Tri { p: [a, b, c], mat: 0 },
        Prim::Tri { p: [a, c, d], mat: 0 },
        Prim::Sphere { c: [-0.8, 0.8, 0.0], r: 0.8, mat: 1 },
        Prim::Sphere { c: [0.9, 0.5, 0.8], r: 0.5, mat: 2 },
    ];
    let (scene, settings) = load_toml(&s.to_toml(), Path::new("."));
    let reference = s.render();
    let mut bad = 0;
    for y in 0..24 {
        for x in 0..32 {
            let e = explain(&scene, &settings, x, y).unwrap();
            let want = reference[(y * 32 + x) as usize];
            if (0..3).any(|k| (e.samples[0].color[k] as f64 - want[k]).abs() > 1e-3) {
                bad += 1;
            }
        }
    }
    // A ray grazing a silhouette or a shadow edge may fall either way in f32.
    assert!(bad <= 3, "{bad} pixels differ from the reference");
}

#[test]
fn the_command_prints_the_tree_and_the_json_and_refuses_bad_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir.path()).output().unwrap()
    };
    let scene = root().join("scenes/whitted.toml");
    let scene = scene.to_str().unwrap();
    let o = run(&["explain", scene, "--pixel", "380,300", "--json", "--width", "640", "--height", "480"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["pixel"], serde_json::json!([380, 300]));
    let hit = &json["samples"][0]["ray"]["hit"];
    assert_eq!(hit["shape"], "sphere");
    assert_eq!(hit["material"], "glass");
    // The glass sphere is the file's second [[sphere]]: its centre's line.
    let line =
        std::fs::read_to_string(scene).unwrap().lines().position(|l| l.starts_with("center = [0.9")).unwrap()
            + 1;
    assert_eq!(hit["source"], format!("{scene}:{line}:10"));
    assert!(hit["lights"][0]["distance"].is_number());
    // Overrides that add lines above it (a key the file lacks) leave the places the file's.
    let set = ["--set", "material.floor.ka=[0.1, 0.1, 0.1]", "--set", "ambient.intensity=[0.3, 0.3, 0.3]"];
    let o = run(&[&["explain", scene, "--pixel", "380,300", "--json"][..], &set[..]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let with: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(with["samples"][0]["ray"]["hit"]["source"], hit["source"]);
    // The same pixel rendered: the EXR's value.
    let o = run(&["render", scene, "-o", "a.exr", "--quiet"]);
    assert!(o.status.success());
    let img = exr::prelude::read_first_flat_layer_from_file(dir.path().join("a.exr")).unwrap();
    let channel = |name: &str| {
        let c = img.layer_data.channel_data.list.iter().find(|c| c.name.to_string() == name).unwrap();
        let exr::prelude::FlatSamples::F32(v) = &c.sample_data else { panic!() };
        v[300 * 640 + 380]
    };
    for (k, name) in ["R", "G", "B"].iter().enumerate() {
        assert_eq!(json["color"][k].as_f64().unwrap() as f32, channel(name), "{name}");
    }
    let o = run(&["explain", scene, "--pixel", "380,300"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("hit sphere") && text.contains("ambient ka·Ia") && text.contains("kr_eff"),
        "{text}"
    );
    // Outside the image, malformed, a bad scene: errors.
    let o = run(&["explain", scene, "--pixel", "640,0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside the 640x480 image"));
    assert_eq!(run(&["explain", scene, "--pixel", "1"]).status.code(), Some(2));
    let o = run(&["explain", scene, "--pixel", "5,400", "--tile", "0/4"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside the window rendered"));
    let o = run(&["explain", scene, "--pixel", "5,100", "--tile", "0/4", "--json"]);
    assert!(o.status.success(), "a pixel inside the tile: {}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(
        dir.path().join("bad.toml"),
        "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 400.0\n",
    )
    .unwrap();
    let o = run(&["explain", "bad.toml", "--pixel", "1,1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("bad.toml:4:"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
