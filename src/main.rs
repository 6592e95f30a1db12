//! The `glint` command: arguments to library calls, errors to stderr, exit codes. Nothing else.

// Input must never panic the renderer: no unwrap/expect outside tests (issue 7).
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

use clap::{Args, Parser, Subcommand};
use glint::{output, render, scene};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "glint", version, about = "A fast Whitted-style ray tracer")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (without SCENE: the built-in recreation of Whitted's 1980 picture).
    Render(Box<RenderArgs>),
    /// Parse, validate and build a scene without rendering; print what it holds and its warnings.
    Check(CheckArgs),
    /// Assemble region EXRs (from --crop or --tile) into the full image.
    Merge(MergeArgs),
}

#[derive(Args)]
struct MergeArgs {
    /// The region EXRs.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// The full EXR to write.
    #[arg(short = 'o', long = "output", value_name = "FULL.exr")]
    output: PathBuf,
}

#[derive(Args)]
struct CheckArgs {
    /// A .toml, .nff or .obj scene (without SCENE: the built-in default scene).
    scene: Option<PathBuf>,
    /// Refuse files the scene references outside its own folder (absolute paths, `..`, links).
    #[arg(long)]
    restrict_paths: bool,
}

#[derive(Args)]
struct RenderArgs {
    /// A .toml glint scene, an .nff file or a bare .obj mesh.
    scene: Option<PathBuf>,
    /// Output file, .exr (linear HDR) or .png (sRGB); may repeat. Default: <scene stem>.png here.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    outputs: Vec<PathBuf>,
    /// Image width in pixels (overrides [image] width).
    #[arg(long, value_name = "W")]
    width: Option<u32>,
    /// Image height in pixels (overrides [image] height).
    #[arg(long, value_name = "H")]
    height: Option<u32>,
    /// Rays per pixel (overrides [image] samples).
    #[arg(long, value_name = "N")]
    samples: Option<u32>,
    /// Recursion limit for secondary rays (overrides [image] max_depth).
    #[arg(long, value_name = "D")]
    max_depth: Option<u32>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u32).range(1..=4096))]
    threads: Option<u32>,
    /// Extra EXR layers, comma separated: ambient, diffuse, specular, reflected, refracted,
    /// background, lights (light<k> for each light), Z, N, albedo, shadow, or all.
    #[arg(long, value_name = "LIST")]
    aov: Option<String>,
    /// PNG output shows this layer instead of the beauty (e.g. diffuse).
    #[arg(long, value_name = "NAME")]
    layer: Option<String>,
    /// PNG output only: scale values by 2^EV before tone mapping.
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// PNG output only: clamp, reinhard or aces.
    #[arg(long, value_name = "MAP", default_value = "clamp")]
    tonemap: String,
    /// PNG output with straight (un-premultiplied) alpha: the primary rays' coverage.
    #[arg(long)]
    alpha: bool,
    /// Write ray counts, times per phase and scene figures as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    stats_json: Option<PathBuf>,
    /// Render only the window X0,X1,Y0,Y1 (pixels, half-open, 0-based) of the image.
    #[arg(long, value_name = "X0,X1,Y0,Y1", conflicts_with = "tile")]
    crop: Option<String>,
    /// Render tile I of N: the image cut into N bands of whole rows, I from 0. I may be `auto`,
    /// read from $SLURM_ARRAY_TASK_ID or $JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "I/N")]
    tile: Option<String>,
    /// Override a value of the scene, VALUE in TOML syntax: --set material.red.kd=[1,0,0],
    /// --set image.width=1920, --set point_light.0.intensity=[2,2,2]. Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    sets: Vec<String>,
    /// For a bare .obj scene: the MTL to use instead of the file's own mtllib.
    #[arg(long, value_name = "FILE")]
    mtl: Option<PathBuf>,
    /// Refuse files the scene references outside its own folder (absolute paths, `..` escapes,
    /// symbolic links): for render services that take scenes from others.
    #[arg(long)]
    restrict_paths: bool,
    /// Skip the render when every output file exists already (for restarted batch jobs).
    #[arg(long)]
    no_overwrite: bool,
    /// Print nothing but errors and warnings.
    #[arg(long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(*args),
        Command::Check(args) => run_check(args),
        Command::Merge(args) => run_merge(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}

fn load(
    path: &Option<PathBuf>,
    opts: &scene::LoadOptions,
) -> Result<(scene::Scene, scene::LoadTimes), String> {
    match path {
        Some(p) => scene::load(p, opts),
        None if opts.mtl.is_some() => {
            Err(scene::SceneError::whole("--mtl", "applies to a bare .obj scene only"))
        }
        None if opts.sets.is_empty() => {
            scene::load_toml_str(scene::DEFAULT_SCENE, scene::DEFAULT_SCENE_NAME, Path::new("."))
        }
        None => scene::apply_overrides(
            scene::DEFAULT_SCENE,
            scene::DEFAULT_SCENE_NAME,
            Path::new("."),
            &opts.sets,
            &scene::Files::default(),
        ),
    }
    .map_err(|e| e.to_string())
}

fn run_merge(args: MergeArgs) -> Result<(), String> {
    if output::Format::from_path(&args.output)? != output::Format::Exr {
        return Err(format!("{}: merge writes EXR only", args.output.display()));
    }
    let r = output::merge_exr(&args.parts, &args.output)?;
    eprintln!(
        "glint: merged {} part(s) into {} ({}x{})",
        args.parts.len(),
        args.output.display(),
        r.width,
        r.height
    );
    if r.overlapping > 0 {
        eprintln!("warning: {} pixel(s) covered by more than one part (the later part kept)", r.overlapping);
    }
    if r.uncovered > 0 {
        return Err(format!("glint: {} pixel(s) covered by no part (written with alpha 0)", r.uncovered));
    }
    Ok(())
}

fn run_check(args: CheckArgs) -> Result<(), String> {
    let opts = scene::LoadOptions { restrict_paths: args.restrict_paths, ..Default::default() };
    let (scene, times) = load(&args.scene, &opts)?;
    let name = args.scene.as_ref().map_or(scene::DEFAULT_SCENE_NAME.to_string(), |p| p.display().to_string());
    let (spheres, triangles, cones) = scene.primitive_counts();
    let img = &scene.image;
    println!("{name}: ok");
    println!(
        "  image: {}x{}, {} sample(s), {:?} sampling, max_depth {}",
        img.width, img.height, img.samples, img.sampling, img.max_depth
    );
    println!("  primitives: {spheres} spheres, {triangles} triangles, {cones} cones and cylinders");
    let kinds = |f: fn(&glint::light::Light) -> bool| scene.lights.iter().filter(|l| f(l)).count();
    println!(
        "  lights: {} ({} point, {} directional, {} spot)",
        scene.lights.len(),
        kinds(|l| matches!(l, glint::light::Light::Point { .. })),
        kinds(|l| matches!(l, glint::light::Light::Directional { .. })),
        kinds(|l| matches!(l, glint::light::Light::Spot { .. }))
    );
    println!("  materials: {}", scene.materials.len());
    match glint::accel::bounds(&scene.shapes()) {
        Some((lo, hi)) => {
            println!("  bounds: [{}, {}, {}] to [{}, {}, {}]", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z)
        }
        None => println!("  bounds: empty scene"),
    }
    println!("  BVH nodes: {}", scene.accel.node_count());
    println!("  parse {:.3} s, build {:.3} s", times.parse.as_secs_f64(), times.build.as_secs_f64());
    for w in &scene.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}

/// `I/N`, with `I` a number or `auto` (from the batch scheduler's array index).
fn parse_tile(t: &str, width: u32, height: u32) -> Result<scene::Window, String> {
    let (i, n) = t.split_once('/').ok_or_else(|| format!("expected I/N, not \"{t}\""))?;
    let i = if i == "auto" {
        ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
            .iter()
            .find_map(|v| std::env::var(v).ok())
            .ok_or("I is auto but neither $SLURM_ARRAY_TASK_ID nor $JOB_COMPLETION_INDEX is set")?
    } else {
        i.to_string()
    };
    let i: u32 = i.trim().parse().map_err(|_| format!("tile index \"{i}\" is not a whole number"))?;
    let n: u32 = n.trim().parse().map_err(|_| format!("tile count \"{n}\" is not a whole number"))?;
    scene::Window::band(i, n, width, height)
}

fn run_render(args: RenderArgs) -> Result<(), String> {
    // Output names are checked before any work, so that a typo costs nothing.
    let stem = match &args.scene {
        Some(p) => p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "glint".into()),
        None => Path::new(scene::DEFAULT_SCENE_NAME)
            .file_stem()
            .map_or("whitted".into(), |s| s.to_string_lossy().into()),
    };
    let outputs = if args.outputs.is_empty() {
        vec![PathBuf::from(format!("{stem}.png"))]
    } else {
        args.outputs.clone()
    };
    let formats = outputs.iter().map(|p| output::Format::from_path(p)).collect::<Result<Vec<_>, _>>()?;
    let tonemap = output::Tonemap::parse(&args.tonemap).map_err(|e| format!("glint: --tonemap: {e}"))?;
    if !args.exposure.is_finite() {
        return Err(format!("glint: --exposure must be a finite number, not {}", args.exposure));
    }
    let mut aov = match &args.aov {
        Some(list) => glint::aov::AovSet::parse_list(list).map_err(|e| format!("glint: --aov: {e}"))?,
        None => glint::aov::AovSet::default(),
    };
    if let Some(name) = &args.layer {
        // The layer a PNG shows is rendered even when --aov does not name it.
        aov.add_name(name).map_err(|e| format!("glint: --layer: {e}"))?;
    }
    let mut png = output::PngOptions {
        exposure: args.exposure,
        tonemap,
        layer: args.layer.clone(),
        ..Default::default()
    };

    if args.no_overwrite && outputs.iter().all(|p| p.exists()) {
        if !args.quiet {
            eprintln!("glint: skipped: every output exists (--no-overwrite)");
        }
        return Ok(());
    }
    let opts = scene::LoadOptions {
        sets: args.sets.clone(),
        mtl: args.mtl.clone(),
        restrict_paths: args.restrict_paths,
    };
    if let Some(t) = args.threads {
        // Parsing and the BVH build keep to --threads too (the render and the PNG conversion
        // run in a pool of that size of their own, started below).
        render::use_threads(t as usize).map_err(|e| format!("glint: {e}"))?;
    }
    let (mut scene, times) = load(&args.scene, &opts)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }

    let img = &mut scene.image;
    img.width = args.width.unwrap_or(img.width);
    img.height = args.height.unwrap_or(img.height);
    // A bare OBJ's automatic camera frames the model for the image's shape: again for a new one.
    let bare_obj = args.scene.as_deref().is_some_and(|p| scene::Format::of(p) == scene::Format::Obj);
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
        img.sampling = scene::Sampling::for_samples(n);
    }
    img.max_depth = args.max_depth.unwrap_or(img.max_depth);
    if let Some(w) = img.cap_depth() {
        eprintln!("warning: {w}");
    }
    img.validate().map_err(|(_, msg)| format!("glint: invalid options: {msg}"))?;
    if let Some(c) = &args.crop {
        img.crop =
            Some(scene::Window::parse(c, img.width, img.height).map_err(|e| format!("glint: --crop: {e}"))?);
    }
    if let Some(t) = &args.tile {
        img.crop = Some(parse_tile(t, img.width, img.height).map_err(|e| format!("glint: --tile: {e}"))?);
    }

    if args.alpha {
        png.alpha_background = Some(scene.image.background);
    }
    let t_render = Instant::now();
    let progress = Arc::new(render::Progress::default());
    // Ctrl-C or SIGTERM: no new tiles start, the ones in flight finish, and what is done is
    // written. Setting the handler fails only if one is set already; then signals act as usual.
    let cancel = progress.clone();
    let _ = ctrlc::set_handler(move || cancel.cancel.store(true, Ordering::Relaxed));
    let reporter = (!args.quiet).then(|| glint::progress::Reporter::start(progress.clone()));
    let opts =
        render::RenderOptions { threads: args.threads.map(|t| t as usize), progress: Some(progress.clone()) };
    // The render's workers convert the PNG's rows too, while they are awake (`render::pool`).
    let pool = render::pool(opts.threads).map_err(|e| format!("glint: {e}"))?;
    let result = pool.install(|| render::render(&scene, &opts));
    let render_time = t_render.elapsed();
    if let Some(r) = reporter {
        r.finish();
    }
    let (film, counts) = result?;
    let interrupted = progress.cancel.load(Ordering::Relaxed);

    let t_write = Instant::now();
    let targets: Vec<_> = outputs.iter().cloned().zip(formats).collect();
    pool.install(|| output::write_all(&film, &targets, &png))?;
    let write_time = t_write.elapsed();

    // The stats only where they are shown: they read /proc/self/status and walk the scene.
    let stats = (args.stats_json.is_some() || !args.quiet).then(|| {
        glint::stats::Stats::new(&scene, &counts, &times, render_time, write_time, pool.current_num_threads())
    });
    if let (Some(path), Some(stats)) = (&args.stats_json, &stats) {
        output::write_bytes(path, stats.to_json().as_bytes())?;
    }
    if counts.nonfinite_pixels > 0 {
        eprintln!(
            "warning: {} pixel(s) came out NaN or infinite and were written black",
            counts.nonfinite_pixels
        );
    }
    if let (false, Some(stats)) = (args.quiet, &stats) {
        eprintln!("{}", stats.summary());
        for p in &outputs {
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
