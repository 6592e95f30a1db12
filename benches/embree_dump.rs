//! Input for the Embree harness (`benches/embree.sh`): for each triangle or sphere scene, its
//! primitives, its 1024 × 1024 primary rays and one shadow ray per hit, written to
//! `<dir>/<scene>.rays`; and glint's own single-thread figures for the same rays, so that the
//! ratios come from one run on one machine. glint's figures are for its default tree (8-wide
//! where the CPU has AVX) and for the portable 4-wide one.
//!
//!   cargo bench --bench embree_dump -- <dir> [scene ...]
//!
//! With scene names (`tetra_std`, `teapot_12`, `gears_std`, `balls_std`, `bunny`, `grid_1m`) only
//! those are written and measured: `benches/embree.sh` runs one scene at a time, each straight
//! before Embree's run of it, so that the host's drift falls on both alike.
//!
//! Format (little endian): b"GLNTRAYS", then counts and f32 records: triangles (9 floats),
//! spheres (centre, radius), primary rays (origin, direction), shadow rays (origin, direction,
//! tmax). Scenes with cones are left out (Embree 3 has no native cone).

use common::load as load_file;
use glint::accel::{Accel, Width};
use glint::geometry::{Ray, Shape};
use glint::scene::Scene;
use std::io::Write;
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;

fn write_scene(path: &std::path::Path, s: &Scene, primary: &[Ray], shadow: &[Ray]) -> std::io::Result<()> {
    let mut out = Vec::new();
    out.extend_from_slice(b"GLNTRAYS");
    let put = |v: &[f32], out: &mut Vec<u8>| v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    let tris: Vec<_> =
        s.shapes().iter().filter_map(|p| if let Shape::Triangle(t) = p { Some(t.p) } else { None }).collect();
    let spheres: Vec<_> =
        s.shapes().iter().filter_map(|p| if let Shape::Sphere(t) = p { Some(*t) } else { None }).collect();
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        for p in t {
            put(&p.to_array(), &mut out);
        }
    }
    out.extend_from_slice(&(spheres.len() as u32).to_le_bytes());
    for sp in &spheres {
        put(&[sp.center.x, sp.center.y, sp.center.z, sp.radius], &mut out);
    }
    out.extend_from_slice(&(primary.len() as u32).to_le_bytes());
    for r in primary {
        put(&r.origin.to_array(), &mut out);
        put(&r.dir.to_array(), &mut out);
    }
    out.extend_from_slice(&(shadow.len() as u32).to_le_bytes());
    for r in shadow {
        put(&r.origin.to_array(), &mut out);
        put(&r.dir.to_array(), &mut out);
        put(&[r.tmax], &mut out);
    }
    std::fs::File::create(path)?.write_all(&out)
}

/// Median over 7 passes of `f` over `rays`, in Mrays/s.
fn mrays(rays: &[Ray], f: impl Fn(&Ray) -> bool) -> f64 {
    let mut times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            let n = rays.iter().filter(|r| f(r)).count();
            std::hint::black_box(n);
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    rays.len() as f64 / times[3] / 1e6
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let Some((dir, only)) = args.split_first() else {
        eprintln!("usage: cargo bench --bench embree_dump -- <dir> [scene ...]");
        std::process::exit(2);
    };
    let dir = std::path::PathBuf::from(dir);
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    let mut scenes: Vec<(String, Scene)> = Vec::new();
    for s in ["tetra_std", "teapot_12", "gears_std", "balls_std"].into_iter().filter(|s| wanted(s)) {
        match load_file(&common::repo(&format!("scenes/spd/{s}.nff"))) {
            Ok((scene, _, _)) => scenes.push((s.to_string(), scene)),
            Err(e) => eprintln!("skipped {s}: {e}"),
        }
    }
    if wanted("bunny") {
        scenes.push(("bunny".into(), load_file(&common::repo("scenes/bunny.toml")).unwrap().0));
    }
    if wanted("grid_1m") {
        scenes.push(("grid_1m".into(), common::million()));
    }
    println!(
        "scene primary_closest_Mrays shadow_occluded_Mrays primary_rays shadow_rays \
         primary_4wide shadow_4wide node_width (glint, 1 thread)"
    );
    for (name, s) in &scenes {
        if s.shapes().iter().any(|p| matches!(p, Shape::Cone(_))) {
            continue;
        }
        let primary = common::primary_rays(s, 1024, 1024);
        let shadow = common::shadow_rays(s, &primary);
        write_scene(&dir.join(format!("{name}.rays")), s, &primary, &shadow).unwrap();
        let p = mrays(&primary, |r| s.accel.closest_hit(r).is_some());
        let o = mrays(&shadow, |r| s.accel.occluded(r));
        // The same rays through the portable 4-wide tree (the default where the CPU has no AVX).
        let four = Accel::build_width(&s.shapes(), Width::Four);
        let p4 = mrays(&primary, |r| four.closest_hit(r).is_some());
        let o4 = mrays(&shadow, |r| four.occluded(r));
        let width = s.accel.node_width();
        println!("{name} {p:.2} {o:.2} {} {} {p4:.2} {o4:.2} {width}", primary.len(), shadow.len());
    }
}
