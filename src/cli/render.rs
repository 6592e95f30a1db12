//! `glint render`: the scene loaded, the command line's image settings applied, rendered in a
//! pool of its own, every output written at once, and what the render did reported.

use super::args::{FrameArg, RenderArgs, Tile};
use super::load::load;
use super::progress::Reporter;
use super::stats::Stats;
use glint::aov::AovSet;
use glint::color::Display;
use glint::output::{self, Format, PngOptions};
use glint::render::{self, Progress};
use glint::scene::{self, Files, LoadOptions, Loaded, RenderSettings, Reuse};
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
    let paths = if args.outputs.is_empty() {
        vec![PathBuf::from(format!("{}.png", stem(args)))]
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

/// The command line's render settings over the file's `img`, checked: the scene is not touched.
fn apply_image_args(
    mut img: RenderSettings,
    lights: usize,
    args: &RenderArgs,
    aov: AovSet,
    report: &mut scene::LoadReport,
    display: Display,
) -> Result<RenderSettings, String> {
    let sampling_given = report.sampling_given;
    // One side alone takes the other from the camera's aspect ratio, where it has one (a camera
    // that frames the scene automatically is made for the image's shape when it is rendered).
    (img.width, img.height) = img
        .one_side(args.width, args.height)
        .unwrap_or((args.width.unwrap_or(img.width), args.height.unwrap_or(img.height)));
    img.layers = img.layers.union(aov);
    img.threads = args.threads.map(|t| t as usize);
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
        report.warnings.push(w);
    }
    let mode = img.sampling;
    img.validate().map_err(|(field, msg)| {
        // A hint only where the rule of one ray a point is what failed, naming whose sampling.
        let one_ray = field == scene::ImageField::Samples && mode != scene::Sampling::Stratified;
        let hint = match (args.samples, args.sampling) {
            (Some(n), None) if one_ray && sampling_given => format!(
                " (the scene names its sampling, \"{}\": add --sampling stratified for {n} rays a pixel)",
                mode.name()
            ),
            (Some(_), Some(m)) if one_ray => format!(
                " (--sampling {} takes one ray a point: leave out --samples, or use --sampling stratified)",
                m.name()
            ),
            _ => String::new(),
        };
        format!("glint: invalid options: {msg}{hint}")
    })?;
    if let Some([x0, x1, y0, y1]) = args.crop {
        let w = scene::Window { x0, x1, y0, y1 };
        w.check(img.width, img.height).map_err(|e| format!("glint: --crop: {e}"))?;
        img.window = Some(w);
    }
    if let Some(t) = args.tile {
        img.window = Some(tile_window(t, img.width, img.height).map_err(|e| format!("glint: --tile: {e}"))?);
    }
    img.layers.check_lights(lights).map_err(|e| format!("glint: {e}"))?;
    Ok(img)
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
) -> Result<Loaded, String> {
    let loaded = load_quietly(args, display, aov, files, reuse)?;
    for w in &loaded.2.warnings {
        super::warn(w);
    }
    Ok(loaded)
}

/// [`load_for`], its warnings left in the report.
pub(super) fn load_quietly(
    args: &RenderArgs,
    display: Display,
    aov: AovSet,
    files: Option<Files>,
    reuse: Option<&Reuse>,
) -> Result<Loaded, String> {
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
    let (scene, file, mut report) = load(&args.scene, &opts)?;
    let settings = apply_image_args(file, scene.lights.len(), args, aov, &mut report, display)?;
    Ok((scene, settings, report))
}

pub fn run(args: RenderArgs) -> Result<(), String> {
    let Outputs { targets, png, aov } = outputs(&args)?;
    let first = super::frames::first_frame(&args)?;
    // A frame asked for by number (alone or first of a range) is known before the load, and
    // with it the paths that frame writes: checked before the scene is read.
    let named = |f: Option<u32>, targets: &[(PathBuf, Format)]| -> Result<Vec<(PathBuf, Format)>, String> {
        targets.iter().map(|(p, fmt)| super::frames::framed(p, f).map(|p| (p, *fmt))).collect()
    };
    let stats_of =
        |f: Option<u32>| args.stats_json.as_deref().map(|p| super::frames::framed(p, f)).transpose();
    let skip = |t: &[(PathBuf, Format)]| args.no_overwrite && t.iter().all(|(p, _)| p.exists());
    // Known before the load where the outputs are named: a frame asked for, or a still (a
    // sequence's frames are skipped one by one below; without -o an animated scene's default
    // names are not the still's).
    let named_before = !args.outputs.is_empty() && args.frames.is_none();
    if named_before && skip(&named(first, &targets)?) {
        return skipped(&args);
    }
    check_paths(&named(first, &targets)?, stats_of(first)?.as_deref())?;
    let display = display_for(&targets, &png);
    let reuse = Reuse::default();
    let at = |f: Option<u32>| RenderArgs { frame: f.map(|f| FrameArg(Some(f))), ..args.clone() };
    let loaded = load_for(&at(first), display, aov, None, Some(&reuse)).map_err(|e| match args.frames {
        // The first of `--frames A..B` is loaded as `--frame A`: the message names the flag given.
        Some(_) => e.replacen("--frame:", "--frames:", 1),
        None => e,
    })?;
    let Some(frames) = super::frames::plan(&args, loaded.2.frames)? else {
        if skip(&targets) {
            return skipped(&args);
        }
        return render_one(&args, loaded, &targets, png, None);
    };
    // An animated scene's default output names the frame.
    let targets = match args.outputs.is_empty() {
        true => vec![(PathBuf::from(format!("{}_{{frame:04}}.png", stem(&args))), Format::Png)],
        false => targets,
    };
    let count = *frames.end() as u64 - *frames.start() as u64 + 1;
    let paths: Vec<&Path> = targets.iter().map(|(p, _)| p.as_path()).collect();
    super::frames::check_sequence(&paths, count)?;
    if let Some(s) = &args.stats_json {
        super::frames::check_sequence(&[s], count).map_err(|_| {
            format!("glint: --stats-json {}: name the frame in it, as the outputs do", s.display())
        })?;
    }
    let mut loaded = Some(loaded);
    for f in frames {
        let (frame_targets, a) = (named(Some(f), &targets)?, at(Some(f)));
        if skip(&frame_targets) {
            loaded = None;
            skipped(&a)?;
            continue;
        }
        check_paths(&frame_targets, stats_of(Some(f))?.as_deref())?;
        let scene = match loaded.take() {
            Some(l) => l,
            None => load_for(&a, display, aov, None, Some(&reuse))?,
        };
        let a = RenderArgs { stats_json: stats_of(Some(f))?, ..a };
        render_one(&a, scene, &frame_targets, png.clone(), Some(&reuse))?;
    }
    Ok(())
}

/// The scene file's stem, for default output names.
fn stem(args: &RenderArgs) -> String {
    match &args.scene {
        Some(p) => p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "glint".into()),
        None => Path::new(scene::DEFAULT_SCENE_NAME)
            .file_stem()
            .map_or("whitted".into(), |s| s.to_string_lossy().into()),
    }
}

fn skipped(args: &RenderArgs) -> Result<(), String> {
    if !args.quiet {
        eprintln!("glint: skipped: every output exists (--no-overwrite)");
    }
    Ok(())
}

/// One render of a loaded scene (for an animated scene, of `args.frame`) to `targets`; its BVH is
/// handed back to `reuse`, where given, for the next frame.
fn render_one(
    args: &RenderArgs,
    (scene, settings, report): Loaded,
    targets: &[(PathBuf, Format)],
    mut png: PngOptions,
    reuse: Option<&Reuse>,
) -> Result<(), String> {
    if args.alpha {
        png.alpha_background = Some(scene.background);
    }

    let t_render = Instant::now();
    let progress = Arc::new(Progress::default());
    // Ctrl-C or SIGTERM: no new tiles start, the ones in flight finish, and what is done is
    // written. Setting the handler fails only if one is set already; then signals act as usual.
    let cancel = progress.clone();
    let _ = ctrlc::set_handler(move || cancel.cancel.store(true, Ordering::Relaxed));
    let reporter = (!args.quiet).then(|| Reporter::start(progress.clone()));
    // The render's workers convert the PNG's rows too, while they are awake (`render::pool`).
    let pool = render::pool(settings.threads).map_err(|e| format!("glint: {e}"))?;
    let result = pool.install(|| render::render(&scene, &settings, Some(&progress)));
    let render_time = t_render.elapsed();
    if let Some(r) = reporter {
        r.finish();
    }
    // Interrupted: what was done is written, and the exit says so.
    let (interrupted, (film, counts)) = match result {
        Ok(done) => (false, done),
        Err(render::RenderError::Cancelled(done)) => (true, *done),
        Err(e) => return Err(format!("glint: {e}")),
    };

    let t_write = Instant::now();
    let mut staged = pool.install(|| output::stage(&film, targets, &png))?;
    let write_time = t_write.elapsed();

    // The stats only where they are shown: they read /proc/self/status and walk the scene.
    let stats = (args.stats_json.is_some() || !args.quiet).then(|| {
        Stats::new((&scene, &settings, &report), &counts, render_time, write_time, pool.current_num_threads())
    });
    if let (Some(path), Some(stats)) = (&args.stats_json, &stats) {
        // The statistics are an output too: written with the images, or none of them is.
        staged.add_bytes(path, stats.to_json().as_bytes())?;
    }
    staged.commit()?;
    if let Some(r) = reuse {
        r.keep(scene);
    }
    if counts.nonfinite_pixels > 0 {
        super::warn(&format!(
            "{} pixel(s) came out NaN or infinite and were written black",
            counts.nonfinite_pixels
        ));
    }
    if let (false, Some(stats)) = (args.quiet, &stats) {
        eprintln!("{}", stats.summary());
        for (p, _) in targets {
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
