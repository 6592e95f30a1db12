//! Centre and stratified sampling: one row of pixels per task, rendered straight into its row of
//! the film.

use super::view::{Job, View};
use super::worker::{finish_pixel, map_runs, packet, Progress, Worker, NO_RAY};
use crate::accel::PACKET;
use crate::aov;
use crate::color::Rgb;
use crate::film::Film;
use crate::scene::{RenderSettings, Sampling, Scene};
use crate::trace::RayCounts;

/// Renders one pixel with centre or stratified sampling; its layer values go to `layers`.
pub fn render_pixel(
    (scene, settings, view): (&Scene, &RenderSettings, &View),
    worker: &mut Worker,
    x: u32,
    y: u32,
    layers: &mut [f32],
) -> [f32; 4] {
    let n = settings.samples;
    let mut sum = Rgb::ZERO;
    let mut hits = 0u32;
    let eye = |s: u32| {
        let [px, py] = super::view::eye_point(settings.sampling, x, y, s, n);
        view.eye_ray(px, py)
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
pub(super) fn render_rows(job: &Job) -> (Film, RayCounts) {
    let Job { scene, settings, view, layout, progress, win } = *job;
    // Every pixel is computed from its full-image coordinates alone, so a region render is bit
    // for bit the same window of a full render.
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let lw = aov::width(layout);
    Progress::begin(progress, h as u64);
    let mut film = Film::new(w, h);
    film.layer_data = vec![0.0; w as usize * h as usize * lw];
    // Rows rather than tiles: a tile would go to a buffer of its own and then be copied into the
    // film, so every pixel's memory would be touched (and page-faulted in) twice. Rows
    // cost-balance as well.
    let init = || Worker::new(scene, settings, layout);
    let rows = map_runs(&mut film, w as usize, lw, init, |worker, y, pixels, layers| {
        worker.tracer.counts = RayCounts::default();
        if Progress::cancelled(progress) {
            return RayCounts::default(); // left black, alpha 0
        }
        let y = win.y0 + y as u32;
        if matches!(settings.sampling, Sampling::Centre) && settings.samples == 1 {
            // One sample a pixel: the eye rays of neighbouring pixels make the packets.
            let eye = |x: usize| {
                let [px, py] = super::view::eye_point(Sampling::Centre, win.x0 + x as u32, y, 0, 1);
                view.eye_ray(px, py)
            };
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
                let (x, layers) = (win.x0 + x as u32, &mut layers[at..at + lw]);
                *pixel = render_pixel((scene, settings, &view), worker, x, y, layers);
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
