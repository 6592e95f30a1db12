//! Criterion benches: BVH build, closest-hit and occlusion traversal, whole renders.
//! Run with `cargo bench`; throughput is reported in rays (or primitives) per second.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glint::geometry::Ray;
use glint::render::{render, RenderOptions};
use glint::scene::{load_file, load_toml_str, Scene};
use std::path::Path;

fn scenes_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"))
}

/// The primary rays of a `w × h` pinhole view of the scene, through the pixel centres.
fn primary_rays(scene: &Scene, w: u32, h: u32) -> Vec<Ray> {
    let raster = scene.camera.raster(w, h, false);
    let mut rays = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            rays.push(scene.camera.primary_ray(&raster, x as f32 + 0.5, y as f32 + 0.5));
        }
    }
    rays
}

fn bvh(c: &mut Criterion) {
    let (bunny, _) = load_file(&scenes_dir().join("bunny.toml")).expect("scenes/bunny.toml");
    let mut g = c.benchmark_group("bvh_build");
    g.sample_size(10);
    g.throughput(Throughput::Elements(bunny.shapes.len() as u64));
    g.bench_function("bunny", |b| b.iter(|| glint::accel::Accel::build(&bunny.shapes)));
    g.finish();

    let rays = primary_rays(&bunny, 512, 512);
    let mut g = c.benchmark_group("traversal");
    g.sample_size(10);
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function(BenchmarkId::new("closest_hit", "bunny_512"), |b| {
        b.iter(|| rays.iter().filter(|r| bunny.accel.closest_hit(r).is_some()).count())
    });
    g.bench_function(BenchmarkId::new("occluded", "bunny_512"), |b| {
        b.iter(|| rays.iter().filter(|r| bunny.accel.occluded(r)).count())
    });
    g.finish();
}

fn renders(c: &mut Criterion) {
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    let (mut whitted, _) =
        load_toml_str(glint::scene::DEFAULT_SCENE, "whitted.toml", Path::new(".")).expect("default scene");
    whitted.image.width = 640;
    whitted.image.height = 480;
    let (_, counts) = render(&whitted, &RenderOptions::default()).unwrap();
    g.throughput(Throughput::Elements(counts.total()));
    for threads in [1usize, 2] {
        g.bench_function(BenchmarkId::new("whitted_640x480_threads", threads), |b| {
            b.iter(|| {
                render(&whitted, &RenderOptions { threads: Some(threads), ..Default::default() }).unwrap()
            })
        });
    }
    let (bunny, _) = load_file(&scenes_dir().join("bunny.toml")).unwrap();
    let (_, counts) = render(&bunny, &RenderOptions::default()).unwrap();
    g.throughput(Throughput::Elements(counts.total()));
    g.bench_function("bunny_640x480", |b| b.iter(|| render(&bunny, &RenderOptions::default()).unwrap()));
    g.finish();
}

criterion_group!(benches, bvh, renders);
criterion_main!(benches);
