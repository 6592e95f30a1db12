//! Adaptive supersampling against 16 stratified samples a pixel, both measured against a render
//! of 256 stratified samples a pixel: the error (the RMS of the PNG's values, 0 to 1, over every
//! channel of every pixel), the rays traced and the render time, as the ratios adaptive / 16.
//!
//! Scenes: `scenes/whitted.toml` at 640 × 480 and `scenes/adaptive.toml` at 480 × 360 (in the
//! repository); the SPD's balls, gears and rings (`scenes/spd`) at 512 × 512. Times are medians of interleaved runs, with their spread.
//!
//! `cargo bench --bench adaptive` (`-- --rounds N` for N runs of each, default 3;
//! `-- --scenes whitted,adaptive` for some of them).

use glint::output::{png_bytes, PngOptions};
use glint::render::render;
use glint::scene::{Input, LoadOptions, RenderSettings, Sampling, Scene};
use glint::trace::RayCounts;
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;
use common::repo;

struct Case {
    name: &'static str,
    path: &'static str,
    width: u32,
    height: u32,
}

const CASES: [Case; 5] = [
    Case { name: "whitted", path: "scenes/whitted.toml", width: 640, height: 480 },
    Case { name: "adaptive", path: "scenes/adaptive.toml", width: 480, height: 360 },
    Case { name: "balls", path: "scenes/spd/balls_std.nff", width: 512, height: 512 },
    Case { name: "gears", path: "scenes/spd/gears_std.nff", width: 512, height: 512 },
    Case { name: "rings", path: "scenes/spd/rings_std.nff", width: 512, height: 512 },
];

/// One render: its PNG's bytes, its ray counts, its render time in seconds.
fn run(
    scene: &Scene,
    settings: &RenderSettings,
    sampling: Sampling,
    samples: u32,
) -> (Vec<u8>, RayCounts, f64) {
    let settings = RenderSettings { sampling, samples, ..*settings };
    let t = Instant::now();
    let (film, counts) = render(scene, &settings, None).expect("render");
    let secs = t.elapsed().as_secs_f64();
    (png_bytes(&film, &PngOptions::default()).expect("png"), counts, secs)
}

/// The RMS difference of two PNGs' values, 0 to 1.
fn rms(a: &[u8], b: &[u8]) -> f64 {
    let sum: f64 = a.iter().zip(b).map(|(&x, &y)| ((x as f64 - y as f64) / 255.0).powi(2)).sum();
    (sum / a.len() as f64).sqrt()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let rounds: usize = value("--rounds").and_then(|r| r.parse().ok()).unwrap_or(3).max(1);
    let only = value("--scenes");
    println!("| scene | size | points a pixel | RMS error, 16 stratified | RMS error, adaptive | rays adaptive / 16 | time adaptive / 16 (spread) |");
    println!("|---|---|---|---|---|---|---|");
    for case in &CASES {
        if only.as_deref().is_some_and(|o| !o.split(',').any(|n| n == case.name)) {
            continue;
        }
        let path = repo(case.path);
        let Ok((scene, mut settings, _)) = glint::scene::load(Input::Path(&path), &LoadOptions::default())
        else {
            eprintln!("skipped {}: {} not found", case.name, path.display());
            continue;
        };
        settings.width = case.width;
        settings.height = case.height;
        settings.adaptive = Default::default();
        let (reference, _, _) = run(&scene, &settings, Sampling::Stratified, 256);
        let (mut t16, mut ta) = (Vec::new(), Vec::new());
        let (mut e16, mut ea, mut r16, mut ra, mut primary) = (0.0, 0.0, 0, 0, 0.0);
        for _ in 0..rounds {
            let (png, counts, secs) = run(&scene, &settings, Sampling::Stratified, 16);
            (e16, r16) = (rms(&png, &reference), counts.total());
            t16.push(secs);
            let (png, counts, secs) = run(&scene, &settings, Sampling::Adaptive, 1);
            (ea, ra) = (rms(&png, &reference), counts.total());
            ta.push(secs);
            primary = counts.primary as f64 / (case.width as f64 * case.height as f64);
        }
        // The spread: the ratio's range over the rounds, each adaptive run against the 16-sample
        // run beside it.
        let ratios: Vec<f64> = ta.iter().zip(&t16).map(|(a, b)| a / b).collect();
        let (lo, hi) = ratios.iter().fold((f64::MAX, f64::MIN), |(l, h), &r| (l.min(r), h.max(r)));
        let time = median(&mut ta) / median(&mut t16);
        println!(
            "| {} | {} x {} | {primary:.2} | {e16:.4} | {ea:.4} | {:.3} | {time:.3} ({lo:.3}-{hi:.3}) |",
            case.name,
            case.width,
            case.height,
            ra as f64 / r16 as f64,
        );
    }
}
