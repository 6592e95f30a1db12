//! What the tasks of every sampling mode share: the worker's tracer and layer rows, progress and
//! cancellation, eye rays traced in packets, finished pixels, and the film cut into runs.

use crate::accel::{Hit, PACKET};
use crate::aov::{self, LayerSpec};
use crate::color::Rgb;
use crate::film::Film;
use crate::geometry::Ray;
use crate::scene::{RenderSettings, Scene};
use crate::trace::{NoRecord, RayCounts, Sample, TermRecorder, Tracer};
use glam::{Vec3A, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// A render's progress, updated by the workers as each work item (a row of pixels, or of corners)
/// finishes, and its cancellation: once `cancel` is set no new item starts, the ones in flight
/// finish, and the items not rendered are left black with alpha 0.
#[derive(Debug, Default)]
pub struct Progress {
    pub done: AtomicU64,
    pub total: AtomicU64,
    pub rays: AtomicU64,
    pub cancel: AtomicBool,
    /// When the render said how much work there is: the rate and the time left are of the work
    /// done since.
    pub started: std::sync::OnceLock<std::time::Instant>,
}

impl Progress {
    /// The render begins `total` items of work.
    pub(super) fn begin(p: &Option<Arc<Progress>>, total: u64) {
        if let Some(p) = p {
            let _ = p.started.set(std::time::Instant::now());
            p.total.store(total, Ordering::Relaxed);
        }
    }

    pub(super) fn cancelled(p: &Option<Arc<Progress>>) -> bool {
        p.as_ref().is_some_and(|p| p.cancel.load(Ordering::Relaxed))
    }

    pub(super) fn finished(p: &Option<Arc<Progress>>, counts: &RayCounts) {
        if let Some(p) = p {
            p.done.fetch_add(1, Ordering::Relaxed);
            p.rays.fetch_add(counts.total(), Ordering::Relaxed);
        }
    }
}

/// An RGBA pixel from a sum of samples: the mean colour, and alpha the share that hit. A value
/// that comes out NaN or infinite is written black (alpha kept) and counted.
pub(super) fn finish_pixel(sum: Rgb, hits: u32, n: u32, counts: &mut RayCounts) -> [f32; 4] {
    finish_mean(sum.extend(hits as f32) / n as f32, counts)
}

/// `finish_pixel` from the mean already taken: the colour in `xyz`, alpha in `w`.
#[inline]
pub(super) fn finish_mean(mean: Vec4, counts: &mut RayCounts) -> [f32; 4] {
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
    terms: TermRecorder,
    lights: usize,
    /// One row of layer values per sample of the pixel being rendered.
    pub(super) samples: Vec<f32>,
    pub(super) hits: Vec<bool>,
}

impl<'a> Worker<'a> {
    pub fn new(scene: &'a Scene, settings: &RenderSettings, layout: &'a [LayerSpec]) -> Self {
        Worker {
            tracer: Tracer::new(scene, settings.max_depth.min(crate::limits::MAX_DEPTH)),
            layout,
            terms: TermRecorder::default(),
            lights: scene.lights.len(),
            samples: Vec::new(),
            hits: Vec::new(),
        }
    }

    /// Traces one eye ray, its nearest hit `hit` found already (in a packet); with layers,
    /// appends its values to the pixel's sample rows (for `finish_layers`).
    pub(super) fn sample_hit(&mut self, ray: Ray, hit: Option<Hit>) -> Sample {
        if self.layout.is_empty() {
            return self.tracer.trace_primary_hit(ray, hit, &mut NoRecord);
        }
        self.terms.reset(self.lights);
        let s = self.tracer.trace_primary_hit(ray, hit, &mut self.terms);
        let at = self.samples.len();
        self.samples.resize(at + aov::width(self.layout), 0.0);
        aov::sample_values(self.layout, &self.terms.terms, &mut self.samples[at..]);
        self.hits.push(s.hit);
        s
    }

    /// A pixel of one sample, the eye ray `ray` with its nearest hit `hit`; its layer values go to
    /// `layers`.
    pub(super) fn one_sample_pixel(&mut self, ray: Ray, hit: Option<Hit>, layers: &mut [f32]) -> [f32; 4] {
        let sample = self.sample_hit(ray, hit);
        self.finish_layers(layers);
        finish_pixel(sample.color, sample.hit as u32, 1, &mut self.tracer.counts)
    }

    /// Combines the sample rows gathered since the last call into `out` (one value per layer
    /// value), and clears them.
    pub(super) fn finish_layers(&mut self, out: &mut [f32]) {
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
pub(super) const NO_RAY: Ray = Ray { origin: Vec3A::ZERO, dir: Vec3A::ZERO, tmin: 0.0, tmax: 0.0 };

/// The first `n` (at most [`PACKET`]) of a row's eye rays, `eye(i)`, and their nearest hits,
/// found together ([`crate::accel::Accel::closest_hits`]): neighbouring eye rays enter mostly the
/// same nodes (`benches/framework.rs` measures the gain). Lanes past `n`, and non-finite rays
/// (which `Tracer` never traces), are left out of the packet.
///
/// The rays and their hits go into the caller's `rays` and `hits` (lanes past `n` hold
/// whatever they held), rather than out as return values: three copies of them a packet.
#[inline]
pub(super) fn packet(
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
pub(super) type Corner = [f32; 4];

/// Traces the eye rays `eye(i)` for `i < out.len()` into `out`, a packet at a time; with
/// layers, their values are appended to the worker's sample rows in the same order.
pub(super) fn trace_points(
    scene: &Scene,
    worker: &mut Worker,
    eye: impl Fn(usize) -> Ray,
    out: &mut [Corner],
) {
    let (mut rays, mut hits) = ([NO_RAY; PACKET], [None; PACKET]);
    for (k, points) in out.chunks_mut(PACKET).enumerate() {
        packet(scene, points.len(), |i| eye(k * PACKET + i), &mut rays, &mut hits);
        for (i, point) in points.iter_mut().enumerate() {
            let s = worker.sample_hit(rays[i], hits[i]);
            *point = [s.color.x, s.color.y, s.color.z, if s.hit { 1.0 } else { 0.0 }];
        }
    }
}

/// The order work items are taken in: blocks of [`BLOCK`] items, item `k` in block `k / BLOCK`,
/// the blocks in the van der Corput order (their numbers' bits reversed), the items of a block in
/// turn. The items done at any moment are then spread over the image, so that the share done is
/// a fair sample of the work (the progress display's ETA rests on it), not the cheap sky above
/// the costly ground; within a block neighbours follow each other, as the caches like (rows
/// taken one by one in that order cost the SPD scenes 5%).
#[inline]
pub(super) fn spread(k: usize) -> (u64, usize) {
    (((k / BLOCK) as u64).reverse_bits(), k % BLOCK)
}

/// The items of a block of [`spread`].
const BLOCK: usize = 16;

/// A run of the film: its number, its pixels and their layer values.
type Run<'a> = (usize, &'a mut [[f32; 4]], &'a mut [f32]);

/// `f(state, k, pixels, layers)` for each run `k` of `n` pixels of the film (the last may be
/// shorter) with its `lw` layer values a pixel, one task a run, the runs in parallel in the
/// [`spread`] order, `state` made by `init` for each task and reused where rayon runs tasks in
/// one job; the results in run order. Without layers each run gets an empty slice (chunks of an
/// empty layer buffer would be none at all).
pub(super) fn map_runs<T, R: Send>(
    film: &mut Film,
    n: usize,
    lw: usize,
    init: impl Fn() -> T + Sync + Send,
    f: impl Fn(&mut T, usize, &mut [[f32; 4]], &mut [f32]) -> R + Sync + Send,
) -> Vec<R> {
    // One run per task: rayon's adaptive splitting of a range gave long runs of rows to each
    // thread, and the rows of a scene differ in cost (sky above, mountains below): 2 threads
    // scaled 1.68x on the SPD mount with it.
    let mut layers: Vec<&mut [f32]> = match lw {
        0 => Vec::new(),
        _ => film.layer_data.chunks_mut(n * lw).collect(),
    };
    let mut runs: Vec<Run> = film
        .pixels
        .chunks_mut(n)
        .enumerate()
        .map(|(k, p)| (k, p, if lw == 0 { &mut [][..] } else { std::mem::take(&mut layers[k]) }))
        .collect();
    runs.sort_unstable_by_key(|r| spread(r.0));
    in_spread_order(runs, |r| r.0, init, |t, (k, pixels, layers)| f(t, k, pixels, layers))
}

/// `f(state, item)` for each of `items` (already in [`spread`] order) in parallel, one task an
/// item, `state` made by `init` for each task; the results in the order of `index(item)`.
pub(super) fn in_spread_order<I: Send, T, R: Send>(
    items: Vec<I>,
    index: impl Fn(&I) -> usize + Sync + Send,
    init: impl Fn() -> T + Sync + Send,
    f: impl Fn(&mut T, I) -> R + Sync + Send,
) -> Vec<R> {
    let mut out: Vec<(usize, R)> =
        items.into_par_iter().with_max_len(1).map_init(init, |t, item| (index(&item), f(t, item))).collect();
    out.sort_unstable_by_key(|r| r.0);
    out.into_iter().map(|r| r.1).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows are taken spread over the image: any first part of them done is a fair sample of it,
    /// top and bottom alike; every row once, and the results in row order.
    #[test]
    fn rows_are_taken_spread_over_the_image() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut film = Film::new(1, 256);
        let taken = std::sync::Mutex::new(Vec::new());
        let out = pool.install(|| {
            map_runs(
                &mut film,
                1,
                0,
                || (),
                |_, k, _, _| {
                    taken.lock().unwrap().push(k);
                    k
                },
            )
        });
        assert_eq!(out, (0..256).collect::<Vec<_>>(), "results in row order");
        let taken = taken.into_inner().unwrap();
        let mut sorted = taken.clone();
        sorted.sort();
        assert_eq!(sorted, (0..256).collect::<Vec<_>>(), "every row once");
        // The first quarter taken reaches every quarter of the image.
        for q in 0..4 {
            assert!(taken[..64].iter().any(|&k| k / 64 == q), "quarter {q}: {:?}", &taken[..64]);
        }
    }
}
