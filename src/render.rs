//! The render loop: pixels in tiles over a rayon pool, samples placed per pixel.
//!
//! Every pixel depends only on its coordinates (its samples are seeded from the pixel and sample
//! index, never from a thread), and tiles are gathered in order, so the image and the ray counts
//! are bit-for-bit the same whatever the number of threads.

use crate::color::Rgb;
use crate::film::Film;
use crate::geometry::Ray;
use crate::scene::Scene;
use crate::trace::{RayCounts, Tracer};
use rayon::prelude::*;

/// Side of the square tiles handed to the workers.
const TILE: u32 = 16;

/// How to render: the image settings come from the scene; these are the run's own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// Worker threads; `None` for every core.
    pub threads: Option<usize>,
}

/// A 64-bit mix (splitmix64's finaliser; Steele, Lea and Flood 2014).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) that depends only on the pixel, the sample index and the dimension.
#[inline]
pub fn sample_random(x: u32, y: u32, s: u32, dim: u32) -> f32 {
    let h = mix(mix(mix(((x as u64) << 32) | y as u64) ^ s as u64) ^ dim as u64);
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Where sample `s` of `n` falls inside the pixel, as an offset in [0, 1)² from its top-left
/// corner. One sample: the centre. More: stratified and jittered on a grid of
/// `cols = ceil(√n)` by `rows = ceil(n / cols)` cells, sample `s` in cell `(s mod cols, s div cols)`.
#[inline]
pub fn sample_offset(x: u32, y: u32, s: u32, n: u32) -> (f32, f32) {
    if n == 1 {
        return (0.5, 0.5);
    }
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols);
    let (cx, cy) = (s % cols, s / cols);
    let jx = sample_random(x, y, s, 0);
    let jy = sample_random(x, y, s, 1);
    ((cx as f32 + jx) / cols as f32, (cy as f32 + jy) / rows as f32)
}

/// Renders one pixel: the mean of its samples; alpha is the share of primary rays that hit.
/// A value that comes out NaN or infinite is written black and counted.
pub fn render_pixel(scene: &Scene, tracer: &mut Tracer, x: u32, y: u32) -> [f32; 4] {
    let img = &scene.image;
    let n = img.samples;
    let mut sum = Rgb::ZERO;
    let mut hits = 0u32;
    for s in 0..n {
        let (ox, oy) = sample_offset(x, y, s, n);
        let dir = scene.camera.direction(x as f32 + ox, y as f32 + oy, img.width, img.height);
        let sample = tracer.trace_primary(Ray::new(scene.camera.eye, dir));
        sum += sample.color;
        hits += sample.hit as u32;
    }
    let c = sum / n as f32;
    if !c.is_finite() {
        tracer.counts.nonfinite_pixels += 1;
        return [0.0, 0.0, 0.0, hits as f32 / n as f32];
    }
    [c.x, c.y, c.z, hits as f32 / n as f32]
}

/// Renders the scene at its `[image]` settings.
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RayCounts), String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = opts.threads {
        builder = builder.num_threads(t);
    }
    let pool = builder.build().map_err(|e| format!("cannot start worker threads: {e}"))?;
    let (w, h) = (scene.image.width, scene.image.height);
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let tiles: Vec<(Vec<[f32; 4]>, RayCounts)> = pool.install(|| {
        (0..tx * ty)
            .into_par_iter()
            .map_init(
                || Tracer::new(scene, scene.image.max_depth),
                |tracer, t| {
                    tracer.counts = RayCounts::default();
                    let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
                    let mut px = Vec::with_capacity((TILE * TILE) as usize);
                    for y in y0..(y0 + TILE).min(h) {
                        for x in x0..(x0 + TILE).min(w) {
                            px.push(render_pixel(scene, tracer, x, y));
                        }
                    }
                    (px, tracer.counts)
                },
            )
            .collect()
    });
    let mut film = Film::new(w, h);
    let mut counts = RayCounts::default();
    for (t, (px, c)) in tiles.into_iter().enumerate() {
        let t = t as u32;
        let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
        let tw = (x0 + TILE).min(w) - x0;
        for (i, p) in px.into_iter().enumerate() {
            let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
            film.pixels[(y * w + x) as usize] = p;
        }
        counts.add(&c);
    }
    Ok((film, counts))
}
