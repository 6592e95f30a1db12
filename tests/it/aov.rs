//! Every term of the model as its own layer: the term layers sum to the beauty, the light layers
//! to the local term; geometric layers by hand; the EXR holds them by name; PNG display options.

use crate::run::Pair;
use glint::aov::AovSet;
use glint::scene::Scene;
use std::path::Path;

fn scene(name: &str) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(
        glint::scene::Input::Path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)),
        &Default::default(),
    )
    .unwrap()
    .into_pair()
}

fn render_all((s, mut settings): (Scene, glint::scene::RenderSettings), w: u32, h: u32) -> glint::Film {
    settings.layers = AovSet::all();
    settings.width = w;
    settings.height = h;
    glint::render::render(&s, &settings, None).unwrap().0
}

fn sum_of(film: &glint::Film, names: &[&str], x: u32, y: u32) -> [f32; 3] {
    let mut c = [0.0f32; 3];
    for n in names {
        let v = film.layer(n, x, y).unwrap_or_else(|| panic!("no layer {n}"));
        for k in 0..3 {
            c[k] += v[k];
        }
    }
    c
}

fn assert_terms_sum_to_beauty(film: &glint::Film, what: &str) {
    let lights: Vec<String> =
        film.layers.iter().map(|l| l.name.clone()).filter(|n| n.starts_with("light")).collect();
    let lights: Vec<&str> = lights.iter().map(String::as_str).collect();
    for y in 0..film.height {
        for x in 0..film.width {
            let beauty = film.get(x, y);
            let terms = sum_of(
                film,
                &["ambient", "diffuse", "specular", "reflected", "refracted", "background"],
                x,
                y,
            );
            let local = sum_of(film, &["diffuse", "specular"], x, y);
            let by_light = sum_of(film, &lights, x, y);
            for k in 0..3 {
                let tol = 1e-5 * (1.0 + beauty[k].abs());
                assert!(
                    (terms[k] - beauty[k]).abs() <= tol,
                    "{what} ({x},{y})[{k}]: terms {} vs beauty {}",
                    terms[k],
                    beauty[k]
                );
                assert!(
                    (by_light[k] - local[k]).abs() <= tol,
                    "{what} ({x},{y})[{k}]: lights {} vs local {}",
                    by_light[k],
                    local[k]
                );
            }
        }
    }
}

#[test]
fn term_layers_sum_to_the_beauty() {
    assert_terms_sum_to_beauty(&render_all(scene("whitted.toml"), 64, 48), "whitted");
    assert_terms_sum_to_beauty(&render_all(scene("lights.toml"), 48, 36), "lights");
    let (s, mut settings) = scene("glass_fresnel.toml");
    settings.samples = 4;
    settings.sampling = glint::scene::Sampling::Stratified;
    assert_terms_sum_to_beauty(&render_all((s, settings), 32, 24), "glass_fresnel, 4 samples");
    assert_terms_sum_to_beauty(&render_all(scene("spd_mini.nff"), 40, 40), "spd_mini, corners");
}

#[test]
fn with_a_black_background_the_five_terms_alone_are_the_beauty() {
    let film = render_all(scene("model_v5_colour.toml"), 48, 27);
    for y in 0..film.height {
        for x in 0..film.width {
            let b = film.get(x, y);
            let t = sum_of(&film, &["ambient", "diffuse", "specular", "reflected", "refracted"], x, y);
            for k in 0..3 {
                assert!((t[k] - b[k]).abs() <= 1e-5 * (1.0 + b[k]), "({x},{y})");
            }
        }
    }
}

#[test]
fn geometric_layers_by_hand() {
    // The centre ray of a 3 x 3 image hits the sphere's front at distance 2, normal (0, 0, 1).
    let toml = r#"
[image]
width = 3
height = 3
aov = ["Z", "N", "albedo", "shadow", "lights"]
[camera]
eye = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -1.0]
fov = 90.0
[material.m]
kd = [0.5, 0.25, 0.125]
[[point_light]]
position = [0.0, 0.0, 0.0]
intensity = [1.0, 1.0, 1.0]
[[point_light]]
position = [0.0, 0.0, -10.0]
intensity = [1.0, 1.0, 1.0]
[[sphere]]
center = [0.0, 0.0, -3.0]
radius = 1.0
material = "m"
"#;
    let (s, settings, _) =
        glint::scene::load(glint::scene::Input::toml(toml, "t.toml", Path::new(".")), &Default::default())
            .unwrap();
    let film = glint::render::render(&s, &settings, None).unwrap().0;
    assert!((film.layer("Z", 1, 1).unwrap()[0] - 2.0).abs() < 1e-6);
    assert_eq!(film.layer("Z", 0, 0).unwrap()[0], f32::INFINITY);
    let n = film.layer("N", 1, 1).unwrap();
    assert!((n[2] - 1.0).abs() < 1e-6 && n[0].abs() < 1e-6);
    assert_eq!(film.layer("albedo", 1, 1).unwrap(), &[0.5, 0.25, 0.125]);
    // The first light sees the point (S = 1); the second is behind the sphere (N·L < 0, S = 0).
    assert_eq!(film.layer("shadow", 1, 1).unwrap(), &[0.5, 0.5, 0.5]);
    // light1 = kd·(N·L = 1)/d' (d' = 1); light2 contributes nothing.
    assert_eq!(film.layer("light1", 1, 1).unwrap(), &[0.5, 0.25, 0.125]);
    assert_eq!(film.layer("light2", 1, 1).unwrap(), &[0.0, 0.0, 0.0]);
}

#[test]
fn layer_names_parse() {
    let s = AovSet::parse_list("diffuse, Z,light2").unwrap();
    let names: Vec<String> = glint::aov::layout(s, 3).into_iter().map(|l| l.name).collect();
    // `light2` asks for that light's layer alone; `lights` for every light's.
    assert_eq!(names, ["diffuse", "light2", "Z"]);
    let s = AovSet::parse_list("lights").unwrap();
    let names: Vec<String> = glint::aov::layout(s, 3).into_iter().map(|l| l.name).collect();
    assert_eq!(names, ["light1", "light2", "light3"]);
    assert!(AovSet::parse_list("difuse").unwrap_err().contains("unknown layer \"difuse\""));
    let all = glint::aov::layout(AovSet::parse_list("all").unwrap(), 2);
    assert_eq!(all.len(), 6 + 2 + 5); // six terms, two lights, Z, N, albedo, shadow, samples
}

#[test]
fn the_exr_holds_every_layer_by_name_and_png_shows_one() {
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
        .args([
            "render", "--width", "32", "--height", "24", "--aov", "all", "-o", "a.exr", "-o", "d.png",
            "--layer", "diffuse", "--quiet",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exr = exr::prelude::read_first_flat_layer_from_file(dir.path().join("a.exr")).unwrap();
    let names: Vec<String> = exr.layer_data.channel_data.list.iter().map(|c| c.name.to_string()).collect();
    for n in [
        "R",
        "G",
        "B",
        "A",
        "ambient.R",
        "diffuse.G",
        "specular.B",
        "reflected.R",
        "refracted.G",
        "light1.R",
        "light2.B",
        "Z",
        "N.X",
        "N.Z",
        "albedo.R",
        "shadow.G",
    ] {
        assert!(names.iter().any(|c| c == n), "no channel {n} in {names:?}");
    }
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted, "channels must be sorted");
    // The same render in the library: the EXR's diffuse.G is the film's, and the PNG is its sRGB.
    let (s, mut settings, _) = glint::scene::load(
        glint::scene::Input::toml(glint::scene::DEFAULT_SCENE, "w", Path::new(".")),
        &Default::default(),
    )
    .unwrap();
    settings.width = 32;
    settings.height = 24;
    settings.layers = AovSet::all();
    let film = glint::render::render(&s, &settings, None).unwrap().0;
    let ch = exr.layer_data.channel_data.list.iter().find(|c| c.name.to_string() == "diffuse.G").unwrap();
    let exr::prelude::FlatSamples::F32(v) = &ch.sample_data else { panic!() };
    assert_eq!(v, &film.channel("diffuse.G").unwrap());
    let png = image::open(dir.path().join("d.png")).unwrap().to_rgb8();
    let d = film.layer("diffuse", 10, 20).unwrap();
    let srgb = |c: f32| {
        let c = c.clamp(0.0, 1.0) as f64;
        ((if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }) * 255.0).round() as u8
    };
    assert_eq!(png.get_pixel(10, 20).0, [srgb(d[0]), srgb(d[1]), srgb(d[2])]);
}

#[test]
fn exposure_and_tone_maps() {
    use glint::color::{Display, Tonemap};
    assert_eq!(Tonemap::Reinhard.apply(1.0), 0.5);
    assert_eq!(Tonemap::Reinhard.apply(3.0), 0.75);
    assert_eq!(Tonemap::Clamp.apply(2.0), 2.0); // clamped after, by the encoder
                                                // ACES (Narkowicz): at 1, (2.51 + 0.03)/(2.43 + 0.59 + 0.14) = 2.54/3.16.
    assert!((Tonemap::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-6);
    assert_eq!(Tonemap::Aces.apply(0.0), 0.0);
    // Exposure +1 doubles: a film of 0.25 shown at EV +1 is the code of 0.5.
    let mut film = glint::Film::new(1, 1);
    film.pixels[0] = [0.25, 0.25, 0.25, 1.0];
    let opts = glint::output::PngOptions {
        display: Display { exposure: 1.0, ..Default::default() },
        ..Default::default()
    };
    assert_eq!(glint::output::png_bytes(&film, &opts).unwrap(), vec![glint::output::srgb8(0.5); 3]);
}

#[test]
fn png_alpha_is_straight() {
    // A pixel half covered by a surface of colour 0.8 over a background of 0.2: the film holds
    // 0.5·0.8 + 0.5·0.2 = 0.5; the straight PNG colour is the surface's own 0.8, alpha 128.
    let mut film = glint::Film::new(2, 1);
    film.pixels[0] = [0.5, 0.5, 0.5, 0.5];
    film.pixels[1] = [0.2, 0.2, 0.2, 0.0]; // background only: colour irrelevant, alpha 0
    let opts =
        glint::output::PngOptions { alpha_background: Some(glam::Vec3::splat(0.2)), ..Default::default() };
    let b = glint::output::png_bytes(&film, &opts).unwrap();
    let c = glint::output::srgb8(0.8);
    assert!((b[0] as i32 - c as i32).abs() <= 1 && b[3] == 128, "{b:?}");
    assert_eq!(b[7], 0);
    // Without --alpha: RGB of the film as it is.
    let b = glint::output::png_bytes(&film, &Default::default()).unwrap();
    assert_eq!(b.len(), 6);
    assert_eq!(b[0], glint::output::srgb8(0.5));
}

/// The PNG's codes, pixel by pixel, are the formula's (`srgb8` of the tone-mapped, exposed value)
/// over rows where values repeat (a pixel equal to the one before takes its codes), change by
/// one unit in the last place, or are not finite.
#[test]
fn png_codes_follow_the_formula_through_runs_of_equal_values() {
    use glint::color::{Display, Tonemap};
    use glint::output::{png_bytes, srgb8, PngOptions};
    let (w, h) = (37u32, 5u32);
    let mut film = glint::Film::new(w, h);
    let specials = [f32::NAN, f32::INFINITY, -1.0, 0.0, -0.0, 1.0, 0.0031308];
    // Each channel in runs of equal values of its own length (2, 3, 5 pixels), so that neighbours
    // often differ in one channel alone; now and then a value one unit in the last place above
    // its run's, or one that is not finite or not in [0, 1].
    let channel = |i: usize, run: usize, k: usize| {
        let base = ((i / run) as f32 * 0.029 + k as f32 * 0.31).fract();
        let v = if i % 7 == 3 { f32::from_bits(base.to_bits() + 1) } else { base };
        if (i + k).is_multiple_of(11) {
            specials[(i / 11 + k) % specials.len()]
        } else {
            v
        }
    };
    for (i, p) in film.pixels.iter_mut().enumerate() {
        *p = [channel(i, 2, 0), channel(i, 3, 1), channel(i, 5, 2), 1.0];
    }
    for opts in [
        PngOptions::default(),
        PngOptions { display: Display { exposure: 0.7, tonemap: Tonemap::Reinhard }, ..Default::default() },
        PngOptions {
            display: Display { tonemap: Tonemap::Aces, ..Default::default() },
            ..Default::default()
        },
    ] {
        let scale = opts.display.exposure.exp2();
        let bytes = png_bytes(&film, &opts).unwrap();
        assert_eq!(bytes.len(), (w * h * 3) as usize);
        for (i, p) in film.pixels.iter().enumerate() {
            for k in 0..3 {
                let want = srgb8(opts.display.tonemap.apply(p[k] * scale));
                assert_eq!(bytes[3 * i + k], want, "pixel {i} channel {k} value {}", p[k]);
            }
        }
    }
}
