//! `glint check SCENE`: parse, validate and build without rendering; print what the scene holds.

use super::args::CheckArgs;
use super::load::load;
use glint::light::Light;
use glint::scene::{self, LoadOptions};

/// `n` and the noun, singular for one: "1 sphere", "2 spheres".
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

pub fn run(args: CheckArgs) -> Result<(), String> {
    let opts = LoadOptions {
        restrict_paths: args.restrict_paths,
        gltf: args.gltf.options(),
        frame: args.frame,
        ..Default::default()
    };
    let (scene, report) = load(&args.scene, &opts)?;
    let name = args.scene.as_ref().map_or(scene::DEFAULT_SCENE_NAME.to_string(), |p| p.display().to_string());
    let (spheres, triangles, cones) = scene.primitive_counts();
    let img = &scene.image;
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
    let kinds = |f: fn(&Light) -> bool| scene.lights.iter().filter(|l| f(l)).count();
    println!(
        "  lights: {} ({} point, {} directional, {} spot, {} area)",
        scene.lights.len(),
        kinds(|l| matches!(l, Light::Point { .. })),
        kinds(|l| matches!(l, Light::Directional { .. })),
        kinds(|l| matches!(l, Light::Spot { .. })),
        kinds(|l| matches!(l, Light::Area(_)))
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
        println!("  animation: {n} frame(s)");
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
