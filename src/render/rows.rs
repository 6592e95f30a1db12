//! Centre and stratified sampling: one row of pixels per task, rendered straight into its row of
//! the film.

use super::worker::{finish_pixel, map_runs, packet, Progress, Worker, NO_RAY};
use crate::accel::PACKET;
use crate::aov::{self, LayerSpec};
use crate::camera::Raster;
use crate::color::Rgb;
use crate::film::Film;
use crate::scene::{Sampling, Scene, Window};
use crate::trace::RayCounts;
use std::sync::atomic::Ordering;
use std::sync::Arc;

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

/// Centre or stratified sampling: one row of pixels per task, rendered straight into its row of
/// the film.
pub(super) fn render_rows(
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
