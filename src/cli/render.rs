//! `glint render`: the scene loaded, the command line's image settings applied, rendered in a
//! pool of its own, every output written at once, and what the render did reported.

use super::args::{RenderArgs, Tile};
use super::load::load;
use super::progress::Reporter;
use super::stats::Stats;
use glint::aov::AovSet;
use glint::color::Display;
use glint::output::{self, Format, PngOptions};
use glint::render::{self, Progress, RenderOptions};
use glint::scene::{self, Files, LoadOptions, Reuse, Scene};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

/// What the command line asks to be written, checked before any work so that a typo costs
/// nothing: the files with their formats (each writable, none named twice), the PNG's display
/// options, and the layers to render.
pub(super) struct Outputs {
    pub targets: Vec<(PathBuf, Format)>,
    pub png: PngOptions,
    pub aov: AovSet,
}

pub(super) fn outputs(args: &RenderArgs) -> Result<Outputs, String> {
    let stem = match &args.scene {
        Some(p) => p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "glint".into()),
        None => Path::new(scene::DEFAULT_SCENE_NAME)
            .file_stem()
            .map_or("whitted".into(), |s| s.to_string_lossy().into()),
    };
    let paths = if args.outputs.is_empty() {
        vec![PathBuf::from(format!("{stem}.png"))]
    } else {
        args.outputs.clone()
    };
    let formats = paths.iter().map(|p| Format::from_path(p)).collect::<Result<Vec<_>, _>>()?;
    let mut aov = args.aov.unwrap_or_default();
    if let Some(name) = &args.layer {
        // The layer a PNG shows is rendered (and so written to EXR outputs too) even when --aov
        // does not name it.
        aov.add_name(name).map_err(|e| format!("glint: --layer: {e}"))?;
    }
    let png = PngOptions {
        display: Display { exposure: args.exposure, tonemap: args.tonemap },
        layer: args.layer.clone(),
        ..Default::default()
    };
    Ok(Outputs { targets: paths.into_iter().zip(formats).collect(), png, aov })
}

/// Every file the render will write (the outputs, then the statistics), checked writable and
/// distinct, before the scene is read.
fn check_paths(targets: &[(PathBuf, Format)], stats: Option<&Path>) -> Result<(), String> {
    let all: Vec<&Path> = targets.iter().map(|(p, _)| p.as_path()).chain(stats).collect();
    let mut seen: Vec<PathBuf> = Vec::new();
    for p in &all {
        output::check_writable(p).map_err(|e| format!("glint: {e}"))?;
        // The same file by another spelling (`./a.png`, `dir/../a.png`) is the same file.
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let same =
            dir.canonicalize().map(|d| d.join(p.file_name().unwrap_or_default())).unwrap_or(p.to_path_buf());
        if seen.contains(&same) {
            return Err(format!("glint: {} is named twice as an output", p.display()));
        }
        seen.push(same);
    }
    Ok(())
}

/// The window of `--tile I/N`, `I` taken from the batch scheduler's array index where it is `auto`.
fn tile_window(t: Tile, width: u32, height: u32) -> Result<scene::Window, String> {
    let i = match t.index {
        Some(i) => i,
        None => super::frames::array_index("I")?,
    };
    scene::Window::band(i, t.count, width, height)
}

/// The command line's image settings over the scene's own, checked.
fn apply_image_args(
    scene: &mut Scene,
    args: &RenderArgs,
    aov: AovSet,
    sampling_given: bool,
    display: Display,
) -> Result<(), String> {
    let img = &mut scene.image;
    img.width = args.width.unwrap_or(img.width);
    img.height = args.height.unwrap_or(img.height);
    // A bare OBJ's automatic camera frames the model for the image's shape: again for a new one.
    let bare_obj = args.scene.as_deref().and_then(scene::Format::of).is_some_and(scene::Format::is_mesh);
    if bare_obj && (args.width.is_some() || args.height.is_some()) {
        let aspect = img.width as f32 / img.height as f32;
        if let Some(c) = scene.accel.bounds().and_then(|(lo, hi)| scene::auto_camera(lo, hi, aspect)) {
            scene.camera = c;
        }
    }
    let img = &mut scene.image;
    img.aov = img.aov.union(aov);
    if let Some(n) = args.samples {
        img.samples = n;
        if !sampling_given && args.sampling.is_none() {
            img.sampling = scene::Sampling::for_samples(n);
        }
    }
    if let Some(mode) = args.sampling {
        img.sampling = mode;
        // The scene's samples belong to the scene's sampling: one ray a point for the others.
        if args.samples.is_none() && mode != scene::Sampling::Stratified {
            img.samples = 1;
        }
    }
    img.adaptive.threshold = args.threshold.unwrap_or(img.adaptive.threshold);
    img.adaptive.depth = args.adaptive_depth.unwrap_or(img.adaptive.depth);
    img.adaptive.display = display;
    img.max_depth = args.max_depth.unwrap_or(img.max_depth);
    if let Some(w) = img.cap_depth() {
        eprintln!("warning: {w}");
    }
    img.validate().map_err(|(field, msg)| match (field, args.samples) {
        (scene::ImageField::Samples, Some(n)) if n > 1 => format!(
            "glint: invalid options: {msg} (the scene names its sampling: add --sampling stratified for {n} rays a pixel)"
        ),
        _ => format!("glint: invalid options: {msg}"),
    })?;
    if let Some([x0, x1, y0, y1]) = args.crop {
        let w = scene::Window { x0, x1, y0, y1 };
        w.check(img.width, img.height).map_err(|e| format!("glint: --crop: {e}"))?;
        img.crop = Some(w);
    }
    if let Some(t) = args.tile {
        img.crop = Some(tile_window(t, img.width, img.height).map_err(|e| format!("glint: --tile: {e}"))?);
    }
    let lights = scene.lights.len();
    img.aov.check_lights(lights).map_err(|e| format!("glint: {e}"))?;
    Ok(())
}

/// The display transform adaptive sampling compares colours under: the PNG's among `targets`,
/// the default where there is none.
pub(super) fn display_for(targets: &[(PathBuf, Format)], png: &PngOptions) -> Display {
    match targets.iter().any(|(_, f)| *f == Format::Png) {
        true => png.display,
        false => Display::default(),
    }
}

/// The scene as the command line asks for it: read with its overrides (through `files`, where
/// given, instead of the disk's own gate), its warnings printed, the command line's image
/// settings applied (adaptive sampling comparing colours under `display`).
pub(super) fn load_for(
    args: &RenderArgs,
    display: Display,
    aov: AovSet,
    files: Option<Files>,
    reuse: Option<&Reuse>,
) -> Result<(Scene, scene::LoadReport), String> {
    glint::limits::memory_cap().map_err(|e| format!("glint: {e}"))?;
    let opts = LoadOptions {
        sets: args.sets.clone(),
        mtl: args.mtl.clone(),
        restrict_paths: args.restrict_paths,
        files,
        gltf: args.gltf.options(),
        frame: super::frames::frame_asked(args)?,
        reuse: reuse.cloned(),
    };
    if let Some(t) = args.threads {
        // Parsing and the BVH build keep to --threads too (the render and the PNG conversion
        // run in a pool of that size of their own, started below).
        render::use_threads(t as usize).map_err(|e| format!("glint: {e}"))?;
    }
    let (mut scene, report) = load(&args.scene, &opts)?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    apply_image_args(&mut scene, args, aov, report.sampling_given, display)?;
    Ok((scene, report))
}

pub fn run(args: RenderArgs) -> Result<(), String> {
    match super::frames::plan(&args)? {
        None => render_one(&args, None),
        Some(frames) => super::frames::render_frames(&args, &frames, render_one),
    }
}

/// One render of the command line's scene (for an animated scene, of `args.frame`); its BVH is
/// handed back to `reuse`, where given, for the next frame.
fn render_one(args: &RenderArgs, reuse: Option<&Reuse>) -> Result<(), String> {
    let args = args.clone();
    let Outputs { targets, mut png, aov } = outputs(&args)?;
    if args.no_overwrite && targets.iter().all(|(p, _)| p.exists()) {
        if !args.quiet {
            eprintln!("glint: skipped: every output exists (--no-overwrite)");
        }
        return Ok(());
    }
    check_paths(&targets, args.stats_json.as_deref())?;
    let (scene, report) = load_for(&args, display_for(&targets, &png), aov, None, reuse)?;
    if args.alpha {
        png.alpha_background = Some(scene.image.background);
    }

    let t_render = Instant::now();
    let progress = Arc::new(Progress::default());
    // Ctrl-C or SIGTERM: no new tiles start, the ones in flight finish, and what is done is
    // written. Setting the handler fails only if one is set already; then signals act as usual.
    let cancel = progress.clone();
    let _ = ctrlc::set_handler(move || cancel.cancel.store(true, Ordering::Relaxed));
    let reporter = (!args.quiet).then(|| Reporter::start(progress.clone()));
    let opts = RenderOptions {
        threads: args.threads.map(|t| t as usize),
        progress: Some(progress.clone()),
        ..Default::default()
    };
    // The render's workers convert the PNG's rows too, while they are awake (`render::pool`).
    let pool = render::pool(opts.threads).map_err(|e| format!("glint: {e}"))?;
    let result = pool.install(|| render::render(&scene, &opts));
    let render_time = t_render.elapsed();
    if let Some(r) = reporter {
        r.finish();
    }
    let (film, counts) = result.map_err(|e| format!("glint: {e}"))?;
    let interrupted = progress.cancel.load(Ordering::Relaxed);

    let t_write = Instant::now();
    let mut staged = pool.install(|| output::stage(&film, &targets, &png))?;
    let write_time = t_write.elapsed();

    // The stats only where they are shown: they read /proc/self/status and walk the scene.
    let stats = (args.stats_json.is_some() || !args.quiet)
        .then(|| Stats::new(&scene, &counts, &report, render_time, write_time, pool.current_num_threads()));
    if let (Some(path), Some(stats)) = (&args.stats_json, &stats) {
        // The statistics are an output too: written with the images, or none of them is.
        staged.add_bytes(path, stats.to_json().as_bytes())?;
    }
    staged.commit()?;
    if let Some(r) = reuse {
        r.keep(scene);
    }
    if counts.nonfinite_pixels > 0 {
        eprintln!(
            "warning: {} pixel(s) came out NaN or infinite and were written black",
            counts.nonfinite_pixels
        );
    }
    if let (false, Some(stats)) = (args.quiet, &stats) {
        eprintln!("{}", stats.summary());
        for (p, _) in &targets {
            eprintln!("glint: wrote {}", p.display());
        }
    }
    if interrupted {
        let (done, total) = (progress.done.load(Ordering::Relaxed), progress.total.load(Ordering::Relaxed));
        return Err(format!(
            "glint: interrupted: wrote the {done} of {total} rows that were done (alpha 0 where nothing was rendered)"
        ));
    }
    Ok(())
}
