//! The command line as clap reads it.

use clap::{Args, Parser, Subcommand};
use glint::aov::AovSet;
use glint::color::Tonemap;
use glint::scene::Sampling;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "glint", version = env!("GLINT_VERSION"), about = "A fast Whitted-style ray tracer")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene (without SCENE: the built-in recreation of Whitted's 1980 picture).
    Render(Box<RenderArgs>),
    /// Parse, validate and build a scene without rendering; print what it holds and its warnings.
    Check(Box<CheckArgs>),
    /// Assemble region EXRs (from --crop or --tile) into the full image.
    Merge(MergeArgs),
    /// Trace one pixel as `glint render` with the same options would, and print why it has its
    /// colour: every sample's ray tree, each term of the model at every hit, light by light.
    Explain(Box<ExplainArgs>),
    /// Serve a local web page that renders the scene, re-renders as its files or the page's
    /// overrides change, shows any layer and explains a clicked pixel.
    Serve(Box<ServeArgs>),
    /// Benchmark Whitted ray tracing on the SPD's seven standard scenes (built in) under the SPD
    /// procedure: rays, phases and rays per second, against the SPD's published ray counts.
    Bench(BenchArgs),
}

/// The scenes `glint bench` knows, in its order.
pub const BENCH_SCENES: [&str; 7] =
    ["balls_std", "gears_std", "mount_std", "rings_std", "teapot_12", "tetra_std", "tree_std"];

/// A scene of `glint bench` by its file's stem (`teapot_12`) or its short name (`teapot`, as the
/// tables say): the stem.
fn bench_scene(s: &str) -> Result<String, String> {
    let s = s.trim();
    BENCH_SCENES
        .iter()
        .find(|b| **b == s || b.split('_').next() == Some(s))
        .map(|b| b.to_string())
        .ok_or_else(|| {
            let short: Vec<&str> = BENCH_SCENES.iter().filter_map(|b| b.split('_').next()).collect();
            format!("unknown scene \"{}\" (the scenes: {})", glint::names::quote(s), short.join(", "))
        })
}

#[derive(Args)]
pub struct BenchArgs {
    /// The scenes to run, comma-separated, by short name (balls, gears, mount, rings, teapot,
    /// tetra, tree) or file stem (teapot_12) [default: all seven].
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = bench_scene)]
    pub scenes: Vec<String>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub threads: Option<u32>,
    /// Runs of each scene; the figures are their medians.
    #[arg(long, value_name = "R", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    /// Also write the figures as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also draw them as an SVG chart.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Also time POV-Ray and Tachyon, where they are on the PATH, as whole processes in turn with
    /// glint's.
    #[arg(long)]
    pub peers: bool,
    /// Print nothing but errors and warnings.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct ServeArgs {
    /// The port to listen on (0: any free one; the address is printed).
    #[arg(long, value_name = "P", default_value_t = 8000)]
    pub port: u16,
    /// The address to listen on; anything but loopback lets other machines in.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    #[command(flatten)]
    pub render: RenderArgs,
}

#[derive(Args)]
pub struct ExplainArgs {
    /// The pixel, X,Y (0-based, x to the right, y down).
    #[arg(long, value_name = "X,Y", value_parser = pixel)]
    pub pixel: [u32; 2],
    /// Print the explanation as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub render: RenderArgs,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The region EXRs.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The full EXR to write.
    #[arg(short = 'o', long = "output", value_name = "FULL.exr")]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Every option of glint render, so that what is checked is what would be rendered; an
    /// animated scene has every frame checked (or those of --frame, --frames).
    #[command(flatten)]
    pub render: RenderArgs,
}

/// Which of a glTF file's scenes and cameras (render, explain, serve and check alike).
#[derive(Args, Clone)]
pub struct GltfArgs {
    /// For a glTF scene: which of its scenes (from 0) instead of its default one.
    #[arg(long, value_name = "N")]
    pub scene_index: Option<usize>,
    /// For a glTF scene: the camera (its node's or its own name) instead of the first.
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
}

impl GltfArgs {
    pub fn options(&self) -> glint::scene::formats::gltf::GltfOptions {
        glint::scene::formats::gltf::GltfOptions { scene: self.scene_index, camera: self.camera.clone() }
    }
}

#[derive(Args, Clone)]
pub struct RenderArgs {
    /// A .toml glint scene, an .nff file, a glTF scene (.gltf, .glb) or a bare .obj or .ply mesh.
    pub scene: Option<PathBuf>,
    /// Output file, .exr (linear HDR) or .png (sRGB); may repeat. Default: <scene stem>.png here.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub outputs: Vec<PathBuf>,
    /// Image width in pixels (overrides [image] width).
    #[arg(long, value_name = "W")]
    pub width: Option<u32>,
    /// Image height in pixels (overrides [image] height).
    #[arg(long, value_name = "H")]
    pub height: Option<u32>,
    /// Rays per pixel (overrides [image] samples).
    #[arg(long, value_name = "N")]
    pub samples: Option<u32>,
    /// Where eye rays go: centre, corners, stratified or adaptive (overrides [image] sampling).
    #[arg(long, value_name = "MODE", value_parser = Sampling::parse)]
    pub sampling: Option<Sampling>,
    /// Adaptive sampling: split a square where its corners' display values differ by more than
    /// T in a channel, T in (0, 1] (overrides [image] threshold).
    #[arg(long, value_name = "T", value_parser = threshold)]
    pub threshold: Option<f32>,
    /// Adaptive sampling: the most splits of a pixel, 0 to 8 (overrides [image] adaptive_depth).
    #[arg(long, value_name = "D", value_parser = clap::value_parser!(u32).range(0..=glint::limits::MAX_ADAPTIVE_DEPTH as i64))]
    pub adaptive_depth: Option<u32>,
    /// Recursion limit for secondary rays (overrides [image] max_depth).
    #[arg(long, value_name = "D")]
    pub max_depth: Option<u32>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub threads: Option<u32>,
    /// Extra EXR layers, comma separated: ambient, diffuse, specular, reflected, refracted,
    /// background, lights (light<k> for each light), Z, N, albedo, shadow, samples, or all.
    #[arg(long, value_name = "LIST", value_parser = AovSet::parse_list)]
    pub aov: Option<AovSet>,
    /// PNG output shows this layer instead of the beauty (e.g. diffuse); EXR outputs get it as a
    /// layer too.
    #[arg(long, value_name = "NAME", value_parser = layer_name)]
    pub layer: Option<String>,
    /// PNG output only: scale values by 2^EV before tone mapping.
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite)]
    pub exposure: f32,
    /// PNG output only: clamp, reinhard or aces.
    #[arg(long, value_name = "MAP", default_value = "clamp", value_parser = Tonemap::parse)]
    pub tonemap: Tonemap,
    /// PNG output with straight (un-premultiplied) alpha: the primary rays' coverage.
    #[arg(long)]
    pub alpha: bool,
    /// Write ray counts, times per phase and scene figures as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Render only the window X0,X1,Y0,Y1 (pixels, half-open, 0-based) of the image.
    #[arg(long, value_name = "X0,X1,Y0,Y1", conflicts_with = "tile", value_parser = crop)]
    pub crop: Option<[u32; 4]>,
    /// Render tile I of N: the image cut into N bands of whole rows, I from 0. I may be `auto`,
    /// read from $SLURM_ARRAY_TASK_ID or $JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "I/N", value_parser = tile)]
    pub tile: Option<Tile>,
    /// Override a value of the scene, VALUE in TOML syntax: --set material.red.kd=[1,0,0],
    /// --set image.width=1920, --set point_light.0.intensity=[2,2,2]. Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// For a bare .obj scene: the MTL to use instead of the file's own mtllib.
    #[arg(long, value_name = "FILE")]
    pub mtl: Option<PathBuf>,
    #[command(flatten)]
    pub gltf: GltfArgs,
    /// For an animated scene: render frame K alone (from 0). K may be `auto`, read from
    /// $SLURM_ARRAY_TASK_ID or $JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "K", value_parser = frame, conflicts_with = "frames")]
    pub frame: Option<FrameArg>,
    /// For an animated scene: render frames A to B inclusive (default: every frame). Outputs
    /// name the frame with {frame} or {frame:04}.
    #[arg(long, value_name = "A..B", value_parser = frames)]
    pub frames: Option<[u32; 2]>,
    /// Refuse files the scene references outside its own folder (absolute paths, `..` escapes,
    /// symbolic links): for render services that take scenes from others.
    #[arg(long)]
    pub restrict_paths: bool,
    /// Skip the render when every output file exists already (for restarted batch jobs).
    #[arg(long)]
    pub no_overwrite: bool,
    /// Print nothing but errors and warnings.
    #[arg(long)]
    pub quiet: bool,
}

/// `--frame K`: frame `K`, or `None` for `auto` (the batch scheduler's array index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameArg(pub Option<u32>);

fn frame(s: &str) -> Result<FrameArg, String> {
    match s.trim() {
        "auto" => Ok(FrameArg(None)),
        k => k
            .parse()
            .map(|k| FrameArg(Some(k)))
            .map_err(|_| format!("expected a frame number or auto, not \"{}\"", glint::names::quote(s))),
    }
}

fn frames(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("expected A..B (two frame numbers, A <= B), not \"{}\"", glint::names::quote(s));
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let (a, b): (u32, u32) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if a > b {
        return Err(bad());
    }
    Ok([a, b])
}

/// `--tile I/N`: tile `index` of `count` (`None`: `auto`, from the batch scheduler's index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub index: Option<u32>,
    pub count: u32,
}

fn finite(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("must be a finite number, not {v}")),
        Err(_) => Err(format!("\"{}\" is not a number", glint::names::quote(s))),
    }
}

fn threshold(s: &str) -> Result<f32, String> {
    match finite(s)? {
        t if t > 0.0 && t <= 1.0 => Ok(t),
        t => Err(format!("must be in (0, 1], not {t}")),
    }
}

fn layer_name(s: &str) -> Result<String, String> {
    AovSet::default().add_name(s)?;
    Ok(s.trim().to_string())
}

fn pixel(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("expected X,Y (two whole numbers), not \"{}\"", glint::names::quote(s));
    let v: Vec<u32> =
        s.split(',').map(|t| t.trim().parse::<u32>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    match v[..] {
        [x, y] => Ok([x, y]),
        _ => Err(bad()),
    }
}

fn crop(s: &str) -> Result<[u32; 4], String> {
    let v: Vec<u32> =
        s.split(',').map(|t| t.trim().parse::<u32>()).collect::<Result<_, _>>().map_err(|_| {
            format!("expected X0,X1,Y0,Y1 (four whole numbers), not \"{}\"", glint::names::quote(s))
        })?;
    let [x0, x1, y0, y1] = v[..] else {
        return Err(format!("expected X0,X1,Y0,Y1 (four whole numbers), not \"{}\"", glint::names::quote(s)));
    };
    if x0 >= x1 || y0 >= y1 {
        return Err(format!("the window {x0},{x1},{y0},{y1} is empty (X0 < X1 and Y0 < Y1, half-open)"));
    }
    Ok([x0, x1, y0, y1])
}

fn tile(s: &str) -> Result<Tile, String> {
    let (i, n) =
        s.split_once('/').ok_or_else(|| format!("expected I/N, not \"{}\"", glint::names::quote(s)))?;
    let count: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("tile count \"{}\" is not a whole number", glint::names::quote(n)))?;
    if count == 0 {
        return Err("the tile count must be at least 1".into());
    }
    let index = match i.trim() {
        "auto" => None,
        i => Some(i.parse::<u32>().map_err(|_| {
            format!("tile index \"{}\" is not a whole number or auto", glint::names::quote(i))
        })?),
    };
    if let Some(i) = index.filter(|&i| i >= count) {
        return Err(format!("tile {i} of {count}: the index runs from 0 to {}", count - 1));
    }
    Ok(Tile { index, count })
}
