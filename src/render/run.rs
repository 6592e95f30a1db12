//! A render started: its thread pool, the film's memory checked, the sampling mode's loop.

use super::worker::Progress;
use super::{adaptive, corners, rows};
use crate::aov::{self, AovSet};
use crate::film::Film;
use crate::scene::{Sampling, Scene, Window};
use crate::trace::RayCounts;
use std::sync::Arc;

/// How to render: the image settings come from the scene; these are the run's own.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` for every core.
    pub threads: Option<usize>,
    /// Shared with whoever reports progress or may cancel the render.
    pub progress: Option<Arc<Progress>>,
    /// The window to render instead of the image's own crop (a pixel alone, for `explain`):
    /// the scene is read, never changed, so others may trace it meanwhile.
    pub window: Option<Window>,
    /// The layers to render instead of the image's own (`None`: `scene.image.aov`).
    pub layers: Option<AovSet>,
}

/// Makes rayon's global pool `threads` workers, for a process that keeps to that many
/// throughout: parsing and the BVH build then use as many threads as the render (and the PNG
/// conversion, in the render's pool). Call it before anything parallel; calling it again with
/// the same count (each frame of a sequence does) is a no-op, with another an error.
pub fn use_threads(threads: usize) -> Result<(), String> {
    static SET: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let mut result = Ok(());
    let set = SET.get_or_init(|| {
        result = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .map_err(|e| format!("cannot start {threads} worker threads: {e}"));
        threads
    });
    result?;
    match *set == threads {
        true => Ok(()),
        false => Err(format!("the process keeps {set} worker threads: it cannot take {threads} as well")),
    }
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

/// The raster map of the scene's camera for the image settings `img`: the SPD's corner framing
/// for corner sampling, and the stratified grid of a pixel (which a thin lens stratifies over).
pub fn raster_for(scene: &Scene, img: &crate::scene::ImageSettings) -> crate::camera::Raster {
    // Adaptive sampling's pixel is the same square of the view as stratified sampling's (for
    // NFF's angle, the outermost pixel centres are the angle apart), not the SPD's corner grid.
    let mut raster = scene.camera.raster(img.width, img.height, img.sampling == Sampling::Corners);
    if img.sampling == Sampling::Stratified {
        let cols = (img.samples as f64).sqrt().ceil() as u32;
        raster.strata = (cols, img.samples.div_ceil(cols.max(1)));
    }
    raster
}

/// Renders the scene at its `[image]` settings, with the layers `scene.image.aov` asks for
/// (or the window and layers of `opts`).
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RayCounts), String> {
    let pool = own_pool(opts)?;
    let img = &scene.image;
    let raster = raster_for(scene, img);
    let layout = aov::layout(opts.layers.unwrap_or(img.aov), scene.lights.len());
    let progress = &opts.progress;
    let win = opts.window.or(img.crop).unwrap_or(Window { x0: 0, x1: img.width, y0: 0, y1: img.height });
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
        Sampling::Centre | Sampling::Stratified => {
            Ok(rows::render_rows(scene, &raster, &layout, progress, win))
        }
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
