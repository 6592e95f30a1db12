//! Adaptive supersampling: against an independent refinement that traces every point of every
//! pixel itself (no sharing), against a coverage worked out by hand, against corner sampling at
//! depth 0; its layers, its display transform, its limits and its errors.

use crate::run::Pair;
use crate::run::{glint, root};

use glint::render::render;
use glint::scene::RenderSettings;
use glint::scene::{Input, LoadOptions, Sampling, Scene};
use glint::trace::Tracer;
use std::collections::HashSet;
use std::path::Path;

fn load(path: &str) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(Input::Path(&root().join(path)), &LoadOptions::default())
        .map(|(s, r, _)| (s, r))
        .unwrap()
}

fn load_toml(text: &str) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(Input::toml(text, "test.toml", Path::new(".")), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .into_pair()
}

/// The display value of a linear value at exposure 0 with the clamp tone map, from IEC
/// 61966-2-1's formula.
fn display(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Pixel `(x, y)` refined from scratch, as the rule says, every point traced here: the pixel's
/// colour and alpha (the corners of the squares that do not split, level by level, each level's
/// squares the quarters of the last level's that split, in order top left, top right, bottom
/// left, bottom right), and the distinct points it rests on.
fn reference_pixel(
    (scene, img): (&Scene, &RenderSettings),
    x: u32,
    y: u32,
    threshold: f32,
    depth: u32,
) -> ([f32; 4], usize) {
    let raster = scene.camera.raster(img.width, img.height, false);
    let mut tracer = Tracer::new(scene, img.max_depth);
    let step = 1u32 << depth;
    let mut trace = |i: u32, j: u32| {
        let ray = scene.camera.primary_ray(&raster, i as f32 / step as f32, j as f32 / step as f32);
        let s = tracer.trace_primary(ray);
        [s.color.x, s.color.y, s.color.z, if s.hit { 1.0 } else { 0.0 }]
    };
    let mut points = HashSet::new();
    let mut squares = vec![(x * step, y * step)];
    let mut sum = [0.0f32; 4];
    let mut weight = 0.25f32;
    for k in 0..=depth {
        let side = step >> k;
        let mut next = Vec::new();
        for (i, j) in squares {
            let at = [(i, j), (i + side, j), (i, j + side), (i + side, j + side)];
            let c = at.map(|(a, b)| trace(a, b));
            let spread = (0..3).map(|ch| {
                let d = c.map(|v| display(v[ch]));
                d.iter().cloned().fold(f32::MIN, f32::max) - d.iter().cloned().fold(f32::MAX, f32::min)
            });
            if k < depth && spread.fold(0.0, f32::max) > threshold {
                let h = side / 2;
                next.extend([(i, j), (i + h, j), (i, j + h), (i + h, j + h)]);
            } else {
                for (v, p) in c.iter().zip(at) {
                    for ch in 0..4 {
                        sum[ch] += v[ch] * weight;
                    }
                    points.insert(p);
                }
            }
        }
        squares = next;
        weight *= 0.25;
    }
    (sum, points.len())
}

#[test]
fn every_pixel_is_the_refinement_worked_out_alone() {
    for (path, w, h) in [("scenes/whitted.toml", 48, 36), ("scenes/adaptive.toml", 40, 30)] {
        let (scene, mut settings) = load(path);
        (settings.width, settings.height) = (w, h);
        settings.sampling = Sampling::Adaptive;
        settings.layers = glint::aov::AovSet::parse_list("samples").unwrap();
        let (film, counts) = render(&scene, &settings, None).unwrap();
        let mut all_points = 0;
        let mut refined = 0;
        for y in 0..h {
            for x in 0..w {
                let (want, points) = reference_pixel((&scene, &settings), x, y, 0.1, 3);
                assert_eq!(film.get(x, y), want, "{path} pixel ({x}, {y})");
                assert_eq!(film.layer("samples", x, y), Some(&[points as f32][..]), "{path} ({x}, {y})");
                all_points += points;
                refined += (points > 4) as usize;
            }
        }
        // Some pixels were refined, most were not, and each point was traced once: fewer eye
        // rays than the pixels' points counted pixel by pixel, and at least the corners.
        assert!(refined > 0 && refined < (w * h / 2) as usize, "{path}: {refined} refined");
        let corners = ((w + 1) * (h + 1)) as u64;
        assert!(counts.primary >= corners && counts.primary < all_points as u64, "{path}");
    }
}

#[test]
fn eye_rays_are_the_distinct_points_of_the_image() {
    let (scene, mut settings) = load("scenes/whitted.toml");
    (settings.width, settings.height, settings.sampling) = (32, 24, Sampling::Adaptive);
    settings.adaptive.depth = 2;
    let (_, counts) = render(&scene, &settings, None).unwrap();
    // Every point the refinement of every pixel visits, each once.
    let step = 4u32;
    let mut points = HashSet::new();
    let raster = scene.camera.raster(32, 24, false);
    let mut tracer = Tracer::new(&scene, settings.max_depth);
    let mut color = |i: u32, j: u32| {
        let ray = scene.camera.primary_ray(&raster, i as f32 / step as f32, j as f32 / step as f32);
        tracer.trace_primary(ray).color
    };
    for y in 0..24 {
        for x in 0..32 {
            let mut squares = vec![(x * step, y * step, step)];
            while let Some((i, j, side)) = squares.pop() {
                let at = [(i, j), (i + side, j), (i, j + side), (i + side, j + side)];
                points.extend(at);
                let c = at.map(|(a, b)| color(a, b));
                let spread = (0..3)
                    .map(|ch| {
                        let d = c.map(|v| display(v[ch]));
                        d.iter().cloned().fold(f32::MIN, f32::max)
                            - d.iter().cloned().fold(f32::MAX, f32::min)
                    })
                    .fold(0.0, f32::max);
                if side > 1 && spread > 0.1 {
                    let h = side / 2;
                    squares.extend([(i, j, h), (i + h, j, h), (i, j + h, h), (i + h, j + h, h)]);
                }
            }
        }
    }
    assert_eq!(counts.primary, points.len() as u64);
}

/// A white wall (colour exactly 1: `ka·Ia` alone) over the left of a black image, its edge at
/// x = 10.3 pixels of a 32 × 4 image.
fn wall() -> (Scene, glint::scene::RenderSettings) {
    // The camera looks down -z; pixel column px maps to u = (2 px / W - 1) tan(fov/2) W / H on
    // the plane at distance 1, so the wall at z = -1 has its edge at x = u(10.3).
    let (w, h, fov) = (32.0f64, 4.0f64, 20.0f64);
    let edge = (2.0 * 10.3 / w - 1.0) * (fov.to_radians() / 2.0).tan() * w / h;
    load_toml(&format!(
        "[image]\nwidth = 32\nheight = 4\nsampling = \"adaptive\"\nthreshold = 0.5\n\
         [camera]\neye = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov = {fov}\n\
         [ambient]\nintensity = [1.0, 1.0, 1.0]\n\
         [material.white]\nka = [1.0, 1.0, 1.0]\nkd = [0.0, 0.0, 0.0]\n\
         [[quad]]\ncorner = [-100.0, -100.0, -1.0]\nedge1 = [{}, 0.0, 0.0]\nedge2 = [0.0, 200.0, 0.0]\nmaterial = \"white\"\n",
        edge + 100.0
    ))
}

#[test]
fn an_edge_is_covered_to_an_eighth_of_a_pixel_at_depth_3() {
    let (scene, mut settings) = wall();
    settings.layers = glint::aov::AovSet::parse_list("samples").unwrap();
    let (film, _) = render(&scene, &settings, None).unwrap();
    for y in 0..4 {
        // Left of the edge: white; right: black; both unrefined (their four corners alone).
        assert_eq!(film.get(9, y), [1.0; 4]);
        assert_eq!(film.get(11, y), [0.0; 4]);
        assert_eq!(film.layer("samples", 9, y), Some(&[4.0][..]));
        // Pixel 10, covered from 10 to 10.3: its right half is whole (black, 1/2 of it), its
        // left half splits; of that, the left quarter is whole (white, 1/4), the right quarter
        // splits into eighths: 10.25-10.375 straddles the edge (two white corners of four: 1/8 of
        // the pixel at 1/2), 10.375-10.5 is black. 1/4 + 1/16 = 0.3125, alpha the same.
        assert_eq!(film.get(10, y), [0.3125; 4], "row {y}");
        // Its points: 4 corners; 5 for the first split; 9 for the two squares of its left half
        // (one shared); 17 for the four squares of the column 10.25-10.5 (three shared).
        assert_eq!(film.layer("samples", 10, y), Some(&[35.0][..]), "row {y}");
    }
}

#[test]
fn depth_zero_is_corner_sampling_and_threads_do_not_matter() {
    let (scene, mut settings) = load("scenes/whitted.toml");
    (settings.width, settings.height) = (40, 30);
    settings.layers = glint::aov::AovSet::all();
    settings.sampling = Sampling::Corners;
    let corners = render(&scene, &settings, None).unwrap().0;
    settings.sampling = Sampling::Adaptive;
    settings.adaptive.depth = 0;
    let depth0 = render(&scene, &settings, None).unwrap().0;
    assert_eq!(depth0.pixels, corners.pixels);
    for layer in ["diffuse", "light1", "N", "Z", "shadow"] {
        for (x, y) in [(3, 4), (20, 20), (39, 29)] {
            assert_eq!(depth0.layer(layer, x, y), corners.layer(layer, x, y), "{layer} ({x}, {y})");
        }
    }
    settings.adaptive.depth = 4;
    let one = render(&scene, &RenderSettings { threads: Some(1), ..settings }, None).unwrap();
    let three = render(&scene, &RenderSettings { threads: Some(3), ..settings }, None).unwrap();
    assert_eq!(one.0, three.0);
    assert_eq!(one.1.total(), three.1.total());
}

#[test]
fn term_layers_average_as_the_beauty_does() {
    let (scene, mut settings) = load("scenes/whitted.toml");
    (settings.width, settings.height, settings.sampling) = (40, 30, Sampling::Adaptive);
    settings.layers = glint::aov::AovSet::all();
    let film = render(&scene, &settings, None).unwrap().0;
    let terms = ["ambient", "diffuse", "specular", "reflected", "refracted", "background"];
    for y in 0..30 {
        for x in 0..40 {
            let p = film.get(x, y);
            let sum = terms.iter().fold([0.0f32; 3], |s, t| {
                let v = film.layer(t, x, y).unwrap();
                [s[0] + v[0], s[1] + v[1], s[2] + v[2]]
            });
            for c in 0..3 {
                assert!((sum[c] - p[c]).abs() <= 1e-5 * p[c].abs().max(1.0), "({x}, {y}): {sum:?} vs {p:?}");
            }
            // Lights sum to diffuse + specular.
            let lights = ["light1", "light2"].iter().map(|l| film.layer(l, x, y).unwrap()[0]).sum::<f32>();
            let local = film.layer("diffuse", x, y).unwrap()[0] + film.layer("specular", x, y).unwrap()[0];
            assert!((lights - local).abs() <= 1e-5, "({x}, {y})");
        }
    }
}

#[test]
fn the_threshold_compares_what_the_png_shows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let primary = |args: &[&str]| -> u64 {
        let mut all = vec!["render", "--width", "64", "--height", "48", "--sampling", "adaptive", "--quiet"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--stats-json", "s.json"]);
        let o = glint(&all, d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("s.json")).unwrap()).unwrap();
        assert_eq!(json["image"]["sampling"], "adaptive");
        json["rays"]["primary"].as_u64().unwrap()
    };
    let plain = primary(&["-o", "a.png"]);
    // Six stops down, the picture is nearly black: little differs enough to refine.
    let dark = primary(&["-o", "a.png", "--exposure", "-6"]);
    assert!(dark < plain, "{dark} vs {plain}");
    // Without a PNG, the default display transform, whatever --exposure says.
    assert_eq!(primary(&["-o", "a.exr", "--exposure", "-6"]), plain);
    // A threshold of 1 never splits: the corners alone.
    assert_eq!(primary(&["-o", "a.exr", "--threshold", "1"]), 65 * 49);
    let deeper = primary(&["-o", "a.exr", "--adaptive-depth", "5", "--threshold", "0.05"]);
    assert!(deeper > plain);
}

#[test]
fn nff_scenes_take_adaptive_sampling_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let nff = root().join("scenes/spd_mini.nff");
    let o = glint(
        &["render", nff.to_str().unwrap(), "--sampling", "adaptive", "-o", "a.exr", "--stats-json", "s.json"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
    assert_eq!(json["image"]["sampling"], "adaptive");
    assert_eq!(json["image"]["threshold"], 0.1);
    assert_eq!(json["image"]["adaptive_depth"], 3);
    let (w, h) = (json["image"]["width"].as_u64().unwrap(), json["image"]["height"].as_u64().unwrap());
    assert!(json["rays"]["primary"].as_u64().unwrap() > (w + 1) * (h + 1));
}

#[test]
fn bad_settings_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        ("threshold = 0.0", "threshold must be in (0, 1], not 0", 8),
        ("threshold = 1.5", "threshold must be in (0, 1], not 1.5", 8),
        ("threshold = nan", "image threshold", 8),
        ("adaptive_depth = 9", "adaptive_depth must be between 0 and 8, not 9", 8),
        ("samples = 4", "sampling \"adaptive\" takes one ray per point: samples must be 1, not 4", 8),
    ];
    for (line, want, line_no) in cases {
        let text = format!(
            "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n\n[image]\nsampling = \"adaptive\"\n{line}\n"
        );
        std::fs::write(d.join("s.toml"), text).unwrap();
        let o = glint(&["render", "s.toml", "-o", "a.png"], d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{line}: {err}");
        assert!(err.contains(want), "{line}: {err}");
        assert!(err.contains(&format!("s.toml:{line_no}:")), "{line}: {err}");
        assert!(!d.join("a.png").exists());
    }
    std::fs::write(d.join("s.toml"), "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n[image]\nsampling = \"adaptiv\"\n").unwrap();
    let err = String::from_utf8_lossy(&glint(&["check", "s.toml"], d).stderr).into_owned();
    assert!(err.contains("unknown sampling \"adaptiv\"") && err.contains("s.toml:6:"), "{err}");
    // The command line's values are checked as clap reads them: exit 2.
    for bad in [
        &["--threshold", "0"][..],
        &["--threshold", "1.01"],
        &["--threshold", "nan"],
        &["--adaptive-depth", "9"],
        &["--sampling", "jittered"],
    ] {
        let mut args = vec!["render", "-o", "a.png"];
        args.extend_from_slice(bad);
        let o = glint(&args, d);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // Adaptive takes one ray a point; more is stratified sampling, which the command line names.
    let o = glint(
        &[
            "render",
            "-o",
            "a.png",
            "--sampling",
            "adaptive",
            "--samples",
            "4",
            "--width",
            "8",
            "--height",
            "6",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sampling stratified"));
    let o =
        glint(&["render", "-o", "a.png", "--samples", "4", "--width", "8", "--height", "6", "--quiet"], d);
    assert!(o.status.success());
}
