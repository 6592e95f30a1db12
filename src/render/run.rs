//! A render started: its thread pool, the film's memory checked, the sampling mode's loop.

use super::error::RenderError;
use super::view::{Job, View};
use super::worker::Progress;
use super::{adaptive, corners, rows};
use crate::aov;
use crate::film::Film;
use crate::scene::{RenderSettings, Sampling, Scene, Window};
use crate::trace::RayCounts;
use std::sync::Arc;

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
fn own_pool(threads: Option<usize>) -> Result<Option<rayon::ThreadPool>, String> {
    let in_pool = rayon::current_thread_index().is_some();
    if in_pool && threads.is_none_or(|t| t == rayon::current_num_threads()) {
        return Ok(None);
    }
    pool(threads).map(Some)
}

/// Renders the scene as `settings` say (its window, its layers, its threads), `progress` told of
/// each row done (and, set to cancel, stopping the render: then [`RenderError::Cancelled`] with
/// what was done).
pub fn render(
    scene: &Scene,
    settings: &RenderSettings,
    progress: Option<&Arc<Progress>>,
) -> Result<(Film, RayCounts), RenderError> {
    let pool = own_pool(settings.threads).map_err(RenderError::Invalid)?;
    let layout = aov::layout(settings.layers, scene.lights.len());
    let progress = progress.cloned();
    let (width, height) = (settings.width, settings.height);
    let win = settings.window.unwrap_or(Window { x0: 0, x1: width, y0: 0, y1: height });
    win.check(width, height).map_err(RenderError::Invalid)?;
    // The film's memory is known before a ray is cast: refuse what cannot fit.
    let floats = 4 + aov::width(&layout) as u64;
    let pixels = (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64;
    let film_bytes = pixels.saturating_mul(floats).saturating_mul(4 * crate::limits::FILM_COPIES);
    // With layers, each worker holds one row of layer values per sample of the pixel in hand.
    let per_worker = (settings.samples as u64).saturating_mul(aov::width(&layout) as u64).saturating_mul(4);
    let workers = pool.as_ref().map_or_else(rayon::current_num_threads, |p| p.current_num_threads()) as u64;
    let mut bytes = film_bytes.saturating_add(per_worker.saturating_mul(workers));
    if settings.sampling == Sampling::Adaptive {
        // The corners' display values besides them; each level of refinement is checked itself.
        bytes = bytes.saturating_add(pixels.saturating_mul(12));
    }
    crate::limits::check_memory(
        &format!(
            "a film of {} x {} pixels with {floats} values each, {} sample(s) a pixel",
            win.x1 - win.x0,
            win.y1 - win.y0,
            settings.samples
        ),
        bytes,
    )?;
    let job =
        Job { scene, settings, view: View::new(scene, settings), layout: &layout, progress: &progress, win };
    let run = || match settings.sampling {
        Sampling::Corners => Ok(corners::render(&job)),
        Sampling::Adaptive => adaptive::render(&job),
        Sampling::Centre | Sampling::Stratified => Ok(rows::render_rows(&job)),
    };
    let (mut film, counts) = match &pool {
        Some(p) => p.install(run),
        None => run(),
    }?;
    film.layers = layout;
    film.origin = (win.x0, win.y0);
    film.display = (width, height);
    if Progress::cancelled(&progress) {
        return Err(RenderError::Cancelled(Box::new((film, counts))));
    }
    Ok((film, counts))
}
