//! The render loop: eye rays placed as the sampling mode asks, traced in parallel over a rayon
//! pool; the only module that imports rayon.
//!
//! Every pixel depends only on its coordinates (its samples are seeded from the pixel and sample
//! index, never from a thread), and work items are gathered in order, so the image and the ray
//! counts are bit-for-bit the same whatever the number of threads.

use crate::camera::Raster;
use crate::color::Rgb;
use crate::film::Film;
use crate::scene::{Sampling, Scene};
use crate::trace::{RayCounts, Sample, Tracer};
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

/// Where stratified sample `s` of `n` falls inside pixel `(x, y)`, as an offset in [0, 1)² from its
/// top-left corner: on a grid of `cols = ceil(√n)` by `rows = ceil(n / cols)` cells, sample `s` in
/// cell `(s mod cols, s div cols)`, jittered inside it.
#[inline]
pub fn sample_offset(x: u32, y: u32, s: u32, n: u32) -> (f32, f32) {
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols);
    let (cx, cy) = (s % cols, s / cols);
    let jx = sample_random(x, y, s, 0);
    let jy = sample_random(x, y, s, 1);
    ((cx as f32 + jx) / cols as f32, (cy as f32 + jy) / rows as f32)
}

/// An RGBA pixel from a sum of samples: the mean colour, and alpha the share that hit. A value
/// that comes out NaN or infinite is written black (alpha kept) and counted.
fn finish_pixel(sum: Rgb, hits: u32, n: u32, counts: &mut RayCounts) -> [f32; 4] {
    let c = sum / n as f32;
    let a = hits as f32 / n as f32;
    if c.is_finite() {
        [c.x, c.y, c.z, a]
    } else {
        counts.nonfinite_pixels += 1;
        [0.0, 0.0, 0.0, a]
    }
}

/// Renders one pixel with centre or stratified sampling.
pub fn render_pixel(scene: &Scene, raster: &Raster, tracer: &mut Tracer, x: u32, y: u32) -> [f32; 4] {
    let img = &scene.image;
    let n = img.samples;
    let mut sum = Rgb::ZERO;
    let mut hits = 0u32;
    for s in 0..n {
        let (ox, oy) = match img.sampling {
            Sampling::Stratified => sample_offset(x, y, s, n),
            Sampling::Centre | Sampling::Corners => (0.5, 0.5),
        };
        let sample = tracer.trace_primary(scene.camera.primary_ray(raster, x as f32 + ox, y as f32 + oy));
        sum += sample.color;
        hits += sample.hit as u32;
    }
    finish_pixel(sum, hits, n, &mut tracer.counts)
}

fn pool(opts: &RenderOptions) -> Result<rayon::ThreadPool, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = opts.threads {
        builder = builder.num_threads(t);
    }
    builder.build().map_err(|e| format!("cannot start worker threads: {e}"))
}

/// The number of worker threads a render with these options uses.
pub fn thread_count(opts: &RenderOptions) -> usize {
    opts.threads.unwrap_or_else(rayon::current_num_threads)
}

/// Renders the scene at its `[image]` settings.
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RayCounts), String> {
    let pool = pool(opts)?;
    let img = &scene.image;
    let raster = scene.camera.raster(img.width, img.height, img.sampling == Sampling::Corners);
    Ok(pool.install(|| match img.sampling {
        Sampling::Corners => render_corners(scene, &raster),
        Sampling::Centre | Sampling::Stratified => render_tiles(scene, &raster),
    }))
}

fn render_tiles(scene: &Scene, raster: &Raster) -> (Film, RayCounts) {
    let (w, h) = (scene.image.width, scene.image.height);
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let tiles: Vec<(Vec<[f32; 4]>, RayCounts)> = (0..tx * ty)
        .into_par_iter()
        .map_init(
            || Tracer::new(scene, scene.image.max_depth),
            |tracer, t| {
                tracer.counts = RayCounts::default();
                let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
                let mut px = Vec::with_capacity((TILE * TILE) as usize);
                for y in y0..(y0 + TILE).min(h) {
                    for x in x0..(x0 + TILE).min(w) {
                        px.push(render_pixel(scene, raster, tracer, x, y));
                    }
                }
                (px, tracer.counts)
            },
        )
        .collect();
    let mut film = Film::new(w, h);
    let mut counts = RayCounts::default();
    for (t, (px, c)) in tiles.into_iter().enumerate() {
        let t = t as u32;
        let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
        let tw = (x0 + TILE).min(w) - x0;
        for (i, p) in px.into_iter().enumerate() {
            let (x, y) = ((x0 + i as u32 % tw) as usize, (y0 + i as u32 / tw) as usize);
            film.pixels[y * w as usize + x] = p;
        }
        counts.add(&c);
    }
    (film, counts)
}

/// The SPD procedure: every pixel corner traced once, in rows of corners, then each pixel the mean
/// of its four corners.
fn render_corners(scene: &Scene, raster: &Raster) -> (Film, RayCounts) {
    let (w, h) = (scene.image.width, scene.image.height);
    let rows: Vec<(Vec<Sample>, RayCounts)> = (0..=h)
        .into_par_iter()
        .map_init(
            || Tracer::new(scene, scene.image.max_depth),
            |tracer, y| {
                tracer.counts = RayCounts::default();
                let row = (0..=w)
                    .map(|x| tracer.trace_primary(scene.camera.primary_ray(raster, x as f32, y as f32)))
                    .collect();
                (row, tracer.counts)
            },
        )
        .collect();
    let mut counts = RayCounts::default();
    for (_, c) in &rows {
        counts.add(c);
    }
    let mut film = Film::new(w, h);
    for y in 0..h as usize {
        for x in 0..w as usize {
            let corners = [rows[y].0[x], rows[y].0[x + 1], rows[y + 1].0[x], rows[y + 1].0[x + 1]];
            let sum = corners.iter().map(|s| s.color).sum::<Rgb>();
            let hits = corners.iter().filter(|s| s.hit).count() as u32;
            film.pixels[y * w as usize + x] = finish_pixel(sum, hits, 4, &mut counts);
        }
    }
    (film, counts)
}
