//! Large scenes: the phases of `glint render` on generated meshes of millions of triangles, side
//! by side with Embree 3's build of the same triangles (`benches/embree/build.cpp`, built here
//! where g++ and libembree-dev are installed), and a script-sized TOML scene against the same
//! spheres as NFF.
//!
//! Each round runs every case once, glint straight before Embree on each mesh, so that the host's
//! drift falls on both alike; the table gives each figure's median over the rounds with its
//! spread, and each ratio as the median of the rounds' own ratios.
//!
//! - `hf4m`: a height field of 2·1415² = 4,004,450 triangles as OBJ (156 MB), bare render at
//!   512 × 512, and the same mesh as binary little-endian PLY;
//! - `hf16m` (with `-- --big`): 2·2829² = 16,006,482 triangles (630 MB of OBJ);
//! - `spheres`: 1,000,000 spheres as TOML `[[sphere]]` tables and as NFF `s` lines, 64 × 48.
//!
//! `cargo bench --bench large` (`-- --rounds R`, default 3; `-- --big` adds the 16M mesh;
//! `-- --keep DIR` writes the files to DIR and leaves them).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The height field of `2·n²` triangles over [-4, 4]², written as OBJ and as binary PLY.
fn height_field(n: usize, obj: &Path, ply: &Path) -> std::io::Result<()> {
    let h =
        |x: f32, z: f32| 0.3 * (1.7 * x).sin() * (1.3 * z).cos() - 0.5 + 0.02 * (11.0 * x + 7.0 * z).sin();
    let at = |i: usize| i as f32 / n as f32 * 8.0 - 4.0;
    let verts = (n + 1) * (n + 1);
    let tris = 2 * n * n;
    let mut o = std::io::BufWriter::with_capacity(1 << 22, std::fs::File::create(obj)?);
    let mut p = std::io::BufWriter::with_capacity(1 << 22, std::fs::File::create(ply)?);
    write!(
        p,
        "ply\nformat binary_little_endian 1.0\nelement vertex {verts}\nproperty float x\nproperty float y\n\
         property float z\nelement face {tris}\nproperty list uchar uint vertex_indices\nend_header\n"
    )?;
    let mut line = String::with_capacity(64);
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (at(i), at(j));
            let y = h(x, z);
            line.clear();
            let _ = writeln!(line, "v {x} {y} {z}");
            o.write_all(line.as_bytes())?;
            for c in [x, y, z] {
                p.write_all(&c.to_le_bytes())?;
            }
        }
    }
    let idx = |i: usize, j: usize| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            for [a, b, c] in
                [[idx(i, j), idx(i, j + 1), idx(i + 1, j)], [idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1)]]
            {
                line.clear();
                let _ = writeln!(line, "f {} {} {}", a + 1, b + 1, c + 1);
                o.write_all(line.as_bytes())?;
                p.write_all(&[3])?;
                for v in [a, b, c] {
                    p.write_all(&(v as u32).to_le_bytes())?;
                }
            }
        }
    }
    o.flush()?;
    p.flush()
}

/// A million spheres on a jittered 100³ lattice, as a TOML scene and as NFF.
fn spheres(toml: &Path, nff: &Path) -> std::io::Result<()> {
    let mut t = std::io::BufWriter::new(std::fs::File::create(toml)?);
    let mut f = std::io::BufWriter::new(std::fs::File::create(nff)?);
    writeln!(
        t,
        "[image]\nwidth = 64\nheight = 48\n\n[camera]\neye = [150.0, 120.0, 180.0]\nlook_at = [50.0, 50.0, 50.0]\n\
         fov = 45\n\n[ambient]\nintensity = [0.1, 0.1, 0.1]\n\n[material.m]\nkd = [0.7, 0.6, 0.5]\n\n\
         [[point_light]]\nposition = [200.0, 300.0, 100.0]\nintensity = [1.0, 1.0, 1.0]\n"
    )?;
    writeln!(
        f,
        "v\nfrom 150 120 180\nat 50 50 50\nup 0 1 0\nangle 45\nhither 0.01\nresolution 64 48\n\
         b 0 0 0\nl 200 300 100\nf 0.7 0.6 0.5 1 0 0 0 0"
    )?;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut jitter = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 * 0.4 - 0.2
    };
    for k in 0..1_000_000usize {
        let (i, j, l) = (k % 100, k / 100 % 100, k / 10_000);
        let c = [i as f32 + jitter(), j as f32 + jitter(), l as f32 + jitter()];
        let r = 0.2 + (jitter() + 0.2) * 0.5;
        writeln!(t, "[[sphere]]\ncenter = [{}, {}, {}]\nradius = {r}\nmaterial = \"m\"", c[0], c[1], c[2])?;
        writeln!(f, "s {} {} {} {r}", c[0], c[1], c[2])?;
    }
    t.flush()?;
    f.flush()
}

/// One run's figures: seconds of parse, build and render, and the peak in bytes.
#[derive(Clone, Copy, Default)]
struct Phases {
    parse: f64,
    build: f64,
    render: f64,
    peak: f64,
}

/// `glint render` of `file` with `args`, its figures read from `--stats-json`.
fn glint(dir: &Path, file: &str, args: &[&str]) -> Phases {
    let stats = dir.join("stats.json");
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .current_dir(dir)
        .args(["render", file, "-o", "out.png", "--quiet", "--stats-json"])
        .arg(&stats)
        .args(args)
        .output()
        .expect("glint runs");
    assert!(out.status.success(), "glint {file}: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).expect("stats")).expect("JSON");
    let s = |k: &str| v["seconds"][k].as_f64().unwrap_or(f64::NAN);
    Phases {
        parse: s("parse"),
        build: s("build"),
        render: s("render"),
        peak: v["peak_memory_bytes"].as_f64().unwrap_or(f64::NAN),
    }
}

/// Embree's harness, built once into `dir`: `None` without g++ or libembree-dev.
fn embree_harness(dir: &Path) -> Option<PathBuf> {
    let exe = dir.join("embree_build");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/embree/build.cpp");
    let ok = Command::new("g++")
        .args(["-O3", "-std=c++17"])
        .arg(&src)
        .args(["-lembree3", "-o"])
        .arg(&exe)
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(exe)
}

/// Embree's MEDIUM build of the OBJ on `threads` threads: (build seconds, peak bytes).
fn embree(exe: &Path, obj: &Path, threads: usize) -> Option<(f64, f64)> {
    let out = Command::new(exe).arg(obj).args(["medium", &threads.to_string()]).output().ok()?;
    let s = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    (v.len() == 4).then(|| (v[1], v[2]))
}

/// A case's figures over the rounds: file, bytes, glint's phases, Embree's (build, peak).
type Row = (String, u64, Vec<Phases>, Vec<(f64, f64)>);

fn add(rows: &mut Vec<Row>, label: String, bytes: u64, p: Phases, e: Option<(f64, f64)>) {
    match rows.iter_mut().find(|r| r.0 == label) {
        Some(r) => {
            r.2.push(p);
            r.3.extend(e);
        }
        None => rows.push((label, bytes, vec![p], e.into_iter().collect())),
    }
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `median (min-max)` of the figures, each times `scale`.
fn cell(v: &[f64], scale: f64, digits: usize) -> String {
    let lo = v.iter().cloned().fold(f64::MAX, f64::min) * scale;
    let hi = v.iter().cloned().fold(f64::MIN, f64::max) * scale;
    format!("{:.digits$} ({lo:.digits$}-{hi:.digits$})", median(v) * scale)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let rounds: usize = value("--rounds").and_then(|r| r.parse().ok()).unwrap_or(3).max(1);
    let big = args.iter().any(|a| a == "--big");
    let keep = value("--keep").map(PathBuf::from);
    let dir = keep
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("glint-large-{}", std::process::id())));
    std::fs::create_dir_all(&dir).expect("bench folder");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut meshes = vec![("hf4m", 1415usize)];
    if big {
        meshes.push(("hf16m", 2829));
    }
    for &(name, n) in &meshes {
        let (obj, ply) = (dir.join(format!("{name}.obj")), dir.join(format!("{name}.ply")));
        if !obj.exists() || !ply.exists() {
            height_field(n, &obj, &ply).expect("write the mesh");
        }
    }
    if !dir.join("spheres.toml").exists() || !dir.join("spheres.nff").exists() {
        spheres(&dir.join("spheres.toml"), &dir.join("spheres.nff")).expect("write the spheres");
    }
    let harness = embree_harness(&dir);
    if harness.is_none() {
        eprintln!("large: no Embree harness (needs g++ and libembree-dev); glint's figures alone");
    }
    let size = ["--width", "512", "--height", "512"];
    // Per case: glint's phases each round, and Embree's (build, peak) where it ran.
    let mut rows: Vec<Row> = Vec::new();
    for round in 0..rounds {
        eprintln!("large: round {}/{rounds}", round + 1);
        for &(name, _) in &meshes {
            for ext in ["obj", "ply"] {
                let file = format!("{name}.{ext}");
                let bytes = std::fs::metadata(dir.join(&file)).map_or(0, |m| m.len());
                let p = glint(&dir, &file, &size);
                let e = if ext == "obj" {
                    harness.as_ref().and_then(|h| embree(h, &dir.join(&file), threads))
                } else {
                    None
                };
                add(&mut rows, file, bytes, p, e);
            }
        }
        for file in ["spheres.nff", "spheres.toml"] {
            let bytes = std::fs::metadata(dir.join(file)).map_or(0, |m| m.len());
            add(&mut rows, file.to_string(), bytes, glint(&dir, file, &[]), None);
        }
    }
    println!("{threads} threads, {rounds} rounds; medians (min-max)");
    println!(
        "| file | MB | triangles or spheres | parse s | parse MB/s | build s | render s | peak MB | peak B/prim | Embree build s | build ratio | Embree peak MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (file, bytes, p, e) in &rows {
        let prims = if file.starts_with("hf4m") {
            4_004_450.0
        } else if file.starts_with("hf16m") {
            16_006_482.0
        } else {
            1e6
        };
        let col = |f: fn(&Phases) -> f64| p.iter().map(f).collect::<Vec<f64>>();
        let mbs: Vec<f64> = p.iter().map(|x| *bytes as f64 / 1e6 / x.parse).collect();
        let (eb, ratio, ep) = if e.len() == p.len() {
            let builds: Vec<f64> = e.iter().map(|x| x.0).collect();
            let ratios: Vec<f64> = p.iter().zip(e).map(|(g, x)| g.build / x.0).collect();
            let peaks: Vec<f64> = e.iter().map(|x| x.1).collect();
            (cell(&builds, 1.0, 2), format!("{:.2}", median(&ratios)), cell(&peaks, 1e-6, 0))
        } else {
            ("-".into(), "-".into(), "-".into())
        };
        println!(
            "| {file} | {:.0} | {prims:.0} | {} | {} | {} | {} | {} | {:.0} | {eb} | {ratio} | {ep} |",
            *bytes as f64 / 1e6,
            cell(&col(|x| x.parse), 1.0, 2),
            cell(&mbs, 1.0, 0),
            cell(&col(|x| x.build), 1.0, 2),
            cell(&col(|x| x.render), 1.0, 3),
            cell(&col(|x| x.peak), 1e-6, 0),
            median(&col(|x| x.peak)) / prims,
        );
    }
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
