//! The render loop: eye rays placed as the sampling mode asks, traced in parallel over a rayon
//! pool of the render's own (the other parallel passes, the BVH build's, the OBJ reader's and the
//! PNG conversion's, are rayon iterators where they run). Centre and stratified sampling are
//! here; the sampling at pixel corners in [`corners`], the adaptive refinement of it in
//! [`adaptive`].
//!
//! Every pixel depends only on its coordinates (its samples are seeded from the pixel and sample
//! index, never from a thread), and work items are gathered in order, so the image and the ray
//! counts are bit-for-bit the same whatever the number of threads.

mod adaptive;
mod corners;

use crate::accel::{Hit, PACKET};
use crate::aov::Terms;
use crate::aov::{self, LayerSpec};
use crate::camera::Raster;
use crate::color::Rgb;
use crate::film::Film;
use crate::geometry::Ray;
use crate::scene::{Sampling, Scene, Window};
use crate::trace::{RayCounts, Sample, Tracer};
use glam::{Vec3A, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// How to render: the image settings come from the scene; these are the run's own.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` for every core.
    pub threads: Option<usize>,
    /// Shared with whoever reports progress or may cancel the render.
    pub progress: Option<Arc<Progress>>,
}

/// A render's progress, updated by the workers as each work item (a row of pixels, or of corners)
/// finishes, and its cancellation: once `cancel` is set no new item starts, the ones in flight
/// finish, and the items not rendered are left black with alpha 0.
#[derive(Debug, Default)]
pub struct Progress {
    pub done: AtomicU64,
    pub total: AtomicU64,
    pub rays: AtomicU64,
    pub cancel: AtomicBool,
}

impl Progress {
    fn cancelled(p: &Option<Arc<Progress>>) -> bool {
        p.as_ref().is_some_and(|p| p.cancel.load(Ordering::Relaxed))
    }

    fn finished(p: &Option<Arc<Progress>>, counts: &RayCounts) {
        if let Some(p) = p {
            p.done.fetch_add(1, Ordering::Relaxed);
            p.rays.fetch_add(counts.total(), Ordering::Relaxed);
        }
    }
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
///
/// Never inlined: inlined into the pixel loop, its `ceil(√n)` was hoisted out of the loop and
/// paid by every centre-sampled pixel too (a libm call, a tenth of `render_pixel`).
#[inline(never)]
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
    finish_mean(sum.extend(hits as f32) / n as f32, counts)
}

/// `finish_pixel` from the mean already taken: the colour in `xyz`, alpha in `w`.
#[inline]
fn finish_mean(mean: Vec4, counts: &mut RayCounts) -> [f32; 4] {
    if mean.truncate().is_finite() {
        mean.to_array()
    } else {
        counts.nonfinite_pixels += 1;
        [0.0, 0.0, 0.0, mean.w]
    }
}

/// A worker's state: its tracer and the scratch space of the layers.
pub struct Worker<'a> {
    pub tracer: Tracer<'a>,
    layout: &'a [LayerSpec],
    terms: Terms,
    /// One row of layer values per sample of the pixel being rendered.
    samples: Vec<f32>,
    hits: Vec<bool>,
}

impl<'a> Worker<'a> {
    pub fn new(scene: &'a Scene, layout: &'a [LayerSpec]) -> Self {
        Worker {
            tracer: Tracer::new(scene, scene.image.max_depth.min(crate::limits::MAX_DEPTH)),
            layout,
            terms: Terms::default(),
            samples: Vec::new(),
            hits: Vec::new(),
        }
    }

    /// Traces one eye ray, its nearest hit `hit` found already (in a packet); with layers,
    /// appends its values to the pixel's sample rows (for `finish_layers`).
    fn sample_hit(&mut self, ray: Ray, hit: Option<Hit>) -> Sample {
        if self.layout.is_empty() {
            return self.tracer.trace_primary_hit(ray, hit, None);
        }
        let s = self.tracer.trace_primary_hit(ray, hit, Some(&mut self.terms));
        let at = self.samples.len();
        self.samples.resize(at + aov::width(self.layout), 0.0);
        aov::sample_values(self.layout, &self.terms, &mut self.samples[at..]);
        self.hits.push(s.hit);
        s
    }

    /// A pixel of one sample, the eye ray `ray` with its nearest hit `hit`; its layer values go to
    /// `layers`.
    fn one_sample_pixel(&mut self, ray: Ray, hit: Option<Hit>, layers: &mut [f32]) -> [f32; 4] {
        let sample = self.sample_hit(ray, hit);
        self.finish_layers(layers);
        finish_pixel(sample.color, sample.hit as u32, 1, &mut self.tracer.counts)
    }

    /// Combines the sample rows gathered since the last call into `out` (one value per layer
    /// value), and clears them.
    fn finish_layers(&mut self, out: &mut [f32]) {
        if self.layout.is_empty() {
            return;
        }
        aov::combine(self.layout, &self.samples, &self.hits, out);
        for v in out.iter_mut() {
            if v.is_nan() {
                *v = 0.0;
            }
        }
        self.samples.clear();
        self.hits.clear();
    }
}

/// A packet's lanes before its rays are made.
const NO_RAY: Ray = Ray { origin: Vec3A::ZERO, dir: Vec3A::ZERO, tmin: 0.0, tmax: 0.0 };

/// The first `n` (at most [`PACKET`]) of a row's eye rays, `eye(i)`, and their nearest hits,
/// found together ([`crate::accel::Accel::closest_hits`]): neighbouring eye rays enter mostly the
/// same nodes (`benches/framework.rs` measures the gain). Lanes past `n`, and non-finite rays
/// (which `Tracer` never traces), are left out of the packet.
///
/// The rays and their hits go into the caller's `rays` and `hits` (lanes past `n` hold
/// whatever they held), rather than out as return values: three copies of them a packet.
#[inline]
fn packet(
    scene: &Scene,
    n: usize,
    eye: impl Fn(usize) -> Ray,
    rays: &mut [Ray; PACKET],
    hits: &mut [Option<Hit>; PACKET],
) {
    for (i, r) in rays.iter_mut().enumerate().take(n) {
        *r = eye(i);
    }
    let active = (0..n).filter(|&i| rays[i].is_valid()).fold(0u32, |m, i| m | 1 << i);
    scene.accel.closest_hits(rays, active, hits);
}

/// A traced point of the image: its colour, and 1 in the last place where the eye ray hit (0
/// where it missed). 16 bytes, half a `Sample`: the corners of a 512 × 512 render are 4.2 MB.
type Corner = [f32; 4];

/// Traces the eye rays `eye(i)` for `i < out.len()` into `out`, a packet at a time; with
/// layers, their values are appended to the worker's sample rows in the same order.
fn trace_points(scene: &Scene, worker: &mut Worker, eye: impl Fn(usize) -> Ray, out: &mut [Corner]) {
    let (mut rays, mut hits) = ([NO_RAY; PACKET], [None; PACKET]);
    for (k, points) in out.chunks_mut(PACKET).enumerate() {
        packet(scene, points.len(), |i| eye(k * PACKET + i), &mut rays, &mut hits);
        for (i, point) in points.iter_mut().enumerate() {
            let s = worker.sample_hit(rays[i], hits[i]);
            *point = [s.color.x, s.color.y, s.color.z, if s.hit { 1.0 } else { 0.0 }];
        }
    }
}

/// Renders one pixel with centre or stratified sampling; its layer values go to `layers`.
pub fn render_pixel(
    scene: &Scene,
    raster: &Raster,
    worker: &mut Worker,
    x: u32,
    y: u32,
    layers: &mut [f32],
) -> [f32; 4] {
    let img = &scene.image;
    let n = img.samples;
    let mut sum = Rgb::ZERO;
    let mut hits = 0u32;
    let eye = |s: u32| {
        let (ox, oy) = match img.sampling {
            Sampling::Stratified => sample_offset(x, y, s, n),
            Sampling::Centre | Sampling::Corners | Sampling::Adaptive => (0.5, 0.5),
        };
        scene.camera.primary_ray(raster, x as f32 + ox, y as f32 + oy)
    };
    if n == 1 {
        // Alone, not through `packet`: making and handing back eight lanes of rays and hits for
        // one made the pixel loop 1.4 times as long, even with the one ray traced alone inside.
        let ray = eye(0);
        return worker.one_sample_pixel(
            ray,
            ray.is_valid().then(|| scene.accel.closest_hit(&ray)).flatten(),
            layers,
        );
    }
    // The pixel's samples, a packet at a time, in order.
    let (mut rays, mut found) = ([NO_RAY; PACKET], [None; PACKET]);
    for s0 in (0..n).step_by(PACKET) {
        let m = (n - s0).min(PACKET as u32) as usize;
        packet(scene, m, |i| eye(s0 + i as u32), &mut rays, &mut found);
        for (&ray, &hit) in rays.iter().zip(&found).take(m) {
            let sample = worker.sample_hit(ray, hit);
            sum += sample.color;
            hits += sample.hit as u32;
        }
    }
    worker.finish_layers(layers);
    finish_pixel(sum, hits, n, &mut worker.tracer.counts)
}

/// Makes rayon's global pool `threads` workers, for a process that keeps to that many
/// throughout: parsing and the BVH build then use as many threads as the render (and the PNG
/// conversion, in the render's pool). Call it before anything parallel.
pub fn use_threads(threads: usize) -> Result<(), String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))
}

/// The render's own pool, started for it, rather than the global pool of the same size: that one
/// was started before the scene was read and has slept since, and its workers, woken, often
/// began their first rows some milliseconds apart.
///
/// A caller may start the pool itself ([`pool`]) and render in it (`install`), to use the same
/// workers afterwards while they are awake: the CLI converts the PNG's rows in it.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    builder.build().map_err(|e| format!("cannot start worker threads: {e}"))
}

/// The pool `render` starts, or `None` where it runs in the pool it is called in: a worker's
/// pool of the asked-for size (the caller's own [`pool`]).
fn own_pool(opts: &RenderOptions) -> Result<Option<rayon::ThreadPool>, String> {
    let in_pool = rayon::current_thread_index().is_some();
    if in_pool && opts.threads.is_none_or(|t| t == rayon::current_num_threads()) {
        return Ok(None);
    }
    pool(opts.threads).map(Some)
}

/// Renders the scene at its `[image]` settings, with the layers `scene.image.aov` asks for.
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RayCounts), String> {
    let pool = own_pool(opts)?;
    let img = &scene.image;
    // Adaptive sampling's pixel is the same square of the view as stratified sampling's (for
    // NFF's angle, the outermost pixel centres are the angle apart), not the SPD's corner grid.
    let raster = scene.camera.raster(img.width, img.height, img.sampling == Sampling::Corners);
    let layout = aov::layout(img.aov, scene.lights.len());
    let progress = &opts.progress;
    let win = img.crop.unwrap_or(Window { x0: 0, x1: img.width, y0: 0, y1: img.height });
    win.check(img.width, img.height)?;
    // The film's memory is known before a ray is cast: refuse what cannot fit.
    let floats = 4 + aov::width(&layout) as u64;
    let pixels = (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64;
    let film_bytes = pixels.saturating_mul(floats).saturating_mul(4 * crate::limits::FILM_COPIES);
    // With layers, each worker holds one row of layer values per sample of the pixel in hand.
    let per_worker = (img.samples as u64).saturating_mul(aov::width(&layout) as u64).saturating_mul(4);
    let workers = pool.as_ref().map_or_else(rayon::current_num_threads, |p| p.current_num_threads()) as u64;
    let mut bytes = film_bytes.saturating_add(per_worker.saturating_mul(workers));
    if img.sampling == Sampling::Adaptive {
        // The corners' display values besides them; each level of refinement is checked itself.
        bytes = bytes.saturating_add(pixels.saturating_mul(12));
    }
    crate::limits::check_memory(
        &format!(
            "a film of {} x {} pixels with {floats} values each, {} sample(s) a pixel",
            win.x1 - win.x0,
            win.y1 - win.y0,
            img.samples
        ),
        bytes,
    )?;
    let run = || match img.sampling {
        Sampling::Corners => Ok(corners::render(scene, &raster, &layout, progress, win)),
        Sampling::Adaptive => adaptive::render(scene, &raster, &layout, progress, win),
        Sampling::Centre | Sampling::Stratified => Ok(render_rows(scene, &raster, &layout, progress, win)),
    };
    let (mut film, counts) = match &pool {
        Some(p) => p.install(run),
        None => run(),
    }?;
    film.layers = layout;
    film.origin = (win.x0, win.y0);
    film.display = (img.width, img.height);
    Ok((film, counts))
}

/// Centre or stratified sampling: one row of pixels per task, rendered straight into its row of
/// the film.
fn render_rows(
    scene: &Scene,
    raster: &Raster,
    layout: &[LayerSpec],
    progress: &Option<Arc<Progress>>,
    win: Window,
) -> (Film, RayCounts) {
    // Every pixel is computed from its full-image coordinates alone, so a region render is bit
    // for bit the same window of a full render.
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let lw = aov::width(layout);
    if let Some(p) = progress {
        p.total.store(h as u64, Ordering::Relaxed);
    }
    let mut film = Film::new(w, h);
    film.layer_data = vec![0.0; w as usize * h as usize * lw];
    // Rows rather than tiles: a tile would go to a buffer of its own and then be copied into the
    // film, so every pixel's memory would be touched (and page-faulted in) twice. Rows
    // cost-balance as well.
    let init = || Worker::new(scene, layout);
    let rows = map_runs(&mut film, w as usize, lw, init, |worker, y, pixels, layers| {
        worker.tracer.counts = RayCounts::default();
        if Progress::cancelled(progress) {
            return RayCounts::default(); // left black, alpha 0
        }
        let y = win.y0 + y as u32;
        if matches!(scene.image.sampling, Sampling::Centre) && scene.image.samples == 1 {
            // One sample a pixel: the eye rays of neighbouring pixels make the packets.
            let cy = y as f32 + 0.5;
            let eye = |x: usize| scene.camera.primary_ray(raster, (win.x0 + x as u32) as f32 + 0.5, cy);
            let (mut rays, mut found) = ([NO_RAY; PACKET], [None; PACKET]);
            for (k, run) in pixels.chunks_mut(PACKET).enumerate() {
                packet(scene, run.len(), |i| eye(k * PACKET + i), &mut rays, &mut found);
                for (i, pixel) in run.iter_mut().enumerate() {
                    let at = (k * PACKET + i) * lw;
                    *pixel = worker.one_sample_pixel(rays[i], found[i], &mut layers[at..at + lw]);
                }
            }
        } else {
            for (x, pixel) in pixels.iter_mut().enumerate() {
                let at = x * lw;
                *pixel = render_pixel(scene, raster, worker, win.x0 + x as u32, y, &mut layers[at..at + lw]);
            }
        }
        Progress::finished(progress, &worker.tracer.counts);
        worker.tracer.counts
    });
    let mut counts = RayCounts::default();
    for c in &rows {
        counts.add(c);
    }
    (film, counts)
}

/// `f(state, k, pixels, layers)` for each run `k` of `n` pixels of the film (the last may be
/// shorter) with its `lw` layer values a pixel, one task a run, the runs in parallel, `state`
/// made by `init` for each task and reused where rayon runs tasks in one job; the results in run
/// order. Without layers each run gets an empty slice (chunks of an empty layer buffer would be
/// none at all).
fn map_runs<T, R: Send>(
    film: &mut Film,
    n: usize,
    lw: usize,
    init: impl Fn() -> T + Sync + Send,
    f: impl Fn(&mut T, usize, &mut [[f32; 4]], &mut [f32]) -> R + Sync + Send,
) -> Vec<R> {
    // One run per task: rayon's adaptive splitting of a range gave long runs of rows to each
    // thread, and the rows of a scene differ in cost (sky above, mountains below): 2 threads
    // scaled 1.68x on the SPD mount with it.
    let runs = film.pixels.par_chunks_mut(n).with_max_len(1).enumerate();
    if lw == 0 {
        runs.map_init(init, |t, (k, pixels)| f(t, k, pixels, &mut [])).collect()
    } else {
        runs.zip(film.layer_data.par_chunks_mut(n * lw))
            .map_init(init, |t, ((k, pixels), layers)| f(t, k, pixels, layers))
            .collect()
    }
}
