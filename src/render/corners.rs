//! The SPD procedure: every pixel corner traced once, in rows of corners, then each pixel the
//! mean of its four corners.

use super::view::Job;
use super::worker::{
    finish_mean, finish_pixel, in_spread_order, map_runs, spread, trace_points, Corner, Progress, Worker,
};
use crate::aov;
use crate::color::Rgb;
use crate::film::Film;
use crate::scene::Sampling;
use crate::trace::RayCounts;
use glam::Vec4;
use rayon::prelude::*;

/// Pixel row `pixels` from its rows of corners `top` and `bottom` (one longer), without layers:
/// the four corners summed as four lanes, the colour and the hit flag (1 or 0, so that its sum is
/// the count of hits), in the order of `render`'s general loop, without its gathers and
/// bounds checks (a third of the instructions).
#[inline]
fn mean_row(top: &[Corner], bottom: &[Corner], pixels: &mut [[f32; 4]], c: &mut RayCounts) {
    for ((pixel, t), b) in pixels.iter_mut().zip(top.windows(2)).zip(bottom.windows(2)) {
        let sum = Vec4::ZERO + Vec4::from(t[0]) + Vec4::from(t[1]) + Vec4::from(b[0]) + Vec4::from(b[1]);
        // The hit flags' sum is the count of hits, exactly: `finish_pixel`'s mean in one division.
        *pixel = finish_mean(sum / 4.0, c);
    }
}

/// Pixel rows of corner rows taken at once by `means_in_place`.
const BAND: usize = 64;

/// The pixels of a `w × h` image without layers from its `(w + 1) × (h + 1)` corners, written
/// over the corners themselves: pixel `(x, y)`, the mean of corners `(x, y)` to `(x + 1, y + 1)`,
/// goes to index `y·w + x`, at or before the first of them (`y·(w + 1) + x`), so that the film
/// needs no buffer of its own. Why: a fresh film costs a page fault (and a page zeroed by the
/// kernel) every 4 KiB on top of the corners' own.
///
/// Bands of [`BAND`] pixel rows run in parallel, each over its own part of the buffer: from its
/// first pixel `y0·w` to the next band's. Taken in order, a band never writes over a corner it
/// has yet to read; but the next band's first pixels land on corner rows this band reads last
/// (from `floor(y1·w / (w + 1))` to `y1`, `y1` the next band's first row), so those are copied
/// aside first: two rows a band where `h ≤ w + 1`, which the caller checks.
fn means_in_place(mut corners: Vec<Corner>, w: usize, h: usize) -> (Vec<[f32; 4]>, RayCounts) {
    let counts: Vec<RayCounts> =
        bands(&mut corners, w, h).into_par_iter().map(|band| mean_band(band, w, h)).collect();
    corners.truncate(w * h);
    let mut total = RayCounts::default();
    for c in &counts {
        total.add(c);
    }
    (corners, total)
}

/// One band of `means_in_place`.
struct Band<'a> {
    /// Its first pixel row.
    y0: usize,
    /// Its part of the buffer: from pixel `y0·w` to the next band's first.
    pixels: &'a mut [Corner],
    /// The first corner row it reads from `copy` (past the last row: none).
    first_aside: usize,
    /// Those corner rows, copied before the next band writes over them.
    copy: Vec<Corner>,
}

/// The bands of `means_in_place` over `corners`, their copies taken.
fn bands(corners: &mut [Corner], w: usize, h: usize) -> Vec<Band<'_>> {
    let cw = w + 1;
    debug_assert!(h <= cw && corners.len() == cw * (h + 1));
    let starts: Vec<usize> = (0..h).step_by(BAND).collect();
    let aside: Vec<(usize, Vec<Corner>)> = starts
        .iter()
        .map(|&y0| match y0 + BAND {
            y1 if y1 < h => (y1 * w / cw, corners[y1 * w / cw * cw..(y1 + 1) * cw].to_vec()),
            _ => (h + 1, Vec::new()),
        })
        .collect();
    let mut out = Vec::with_capacity(starts.len());
    let mut rest = corners;
    for ((i, &y0), (first_aside, copy)) in starts.iter().enumerate().zip(aside) {
        let end = starts.get(i + 1).map_or(cw * (h + 1), |&y1| y1 * w);
        let (band, tail) = rest.split_at_mut(end - y0 * w);
        out.push(Band { y0, pixels: band, first_aside, copy });
        rest = tail;
    }
    out
}

/// The pixel rows of one band of `means_in_place`, each written over its corners once the two
/// rows it needs have been read.
fn mean_band(b: Band<'_>, w: usize, h: usize) -> RayCounts {
    let Band { y0, pixels: band, first_aside, copy } = b;
    let (cw, base) = (w + 1, y0 * w);
    let mut c = RayCounts::default();
    // Corner row `r`, into `out`: from the copy or from the band, which no pixel has been
    // written over yet (pixels up to row `r - 1` end at `r·w`, before the row's start).
    let row = |r: usize, band: &[Corner], out: &mut Vec<Corner>| {
        out.clear();
        out.extend_from_slice(match r.checked_sub(first_aside) {
            Some(k) => &copy[k * cw..(k + 1) * cw],
            None => &band[r * cw - base..(r + 1) * cw - base],
        });
    };
    let (mut top, mut bottom) = (Vec::with_capacity(cw), Vec::with_capacity(cw));
    row(y0, band, &mut top);
    for y in y0..(y0 + BAND).min(h) {
        row(y + 1, band, &mut bottom);
        mean_row(&top, &bottom, &mut band[y * w - base..(y + 1) * w - base], &mut c);
        std::mem::swap(&mut top, &mut bottom);
    }
    c
}

/// Renders the window: every pixel corner traced once, in rows of corners, then each pixel the
/// mean of its four corners.
pub(super) fn render(job: &Job) -> (Film, RayCounts) {
    let Job { scene, settings, view, layout, progress, win } = *job;
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let (cw, lw) = (w as usize + 1, aov::width(layout));
    Progress::begin(progress, h as u64 + 1);
    // The rows of corners in one buffer, one row per task (as `map_runs`, for the same reason);
    // a row's layer values come back with its counts.
    let mut corners: Vec<Corner> = vec![[0.0; 4]; cw * (h as usize + 1)];
    let mut order: Vec<(usize, &mut [Corner])> = corners.chunks_mut(cw).enumerate().collect();
    order.sort_unstable_by_key(|r| spread(r.0));
    let rows: Vec<(Vec<f32>, RayCounts)> = in_spread_order(
        order,
        |r| r.0,
        || Worker::new(scene, settings, layout),
        |worker, (y, row)| {
            worker.tracer.counts = RayCounts::default();
            worker.samples.clear();
            worker.hits.clear();
            if Progress::cancelled(progress) {
                return (vec![0.0; cw * lw], RayCounts::default()); // misses, black
            }
            let (y, x0) = (win.y0 + y as u32, win.x0);
            let eye = |x: usize| {
                let [px, py] = super::view::eye_point(Sampling::Corners, x0 + x as u32, y, 0, 4);
                view.eye_ray(px, py)
            };
            trace_points(scene, worker, eye, row);
            Progress::finished(progress, &worker.tracer.counts);
            (std::mem::take(&mut worker.samples), worker.tracer.counts)
        },
    );
    let mut counts = RayCounts::default();
    for (_, c) in &rows {
        counts.add(c);
    }
    if lw == 0 && h as usize <= cw {
        let (pixels, c) = means_in_place(corners, w as usize, h as usize);
        counts.add(&c);
        return (Film::from_pixels(w, h, pixels), counts);
    }
    // Each pixel row from the two rows of corners around it, written in place into the film,
    // rows in parallel (done serially, this took a tenth of a small scene's render; built as
    // separate rows, the copy into the film cost as much again).
    let mut film = Film::new(w, h);
    film.layer_data = vec![0.0f32; w as usize * h as usize * lw];
    let scratch = || vec![0.0f32; 4 * lw];
    let pixel_row = |corner_values: &mut Vec<f32>, y: usize, pixels: &mut [[f32; 4]], layers: &mut [f32]| {
        let mut c = RayCounts::default();
        if lw == 0 {
            mean_row(&corners[y * cw..(y + 1) * cw], &corners[(y + 1) * cw..(y + 2) * cw], pixels, &mut c);
            return c;
        }
        for (x, pixel) in pixels.iter_mut().enumerate() {
            let at = [(y, x), (y, x + 1), (y + 1, x), (y + 1, x + 1)];
            let four = at.map(|(cy, cx)| corners[cy * cw + cx]);
            let sum = four.iter().map(|k| Rgb::new(k[0], k[1], k[2])).sum::<Rgb>();
            let hit = four.map(|k| k[3] != 0.0);
            *pixel = finish_pixel(sum, hit.iter().filter(|&&h| h).count() as u32, 4, &mut c);
            if lw > 0 {
                for (k, &(cy, cx)) in at.iter().enumerate() {
                    corner_values[k * lw..(k + 1) * lw].copy_from_slice(&rows[cy].0[cx * lw..(cx + 1) * lw]);
                }
                let out = &mut layers[x * lw..(x + 1) * lw];
                aov::combine(layout, corner_values, &hit, out);
                out.iter_mut().filter(|v| v.is_nan()).for_each(|v| *v = 0.0);
            }
        }
        c
    };
    for c in &map_runs(&mut film, w as usize, lw, scratch, pixel_row) {
        counts.add(c);
    }
    (film, counts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    /// `means_in_place` gives every pixel the mean of its four corners, as a separate film
    /// would, at sizes around its band length and up to the tallest it takes (`h = w + 1`), with
    /// a corner that is infinite counted as one non-finite pixel per pixel it touches.
    #[test]
    fn pixels_in_place_are_the_means_of_their_corners() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let sizes = [(1, 1), (2, 1), (1, 2), (5, 3), (64, 64), (64, 65), (130, 129), (129, 130), (300, 65)];
        for (w, h) in sizes {
            let cw = w + 1;
            let mut corners: Vec<Corner> = (0..cw * (h + 1))
                .map(|_| [rng.f() * 4.0, rng.f(), rng.f() * 0.5, if rng.f() < 0.5 { 1.0 } else { 0.0 }])
                .collect();
            corners[cw * (h / 2) + w / 2][1] = f32::INFINITY;
            let at = |x: usize, y: usize| Vec4::from(corners[y * cw + x]);
            let mut want = Vec::new();
            let mut bad = 0;
            for y in 0..h {
                for x in 0..w {
                    let mean = (Vec4::ZERO + at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) / 4.0;
                    want.push(if mean.is_finite() {
                        mean.to_array()
                    } else {
                        bad += 1;
                        [0.0, 0.0, 0.0, mean.w]
                    });
                }
            }
            let (got, counts) = means_in_place(corners.clone(), w, h);
            assert_eq!(got, want, "{w} x {h}");
            assert_eq!(counts.nonfinite_pixels, bad, "{w} x {h}");
            assert!(bad >= 1);
            // The bands last to first, so that each one's neighbour below has written over what
            // it shares with it before the band reads it: its copy must hold those rows.
            let mut buffer = corners.clone();
            for band in bands(&mut buffer, w, h).into_iter().rev() {
                mean_band(band, w, h);
            }
            assert_eq!(buffer[..w * h], want[..], "{w} x {h}, bands last to first");
        }
    }
}
