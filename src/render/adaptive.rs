//! Whitted's adaptive supersampling (1980): eye rays through the pixel corners, and wherever the
//! four corners of a square differ by more than the threshold in a channel of their display
//! values, the square split in four and its five new points (the middles of its sides and its
//! centre) traced, recursively, to the depth limit. A square's value is the mean of its four
//! corners, a split square's the mean of its quarters, a pixel's that of its own square.
//!
//! Points lie on a grid of `2^D` steps a pixel in full-image coordinates (`D` the depth limit)
//! and each is traced once, however many squares share it: the refinement runs level by level,
//! the new points of all the squares of one level that split gathered, sorted, freed of
//! duplicates and traced in parallel. Which points are traced depends on the points' values
//! alone, and those on their full-image coordinates, so the image and the ray counts are the same
//! for any thread count, and a window of the image (a crop, a tile) is that window of the whole.

use super::error::RenderError;
use super::view::{Job, View};
use super::worker::{finish_mean, map_runs, trace_points, Corner, Progress, Worker};
use crate::aov::{self, LayerSpec};
use crate::color::{Display, SRGB_NEAR};
use crate::film::Film;
use crate::geometry::Ray;
use crate::scene::{RenderSettings, Scene, Window};
use crate::trace::RayCounts;
use glam::Vec4;
use rayon::prelude::*;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Traced points: colour and hit flag, display values, layer values (`lw` a point).
#[derive(Default)]
struct Points {
    values: Vec<Corner>,
    /// In `xyz`; `w` is 0.
    display: Vec<Vec4>,
    layers: Vec<f32>,
}

/// A traced point: its level (0 for the pixel corners) and its index among that level's points.
/// Ordered by level, then by the points' keys (each level's points are in that order), whatever
/// the window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
struct Ref {
    level: u32,
    at: u32,
}

/// A square of some level: its top-left grid point `(i, j)`, its corners (top left, top right,
/// bottom left, bottom right) and the pixel of the window it lies in (`y·w + x`).
#[derive(Clone, Copy, Debug, Default)]
struct Square {
    i: u32,
    j: u32,
    corners: [Ref; 4],
    pixel: u32,
}

/// One level `k ≥ 1` of refinement: the points first traced for it, and the squares of the
/// level that did not split. The level's squares are the quarters of the squares of level `k - 1`
/// that split, in their order, so that the squares of one pixel are together, and pixels follow
/// each other as the image reads.
struct Level {
    points: Points,
    leaves: Vec<Square>,
    /// The points' keys (where they are), in the points' order.
    keys: Vec<u64>,
}

/// Every point traced for a window, and the squares they make.
struct Grid {
    /// Grid steps a pixel: `2^depth`.
    step: u32,
    threshold: f32,
    display: Display,
    win: Window,
    lw: usize,
    /// Level 0: the window's pixel corners, `(w + 1)·(h + 1)`, row by row.
    base: Points,
    /// Whether each row of `base` was traced (all of them unless the render was cancelled).
    base_done: Vec<bool>,
    /// Whether each pixel of the window split, row by row.
    split_pixels: Vec<bool>,
    /// Levels 1, 2, ...: those whose points were all traced.
    levels: Vec<Level>,
}

impl Grid {
    #[inline]
    fn points(&self, level: u32) -> &Points {
        match level {
            0 => &self.base,
            k => &self.levels[k as usize - 1].points,
        }
    }

    #[inline]
    fn value(&self, r: Ref) -> Corner {
        self.points(r.level).values[r.at as usize]
    }

    /// Pixel `(x, y)` of the window as a square of level 0.
    #[inline]
    fn pixel(&self, x: usize, y: usize) -> Square {
        let (w, cw) = ((self.win.x1 - self.win.x0) as usize, (self.win.x1 - self.win.x0) as usize + 1);
        let at = (y * cw + x) as u32;
        let r = |at: u32| Ref { level: 0, at };
        let (i, j) = ((self.win.x0 + x as u32) * self.step, (self.win.y0 + y as u32) * self.step);
        let corners = [r(at), r(at + 1), r(at + cw as u32), r(at + cw as u32 + 1)];
        Square { i, j, corners, pixel: (y * w + x) as u32 }
    }

    /// Whether a square's corners differ in display value by more than the threshold in some
    /// channel: from the display values as stored (within `SRGB_NEAR` of the exact ones), or,
    /// where those leave it in doubt, from the exact display values of the corners' colours.
    #[inline]
    fn differs(&self, s: &Square) -> bool {
        let [a, b, c, d] = s.corners.map(|r| self.points(r.level).display[r.at as usize]);
        let spread = a.max(b).max(c.max(d)) - a.min(b).min(c.min(d));
        let margin = 2.0 * SRGB_NEAR;
        if spread.cmpgt(Vec4::splat(self.threshold + margin)).any() {
            return true;
        }
        if spread.truncate().cmplt(glam::Vec3::splat(self.threshold - margin)).all() {
            return false;
        }
        let [a, b, c, d] = s.corners.map(|r| self.display.rgb(Vec4::from(self.value(r)).truncate()));
        let spread = a.max(b).max(c.max(d)) - a.min(b).min(c.min(d));
        spread.cmpgt(glam::Vec3::splat(self.threshold)).any()
    }

    /// The squares of level 0 that split (the pixels whose corners differ), in rows of the image.
    fn split_pixels(&mut self) -> Vec<Square> {
        let (w, h) = ((self.win.x1 - self.win.x0) as usize, (self.win.y1 - self.win.y0) as usize);
        let grid = &*self;
        let split: Vec<Square> = (0..h)
            .into_par_iter()
            .filter(|&y| grid.base_done[y] && grid.base_done[y + 1])
            .flat_map_iter(|y| (0..w).map(move |x| grid.pixel(x, y)).filter(move |s| grid.differs(s)))
            .collect();
        for s in &split {
            self.split_pixels[s.pixel as usize] = true;
        }
        split
    }

    /// The points, with their weights, that the window's pixel `p` (its square `square`) rests
    /// on, appended to `out` in a fixed order: the corners of its squares that did not split,
    /// level by level, each level's in order, their weights `4^-(k+1)` at level `k`. `cursors`
    /// hold where each level's squares of the pixel begin, and are moved past them.
    fn gather(&self, square: &Square, cursors: &mut [usize], out: &mut Vec<(Ref, f32)>) {
        let p = square.pixel;
        if self.levels.is_empty() || !self.split_pixels[p as usize] {
            out.extend(square.corners.map(|r| (r, 0.25)));
            return;
        }
        let mut weight = 0.25;
        for (level, at) in self.levels.iter().zip(cursors.iter_mut()) {
            weight *= 0.25;
            while *at < level.leaves.len() && level.leaves[*at].pixel == p {
                out.extend(level.leaves[*at].corners.map(|r| (r, weight)));
                *at += 1;
            }
        }
    }
}

/// A point's key: its pixel (row, then column), then its place in the pixel (row, then column),
/// so that keys sort pixel by pixel, and the points of one pixel row can be sorted apart from the
/// others' (in parallel). Neighbouring eye rays, in a packet and one after another, then lie in
/// one pixel or the next.
struct Key;

impl Key {
    #[inline]
    fn of(i: u32, j: u32, depth: u32) -> u64 {
        let mask = (1u32 << depth) - 1;
        let (px, py, li, lj) = (i >> depth, j >> depth, i & mask, j & mask);
        (py as u64) << 40 | (px as u64) << 16 | (lj as u64) << 8 | li as u64
    }

    #[inline]
    fn pixel_row(k: u64) -> u32 {
        (k >> 40) as u32
    }

    #[inline]
    fn point(k: u64, depth: u32) -> (u32, u32) {
        let (py, px, lj, li) =
            ((k >> 40) as u32, (k >> 16) as u32 & 0xff_ffff, (k >> 8) as u32 & 0xff, k as u32 & 0xff);
        ((px << depth) | li, (py << depth) | lj)
    }
}

/// The new points of the squares that split (`split`, in order of their pixels, of a window `w`
/// pixels wide and `h` high whose first row is `y0`): their distinct keys in order, and for each
/// square `s` and its new point `n` (top, left, right, bottom middle, centre) the index of its
/// key among them, at `5s + n`. Done pixel row by pixel row in parallel: a point lies in its own
/// square's pixel row or, on its bottom edge, in the next.
fn new_points(
    split: &[Square],
    half: u32,
    depth: u32,
    (w, h, y0): (usize, usize, u32),
) -> (Vec<u64>, Vec<u32>) {
    let row_of = |s: &Square| s.pixel as usize / w;
    // Where the squares of each pixel row begin, and one past the last.
    let starts: Vec<usize> = (0..=h + 1).map(|r| split.partition_point(|s| row_of(s) < r)).collect();
    let points = |s: usize| {
        let Square { i, j, .. } = split[s];
        let (m, e, b) = (i + half, i + 2 * half, j + 2 * half);
        let at = [(m, j), (i, j + half), (e, j + half), (m, b), (m, j + half)];
        (0..5).map(move |n| (Key::of(at[n].0, at[n].1, depth), (5 * s + n) as u32))
    };
    // Each pixel row's points, sorted, each with its slot.
    let rows: Vec<Vec<(u64, u32)>> = (0..=h)
        .into_par_iter()
        .map(|r| {
            let mine = |e: &(u64, u32)| (Key::pixel_row(e.0) - y0) as usize == r;
            let from = starts[r.saturating_sub(1)];
            let mut out: Vec<(u64, u32)> = (from..starts[r + 1]).flat_map(points).filter(mine).collect();
            out.sort_unstable();
            out
        })
        .collect();
    let mut keys = Vec::with_capacity(5 * split.len() / 2);
    let mut index = vec![0u32; 5 * split.len()];
    for row in &rows {
        for &(k, slot) in row {
            if keys.last() != Some(&k) {
                keys.push(k);
            }
            index[slot as usize] = keys.len() as u32 - 1;
        }
    }
    (keys, index)
}

/// The quarters of square `s` of level `k - 1`, whose new points at level `k` are `new` (top,
/// left, right and bottom middles, centre).
fn quarters(s: &Square, new: [Ref; 5], half: u32) -> [Square; 4] {
    let Square { i, j, corners: [tl, tr, bl, br], pixel } = *s;
    let [t, l, r, b, c] = new;
    [
        Square { i, j, corners: [tl, t, l, c], pixel },
        Square { i: i + half, j, corners: [t, tr, c, r], pixel },
        Square { i, j: j + half, corners: [l, c, bl, b], pixel },
        Square { i: i + half, j: j + half, corners: [c, r, b, br], pixel },
    ]
}

/// Adds `more` to the leaves of a level, keeping them in order of pixel (`more`, the squares that
/// were to split, are in that order already).
fn merge_leaves(leaves: &mut Vec<Square>, more: Vec<Square>) {
    let mut all = Vec::with_capacity(leaves.len() + more.len());
    let (mut a, mut b) = (leaves.drain(..).peekable(), more.into_iter().peekable());
    while let (Some(x), Some(y)) = (a.peek(), b.peek()) {
        let next = if x.pixel <= y.pixel { a.next() } else { b.next() };
        all.extend(next);
    }
    all.extend(a);
    all.extend(b);
    *leaves = all;
}

/// A pixel's points sorted, each once, its weights summed (exactly: they are powers of two no
/// smaller than `4^-(depth+1)`, their sums at most 1).
fn merge_points(points: &mut Vec<(Ref, f32)>) {
    points.sort_unstable_by_key(|p| p.0);
    points.dedup_by(|later, kept| {
        let same = later.0 == kept.0;
        if same {
            kept.1 += later.1;
        }
        same
    });
}

/// A worker's scratch space for the pixels: the points of one pixel with their weights, and
/// their layer values, hit flags and weights as `aov::combine_weighted` takes them.
#[derive(Default)]
struct Scratch {
    points: Vec<(Ref, f32)>,
    /// Where the next pixel's squares begin in each level.
    cursors: Vec<usize>,
    rows: Vec<f32>,
    hits: Vec<bool>,
    weights: Vec<f32>,
}

/// Renders the window with adaptive sampling.
pub(super) fn render(job: &Job) -> Result<(Film, RayCounts), RenderError> {
    let (grid, mut counts) = refine(job)?;
    let film = pixels(&grid, job.layout, &mut counts);
    Ok((film, counts))
}

/// The image points that pixel `(x, y)` rests on under adaptive sampling, each once with its
/// weight, in the order of their levels, and the render's sum over them: each point's index and
/// weight in the order the render adds them (a point shared by several squares once for each).
/// From its refinement alone (a window of one pixel, which the whole image's refinement equals
/// there).
pub(super) fn pixel_points(
    (scene, settings, view): (&Scene, &RenderSettings, &View),
    x: u32,
    y: u32,
) -> Result<AdaptivePixel, String> {
    let win = Window { x0: x, x1: x + 1, y0: y, y1: y + 1 };
    let (grid, _) = refine(&Job { scene, settings, view: *view, layout: &[], progress: &None, win })?;
    let mut gathered = Vec::new();
    grid.gather(&grid.pixel(0, 0), &mut vec![0; grid.levels.len()], &mut gathered);
    let mut points = gathered.clone();
    merge_points(&mut points);
    let step = grid.step as f32;
    let place = |r: Ref| match r.level {
        0 => [(x + r.at % 2) as f32, (y + r.at / 2) as f32],
        k => {
            let (i, j) = Key::point(grid.levels[k as usize - 1].keys[r.at as usize], settings.adaptive.depth);
            [i as f32 / step, j as f32 / step]
        }
    };
    let sum =
        gathered.iter().map(|(r, w)| (points.binary_search_by_key(r, |p| p.0).unwrap_or(0), *w)).collect();
    Ok(AdaptivePixel { points: points.into_iter().map(|(r, w)| (place(r), w)).collect(), sum })
}

/// [`pixel_points`]: the distinct points with their weights, and the render's sum over them.
pub(super) struct AdaptivePixel {
    pub points: Vec<([f32; 2], f32)>,
    pub sum: Vec<(usize, f32)>,
}

/// Traces the points of the window's refinement, level by level.
fn refine(job: &Job) -> Result<(Grid, RayCounts), RenderError> {
    let Job { scene, settings: all, view, layout, progress, win } = *job;
    let settings = all.adaptive;
    let (w, h) = ((win.x1 - win.x0) as usize, (win.y1 - win.y0) as usize);
    let (cw, lw) = (w + 1, aov::width(layout));
    let step = 1u32 << settings.depth;
    // One unit of progress per row of corners at level 0, as many again for each level after.
    let units = h as u64 + 1;
    Progress::begin(progress, units * (settings.depth as u64 + 1));
    let tracing = Tracing { scene, settings: all, layout, display: settings.display, progress };
    let base_eye = |p: usize| {
        let (x, y) = (win.x0 + (p % cw) as u32, win.y0 + (p / cw) as u32);
        let [px, py] = super::view::eye_point(crate::scene::Sampling::Adaptive, x, y, 0, 4);
        view.eye_ray(px, py)
    };
    let (base, mut counts, base_done) = tracing.trace(cw * (h + 1), cw, base_eye);
    let mut grid = Grid {
        step,
        threshold: settings.threshold,
        display: settings.display,
        win,
        lw,
        base,
        base_done,
        split_pixels: vec![false; w * h],
        levels: Vec::new(),
    };
    let mut split = grid.split_pixels();
    let mut reached = 0;
    for k in 1..=settings.depth {
        if split.is_empty() || Progress::cancelled(progress) {
            break;
        }
        reached = k;
        let half = step >> k;
        // At most five new points a square that splits (their keys, slots and indices, then
        // the points), and its four quarters: refused before they are made.
        let per_point = 8 + 4 + 8 + 4 + 2 * std::mem::size_of::<Vec4>() + 4 * lw;
        let per_split = 5 * per_point + 4 * std::mem::size_of::<Square>();
        let bytes = (split.len() as u64).saturating_mul(per_split as u64);
        let what = format!("adaptive sampling's level {k}, for {} squares that split,", split.len());
        crate::limits::check_memory(&what, bytes)?;
        if 5 * split.len() as u64 > u32::MAX as u64 {
            return Err(RenderError::Invalid(format!("{what} has more points than glint counts (2^32)")));
        }
        let (keys, index) = new_points(&split, half, settings.depth, (w, h, win.y0));
        let chunk = keys.len().div_ceil(units as usize).max(1);
        let eye = |p: usize| {
            let (i, j) = Key::point(keys[p], settings.depth);
            view.eye_ray(i as f32 / step as f32, j as f32 / step as f32)
        };
        let (points, c, done) = tracing.trace(keys.len(), chunk, eye);
        counts.add(&c);
        tracing.advance(units - done.len() as u64);
        if done.iter().any(|d| !d) {
            break; // cancelled: the level is left out, and the squares before it not split
        }
        grid.levels.push(Level { points, leaves: Vec::new(), keys });
        let new = |s: usize| std::array::from_fn(|n| Ref { level: k, at: index[5 * s + n] });
        // The quarters, and whether each splits (at the last level none does).
        let last = k == settings.depth;
        const CHUNK: usize = 1024;
        let parts: Vec<(Vec<Square>, Vec<Square>)> = split
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, part)| {
                let (mut next, mut leaves) = (Vec::new(), Vec::with_capacity(4 * part.len()));
                for (o, sq) in part.iter().enumerate() {
                    for q in quarters(sq, new(c * CHUNK + o), half) {
                        if !last && grid.differs(&q) {
                            next.push(q)
                        } else {
                            leaves.push(q)
                        }
                    }
                }
                (next, leaves)
            })
            .collect();
        split = parts.iter().flat_map(|p| p.0.iter().copied()).collect();
        if let Some(level) = grid.levels.last_mut() {
            level.leaves = parts.iter().flat_map(|p| p.1.iter().copied()).collect();
        }
    }
    // A level left out leaves the squares before it whole: leaves in their place.
    if !split.is_empty() {
        match grid.levels.last_mut() {
            Some(last) => merge_leaves(&mut last.leaves, split),
            None => grid.split_pixels.iter_mut().for_each(|f| *f = false),
        }
    }
    // The levels never reached are done too.
    tracing.advance(units * (settings.depth - reached) as u64);
    Ok((grid, counts))
}

/// The film of the window from its grid of points.
fn pixels(grid: &Grid, layout: &[LayerSpec], counts: &mut RayCounts) -> Film {
    let win = grid.win;
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    let lw = grid.lw;
    let mut film = Film::new(w, h);
    film.layer_data = vec![0.0; w as usize * h as usize * lw];
    let row = |s: &mut Scratch, y: usize, pixels: &mut [[f32; 4]], layers: &mut [f32]| {
        let mut c = RayCounts::default();
        if !(grid.base_done[y] && grid.base_done[y + 1]) {
            return c; // cancelled before its corners were traced: black, alpha 0
        }
        // Where the row's squares begin in each level.
        let first = (y * w as usize) as u32;
        s.cursors.clear();
        s.cursors.extend(grid.levels.iter().map(|l| l.leaves.partition_point(|q| q.pixel < first)));
        for (x, pixel) in pixels.iter_mut().enumerate() {
            s.points.clear();
            grid.gather(&grid.pixel(x, y), &mut s.cursors, &mut s.points);
            // In the order gathered: a point shared by several squares of the pixel is added
            // once for each, the same way in any window.
            let mut sum = Vec4::ZERO;
            for &(r, wt) in &s.points {
                sum += Vec4::from(grid.value(r)) * wt;
            }
            *pixel = finish_mean(sum, &mut c);
            if lw > 0 {
                pixel_layers(grid, layout, s, &mut layers[x * lw..(x + 1) * lw]);
            }
        }
        c
    };
    for c in &map_runs(&mut film, w as usize, lw, Scratch::default, row) {
        counts.add(c);
    }
    film
}

/// The layer values of the pixel whose points are in `s.points`, weighted as its colour, each
/// point once.
fn pixel_layers(grid: &Grid, layout: &[LayerSpec], s: &mut Scratch, out: &mut [f32]) {
    let lw = grid.lw;
    merge_points(&mut s.points);
    s.rows.clear();
    s.hits.clear();
    s.weights.clear();
    for &(r, wt) in &s.points {
        let (p, at) = (grid.points(r.level), r.at as usize);
        s.rows.extend_from_slice(&p.layers[at * lw..(at + 1) * lw]);
        s.hits.push(p.values[at][3] != 0.0);
        s.weights.push(wt);
    }
    aov::combine_weighted(layout, &s.rows, &s.hits, &s.weights, out);
    out.iter_mut().filter(|v| v.is_nan()).for_each(|v| *v = 0.0);
}

/// What tracing a set of points needs.
struct Tracing<'a> {
    scene: &'a Scene,
    settings: &'a RenderSettings,
    layout: &'a [LayerSpec],
    display: Display,
    progress: &'a Option<Arc<Progress>>,
}

impl Tracing<'_> {
    /// Traces points `0..n` (`eye(p)` the eye ray of point `p`) in tasks of `chunk` points, each
    /// task one unit of progress; returns them with their ray counts and which tasks ran (once
    /// the render is cancelled no new task starts).
    fn trace(
        &self,
        n: usize,
        chunk: usize,
        eye: impl Fn(usize) -> Ray + Sync,
    ) -> (Points, RayCounts, Vec<bool>) {
        let (scene, settings, layout, progress) = (self.scene, self.settings, self.layout, self.progress);
        let mut values = vec![[0.0f32; 4]; n];
        let mut display = vec![Vec4::ZERO; n];
        let tasks: Vec<(Vec<f32>, RayCounts, bool)> = values
            .par_chunks_mut(chunk)
            .zip(display.par_chunks_mut(chunk))
            .with_max_len(1)
            .enumerate()
            .map_init(
                || Worker::new(scene, settings, layout),
                |worker, (t, (values, display))| {
                    worker.tracer.counts = RayCounts::default();
                    worker.samples.clear();
                    worker.hits.clear();
                    if Progress::cancelled(progress) {
                        return (Vec::new(), RayCounts::default(), false);
                    }
                    trace_points(scene, worker, |p| eye(t * chunk + p), values);
                    for (d, v) in display.iter_mut().zip(values.iter()) {
                        *d = self.display.rgb_near(Vec4::from(*v).truncate()).extend(0.0);
                    }
                    Progress::finished(progress, &worker.tracer.counts);
                    (std::mem::take(&mut worker.samples), worker.tracer.counts, true)
                },
            )
            .collect();
        let lw = aov::width(layout);
        let mut layers = Vec::with_capacity(if lw > 0 { n * lw } else { 0 });
        let mut counts = RayCounts::default();
        let mut done = Vec::with_capacity(tasks.len());
        for (t, (l, c, ran)) in tasks.into_iter().enumerate() {
            if lw > 0 {
                if ran {
                    layers.extend_from_slice(&l);
                } else {
                    layers.resize(((t + 1) * chunk).min(n) * lw, 0.0);
                }
            }
            counts.add(&c);
            done.push(ran);
        }
        (Points { values, display, layers }, counts, done)
    }

    /// Counts `units` of progress as done without work.
    fn advance(&self, units: u64) {
        if let Some(p) = self.progress {
            p.done.fetch_add(units, Ordering::Relaxed);
        }
    }
}
