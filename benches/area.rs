//! Soft shadows: the SPD's point lights made sphere area lights, the render time per light
//! sample. Each scene renders with its point lights, then with each light a sphere of radius 2%
//! of the scene's bounding diagonal at 1, 4 and 16 points a shading point; interleaved rounds,
//! medians and spreads of the render phase, the shadow rays traced, the render's nanoseconds per
//! shadow ray, and the time each added sample costs (the slope from 1 to 16 samples).
//!
//! Scenes: the SPD's balls, rings, teapot and tetra (`scenes/spd`) at their own 512 × 512.
//!
//! `cargo bench --bench area` (`-- --rounds N`, default 3; `-- --scenes balls,rings`).

use glint::light::{AreaLight, AreaShape, Light};
use glint::render::render;
use glint::scene::{Input, LoadOptions, Scene};
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;
use common::repo;

const SCENES: [(&str, &str); 4] = [
    ("balls", "scenes/spd/balls_std.nff"),
    ("rings", "scenes/spd/rings_std.nff"),
    ("teapot", "scenes/spd/teapot_12.nff"),
    ("tetra", "scenes/spd/tetra_std.nff"),
];
const SAMPLES: [u32; 3] = [1, 4, 16];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The scene's point lights as sphere area lights of `radius` and `samples` points.
fn area_lights(scene: &Scene, radius: f32, samples: u32) -> Vec<Light> {
    scene
        .lights
        .iter()
        .map(|l| match *l {
            Light::Point { position, intensity, kc, kl, kq } => Light::Area(AreaLight {
                shape: AreaShape::Sphere { center: position, radius },
                intensity,
                kc,
                kl,
                kq,
                samples,
            }),
            other => other,
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let rounds: usize = value("--rounds").and_then(|r| r.parse().ok()).unwrap_or(3).max(1);
    let only = value("--scenes");
    println!("| scene | lights | points a light | render s (spread) | shadow rays | ns a shadow ray | s an added sample |");
    println!("|---|---|---|---|---|---|---|");
    for (name, path) in SCENES {
        if only.as_deref().is_some_and(|o| !o.split(',').any(|n| n == name)) {
            continue;
        }
        let path = repo(path);
        let Ok((mut scene, settings, _)) = glint::scene::load(Input::Path(&path), &LoadOptions::default())
        else {
            eprintln!("skipped {name}: {} not found", path.display());
            continue;
        };
        let Some((lo, hi)) = scene.bounds() else { continue };
        let radius = 0.02 * (hi - lo).length();
        let points = scene.lights.clone();
        let variants: Vec<(String, Vec<Light>)> = std::iter::once(("point".to_string(), points.clone()))
            .chain(SAMPLES.iter().map(|&k| (k.to_string(), area_lights(&scene, radius, k))))
            .collect();
        let mut times = vec![Vec::new(); variants.len()];
        let mut shadow = vec![0u64; variants.len()];
        for _ in 0..rounds {
            for (i, (_, lights)) in variants.iter().enumerate() {
                scene.lights = lights.clone();
                let t = Instant::now();
                let (_, counts) = render(&scene, &settings, None).expect("render");
                times[i].push(t.elapsed().as_secs_f64());
                shadow[i] = counts.shadow;
            }
        }
        let medians: Vec<f64> = times.iter_mut().map(|t| median(t)).collect();
        let slope = (medians[SAMPLES.len()] - medians[1]) / (SAMPLES[SAMPLES.len() - 1] - SAMPLES[0]) as f64;
        for (i, (label, _)) in variants.iter().enumerate() {
            let (lo, hi) = times[i].iter().fold((f64::MAX, 0.0f64), |(a, b), &t| (a.min(t), b.max(t)));
            let last = if i == variants.len() - 1 { format!("{slope:.4}") } else { String::new() };
            println!(
                "| {name} | {} | {label} | {:.4} ({lo:.4}-{hi:.4}) | {} | {:.1} | {last} |",
                points.len(),
                medians[i],
                shadow[i],
                medians[i] * 1e9 / shadow[i].max(1) as f64
            );
        }
    }
}
