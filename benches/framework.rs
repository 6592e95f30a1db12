//! The framework cost, measured interleaved: a render with one light and no secondary rays
//! against the bare traversal of the same rays, and the steps between the two, each timed once a
//! round, round after round, so that the host's drift (up to 2x over a day on the CI kind of
//! machine) falls on all of them alike. the render bench's `framework/` measurements time the two ends
//! minutes apart, and its ratio moved by up to 0.5 between runs.
//!
//! Steps:
//! - `traversal`: the precomputed eye rays' closest hits and the shadow rays' occlusion, one ray
//!   at a time;
//! - `packets`: the same, the eye rays eight at a time (`Accel::closest_hits`), as the render
//!   traces them: the bare traversal the render's own is measured against;
//! - `eye_rays`: the eye rays alone, one at a time, each made from the camera as it is traced
//!   (its share of the traversal, and what making it adds);
//! - then each a superset of the one before: `tracer`, `Tracer::trace_primary` on each eye ray
//!   (making it, tracing it, shading the hit, its shadow ray);
//! - `pixels`: `render_pixel` on each pixel, into nothing (one eye ray a pixel: one at a time);
//! - `render`: `render::render` on one thread (the film, its rows as tasks, the eye rays in
//!   packets).
//!
//! `cargo bench --bench framework [-- scene...]`; scenes: the bunny, and tetra_std and mount_std
//! (`scenes/spd`). Prints the median and the minimum of 25 rounds, and each over
//! the traversal's (the median also over `packets`').

use common::load as load_file;
use glint::render::{render, render_pixel, View, Worker};
use glint::scene::RenderSettings;
use glint::scene::{Sampling, Scene};
use glint::trace::Tracer;
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;
use common::{hits_in_packets, primary_rays, repo, shadow_rays};

const ROUNDS: usize = 25;

/// A step: its name, and the work of one round (returning something the optimiser must keep).
type Step<'a> = (&'static str, Box<dyn Fn() -> f32 + 'a>);
const SIDE: u32 = 512;

/// The scene as the framework target measures it: 512 × 512 centre rays, one light, no
/// secondary rays.
fn direct(mut s: Scene) -> (Scene, RenderSettings) {
    s.lights.truncate(1);
    let settings = RenderSettings {
        sampling: Sampling::Centre,
        samples: 1,
        width: SIDE,
        height: SIDE,
        max_depth: 0,
        ..Default::default()
    };
    (s, settings)
}

fn measure(name: &str, (s, settings): &(Scene, RenderSettings)) {
    let primary = primary_rays(s, SIDE, SIDE);
    let shadow = shadow_rays(s, &primary);
    let view = View::new(s, settings);
    let one = RenderSettings { threads: Some(1), ..*settings };
    let eye = |x: u32, y: u32| view.eye_ray(x as f32 + 0.5, y as f32 + 0.5);
    let pixels = (0..SIDE).flat_map(|y| (0..SIDE).map(move |x| (x, y)));
    let steps: [Step; 6] = [
        (
            "traversal",
            Box::new(|| {
                let hits = primary.iter().filter(|r| s.accel.closest_hit(r).is_some()).count();
                (hits + shadow.iter().filter(|r| s.accel.occluded(r)).count()) as f32
            }),
        ),
        (
            "packets",
            Box::new(|| {
                (hits_in_packets(s, &primary) + shadow.iter().filter(|r| s.accel.occluded(r)).count()) as f32
            }),
        ),
        (
            "eye_rays",
            Box::new(|| {
                pixels.clone().filter(|&(x, y)| s.accel.closest_hit(&eye(x, y)).is_some()).count() as f32
            }),
        ),
        (
            "tracer",
            Box::new(|| {
                let mut t = Tracer::new(s, 0);
                pixels.clone().map(|(x, y)| t.trace_primary(eye(x, y)).color.x).sum()
            }),
        ),
        (
            "pixels",
            Box::new(|| {
                let mut w = Worker::new(s, settings, &[]);
                pixels
                    .clone()
                    .map(|(x, y)| render_pixel((s, settings, &view), &mut w, x, y, &mut [])[0])
                    .sum()
            }),
        ),
        ("render", Box::new(|| render(s, &one, None).map_or(f32::NAN, |(film, _)| film.pixels[0][0]))),
    ];
    let mut times = vec![Vec::with_capacity(ROUNDS); steps.len()];
    for _ in 0..ROUNDS {
        for (k, (_, f)) in steps.iter().enumerate() {
            let t = Instant::now();
            std::hint::black_box(f());
            times[k].push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    for t in &mut times {
        t.sort_by(f64::total_cmp);
    }
    // Ratios over the traversal one ray at a time, and over it with the eye rays in packets
    // (the render's own way, so the framework cost proper).
    let (base_med, base_min) = (times[0][ROUNDS / 2], times[0][0]);
    let packet_med = times[1][ROUNDS / 2];
    for ((step, _), t) in steps.iter().zip(&times) {
        let (med, min) = (t[ROUNDS / 2], t[0]);
        println!(
            "{name:<10} {step:<10} median {med:7.2} ms ({:.2}x, {:.2}x of packets)  min {min:7.2} ms ({:.2}x)",
            med / base_med,
            med / packet_med,
            min / base_min
        );
    }
}

fn main() {
    let asked: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let wanted = |n: &str| asked.is_empty() || asked.iter().any(|a| a == n);
    let mut scenes = vec![("bunny".to_string(), repo("scenes/bunny.toml"))];
    for n in ["tetra_std", "mount_std"] {
        scenes.push((n.to_string(), repo(&format!("scenes/spd/{n}.nff"))));
    }
    for (name, path) in scenes.iter().filter(|(n, _)| wanted(n)) {
        match load_file(path) {
            Ok((s, _, _)) => measure(name, &direct(s)),
            Err(e) => eprintln!("skipped {name}: {e}"),
        }
    }
}
