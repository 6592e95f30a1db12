//! `glint check SCENE`: parse, validate and build without rendering; print what the scene holds.

use super::args::{CheckArgs, FrameArg, RenderArgs};
use super::render::{display_for, load_quietly, outputs};
use glint::light::Light;
use glint::scene::{self, Reuse};

/// `n` and the noun, singular for one: "1 sphere", "2 spheres".
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The most groups of failing frames reported: past them the check stops.
const MAX_FAILURES: usize = 10;

/// Frames that fail alike, one after another: the first frame, the last, and the first's error
/// with its frame's number standing for them all.
struct Failure {
    first: u32,
    last: u32,
    error: String,
}

impl Failure {
    /// The error with the frame written as `#`, to tell whether two frames fail alike.
    fn shape(error: &str, f: u32) -> String {
        error.replace(&format!("frame {f}: "), "frame #: ")
    }

    fn describe(&self) -> String {
        match self.first == self.last {
            true => self.error.clone(),
            false => self.error.replace(
                &format!("frame {}: ", self.first),
                &format!("frames {} to {}: ", self.first, self.last),
            ),
        }
    }
}

pub fn run(args: CheckArgs) -> Result<(), String> {
    let args = args.render;
    let out = outputs(&args)?;
    let display = display_for(&out.targets, &out.png);
    let first = super::frames::first_frame(&args)?;
    let at = |f: Option<u32>| RenderArgs { frame: f.map(|f| FrameArg(Some(f))), ..args.clone() };
    let reuse = Reuse::default();
    let (scene, img, report) = load_quietly(&at(first), display, out.aov, None, Some(&reuse))?;
    // The other frames of an animated scene: each loaded as it would be rendered, every frame's
    // keyed values checked.
    let mut failures: Vec<Failure> = Vec::new();
    let mut checked = 1u64;
    if let Some(frames) = super::frames::plan(&args, report.frames)? {
        for f in frames.filter(|&f| f != first.unwrap_or(0)) {
            checked += 1;
            let Err(error) = load_quietly(&at(Some(f)), display, out.aov, None, Some(&reuse)) else {
                continue;
            };
            let kinds = failures.len();
            match failures.last_mut() {
                Some(g)
                    if g.last + 1 == f && Failure::shape(&g.error, g.first) == Failure::shape(&error, f) =>
                {
                    g.last = f
                }
                _ if kinds == MAX_FAILURES => {
                    let more = format!("glint: stopped at frame {f}, after {MAX_FAILURES} kinds of failure");
                    failures.push(Failure { first: f, last: f, error: more });
                    break;
                }
                _ => failures.push(Failure { first: f, last: f, error }),
            }
        }
    }
    if !failures.is_empty() {
        return Err(failures.iter().map(Failure::describe).collect::<Vec<_>>().join("\n"));
    }
    let name = args.scene.as_ref().map_or(scene::DEFAULT_SCENE_NAME.to_string(), |p| p.display().to_string());
    let (spheres, triangles, cones) = scene.primitive_counts();
    println!("{name}: ok");
    println!(
        "  image: {}x{}, {}, {} sampling{}, max_depth {}",
        img.width,
        img.height,
        count(img.samples as usize, "sample", "samples"),
        img.sampling.name(),
        match img.sampling {
            scene::Sampling::Adaptive =>
                format!(" (threshold {}, depth {})", img.adaptive.threshold, img.adaptive.depth),
            _ => String::new(),
        },
        img.max_depth
    );
    println!(
        "  primitives: {}, {}, {}",
        count(spheres, "sphere", "spheres"),
        count(triangles, "triangle", "triangles"),
        count(cones, "cone or cylinder", "cones and cylinders")
    );
    if !scene.instances.is_empty() {
        println!(
            "  instances: {} of {}",
            count(scene.instances.len(), "instance", "instances"),
            count(scene.meshes.len(), "mesh", "meshes")
        );
    }
    // A match, not a test per kind: a new kind of light must be counted here to compile.
    let mut kinds = [0usize; 4];
    for l in &scene.lights {
        kinds[match l {
            Light::Point { .. } => 0,
            Light::Directional { .. } => 1,
            Light::Spot { .. } => 2,
            Light::Area(_) => 3,
        }] += 1;
    }
    println!(
        "  lights: {} ({} point, {} directional, {} spot, {} area)",
        scene.lights.len(),
        kinds[0],
        kinds[1],
        kinds[2],
        kinds[3]
    );
    println!("  materials: {}", scene.materials.len());
    match scene.bounds() {
        Some((lo, hi)) => {
            println!("  bounds: [{}, {}, {}] to [{}, {}, {}]", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z)
        }
        None => println!("  bounds: empty scene"),
    }
    println!("  BVH nodes: {}", scene.accel.node_count());
    if let Some(n) = report.frames {
        println!("  animation: {n} frame(s), {} checked", count(checked as usize, "frame", "frames"));
    }
    for line in &report.summary {
        println!("  {line}");
    }
    let t = report.times;
    println!("  parse {:.3} s, build {:.3} s", t.parse.as_secs_f64(), t.build.as_secs_f64());
    for w in &report.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
