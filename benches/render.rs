//! The benchmark suite: BVH build, traversal alone, whole renders and thread scaling, each with
//! its throughput (primitives or rays per second): per measurement the median of 10 runs after a
//! warm-up, with the fastest and slowest (`Timer`).
//!
//! Scenes: the default scene and the bunny (in the repository); the SPD standard scenes and the
//! largest mesh of `../shared/models` (skipped without `../shared`); a generated mesh of
//! 1,048,576 triangles. `cargo bench --bench render` runs everything; `-- traversal/` the
//! measurements whose name holds that text. Each scene also prints its build time, bytes per
//! primitive and the time per phase of its render once, on stderr.

use common::load as load_file;
use glint::render::render;
use glint::scene::Scene;
use std::time::Duration;

#[path = "common/mod.rs"]
mod common;
use common::{hits_in_packets, largest_shared_mesh, million, primary_rays, repo, shadow_rays};

/// The SPD standard scenes (`scenes/spd`).
const SPD: [&str; 7] = ["balls", "gears", "mount", "rings", "teapot", "tetra", "tree"];

struct Case {
    name: String,
    scene: Scene,
    settings: glint::scene::RenderSettings,
    /// How long reading and building took.
    times: glint::scene::LoadTimes,
    /// Whether the SPD procedure applies (512 × 512 corner rays, depth 5).
    spd: bool,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let (scene, settings, report) =
        glint::scene::load(glint::scene::Input::Default, &Default::default()).unwrap();
    let times = report.times;
    out.push(Case { name: "whitted".into(), scene, settings, times, spd: false });
    let (scene, settings, times) = load_file(&repo("scenes/bunny.toml")).unwrap();
    out.push(Case { name: "bunny".into(), scene, settings, times, spd: false });
    for s in SPD.iter().map(|s| format!("{s}_std")).chain(["teapot_12".to_string()]) {
        let p = repo(&format!("scenes/spd/{s}.nff"));
        match load_file(&p) {
            Ok((scene, settings, times)) => out.push(Case { name: s, scene, settings, times, spd: true }),
            Err(_) => eprintln!("skipped {s}: {} not found", p.display()),
        }
    }
    if let Some(p) = largest_shared_mesh() {
        if let Ok((scene, settings, times)) = load_file(&p) {
            let name = p.file_stem().map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
            out.push(Case { name, scene, settings, times, spd: false });
        }
    }
    let t = std::time::Instant::now();
    let scene = million();
    let times = glint::scene::LoadTimes { parse: Duration::ZERO, build: t.elapsed() };
    out.push(Case { name: "grid_1m".into(), scene, settings: Default::default(), times, spd: false });
    // Renders of the scenes that are not SPD files: 640 × 480, the scene's own sampling.
    for c in out.iter_mut().filter(|c| !c.spd) {
        c.settings.width = 640;
        c.settings.height = 480;
    }
    out
}

/// Times measurements one after another, those whose name holds the command line's filter.
struct Timer {
    filter: Option<String>,
}

/// Runs timed per measurement, after one untimed.
const RUNS: usize = 10;

impl Timer {
    /// `f` run [`RUNS`] times, its median, fastest and slowest, and `elements` a second at the
    /// median, printed as `group/name`.
    fn bench<R>(&self, group: &str, name: &str, elements: u64, mut f: impl FnMut() -> R) {
        let id = format!("{group}/{name}");
        if self.filter.as_deref().is_some_and(|w| !id.contains(w)) {
            return;
        }
        std::hint::black_box(f());
        let mut t: Vec<f64> = (0..RUNS)
            .map(|_| {
                let t0 = std::time::Instant::now();
                std::hint::black_box(f());
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        let med = t[RUNS / 2];
        println!(
            "{id:<48} median {:9.3} ms  ({:.3}-{:.3})  {:8.2} M/s",
            med * 1e3,
            t[0] * 1e3,
            t[RUNS - 1] * 1e3,
            elements as f64 / med / 1e6
        );
    }
}

fn main() {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let g = Timer { filter };
    let mut cases = cases();

    let one_core = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool");
    for case in &cases {
        let shapes = case.scene.shapes();
        let prims = case.scene.primitive_counts();
        let n = prims.0 + prims.1 + prims.2;
        eprintln!(
            "{}: {n} primitives, {} bytes per primitive (geometry, shading data, BVH: {} bytes)",
            case.name,
            case.scene.memory_bytes() / n.max(1),
            case.scene.memory_bytes()
        );
        // On one core, as the target asks (the build's per-primitive passes would use every core
        // of the global pool); the whole timing loop runs on the one-thread pool.
        one_core
            .install(|| g.bench("bvh_build", &case.name, n as u64, || glint::accel::Accel::build(&shapes)));
    }

    for case in &cases {
        let s = &case.scene;
        let primary = primary_rays(s, 1024, 1024);
        let shadow = shadow_rays(s, &primary);
        let (np, ns) = (primary.len() as u64, shadow.len() as u64);
        let name = |what: &str| format!("{what}/{}", case.name);
        g.bench("traversal", &name("primary_closest"), np, || {
            primary.iter().filter(|r| s.accel.closest_hit(r).is_some()).count()
        });
        g.bench("traversal", &name("primary_closest_packets"), np, || hits_in_packets(s, &primary));
        g.bench("traversal", &name("primary_occluded"), np, || {
            primary.iter().filter(|r| s.accel.occluded(r)).count()
        });
        if shadow.is_empty() {
            continue;
        }
        g.bench("traversal", &name("shadow_closest"), ns, || {
            shadow.iter().filter(|r| s.accel.closest_hit(r).is_some()).count()
        });
        g.bench("traversal", &name("shadow_occluded"), ns, || {
            shadow.iter().filter(|r| s.accel.occluded(r)).count()
        });
    }

    // Framework cost: a render with one light and no secondary rays against the bare traversal
    // of the same rays (each eye ray's closest hit, one shadow ray per hit), on one thread.
    for case in cases.iter_mut().filter(|c| c.scene.lights.len() == 1 || c.name == "bunny") {
        // The case's own scene, one eye ray per pixel centre, one light, no secondary rays; its
        // settings are put back for the render group below.
        let saved = case.scene.lights.clone();
        case.scene.lights.truncate(1);
        let direct = glint::scene::RenderSettings {
            sampling: glint::scene::Sampling::Centre,
            samples: 1,
            width: 512,
            height: 512,
            max_depth: 0,
            threads: Some(1),
            ..case.settings
        };
        let s = &case.scene;
        let primary = primary_rays(s, direct.width, direct.height);
        let shadow = shadow_rays(s, &primary);
        let rays = (primary.len() + shadow.len()) as u64;
        let name = |what: &str| format!("{what}/{}", case.name);
        g.bench("framework", &name("render_direct"), rays, || render(s, &direct, None).unwrap());
        g.bench("framework", &name("traversal_same_rays"), rays, || {
            let hits = primary.iter().filter(|r| s.accel.closest_hit(r).is_some()).count();
            hits + shadow.iter().filter(|r| s.accel.occluded(r)).count()
        });
        // The eye rays as the render traces them, eight at a time.
        g.bench("framework", &name("traversal_packets_same_rays"), rays, || {
            hits_in_packets(s, &primary) + shadow.iter().filter(|r| s.accel.occluded(r)).count()
        });
        case.scene.lights = saved;
    }

    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    for case in &cases {
        let (s, settings) = (&case.scene, &case.settings);
        let t = std::time::Instant::now();
        let (_, counts) = render(s, settings, None).unwrap();
        eprintln!(
            "{}: load {:.3} s + build {:.3} s; render {}x{} ({:?}): {} rays in {:.3} s on {all} threads",
            case.name,
            case.times.parse.as_secs_f64(),
            case.times.build.as_secs_f64(),
            settings.width,
            settings.height,
            settings.sampling,
            counts.total(),
            t.elapsed().as_secs_f64()
        );
        let mut threads = vec![1usize];
        if all > 1 {
            threads.push(all);
        }
        for n in threads {
            let settings = glint::scene::RenderSettings { threads: Some(n), ..*settings };
            g.bench("render", &format!("{}_threads/{n}", case.name), counts.total(), || {
                render(s, &settings, None).unwrap()
            });
        }
    }
}
