//! A 24-frame sequence in one `glint render --frames 0..23` against 24 processes of one
//! `--frame` each: the whole times (medians of interleaved rounds, with their spread), and the
//! phases each frame reports in the sequence (the BVH kept from frame to frame where only the
//! camera moves, so `build` is the geometry's hash, not a build).
//!
//! The scene is generated here: a height field of 2·N² triangles (N = 400 unless `--n N`) as an
//! OBJ, two spheres, a camera orbit of 24 frames, 320 × 240.
//!
//! `cargo bench --bench frames` (`-- --rounds R`, default 3; `-- --n N`).

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn height_field(n: usize) -> String {
    let mut s = String::with_capacity(n * n * 60);
    let h = |i: usize, j: usize| {
        let (x, z) = (i as f32 / n as f32 * 8.0 - 4.0, j as f32 / n as f32 * 8.0 - 4.0);
        0.3 * (1.7 * x).sin() * (1.3 * z).cos() - 0.5
    };
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (i as f32 / n as f32 * 8.0 - 4.0, j as f32 / n as f32 * 8.0 - 4.0);
            let _ = writeln!(s, "v {x} {} {z}", h(i, j));
        }
    }
    let at = |i: usize, j: usize| j * (n + 1) + i + 1;
    for j in 0..n {
        for i in 0..n {
            let _ = writeln!(s, "f {} {} {}", at(i, j), at(i, j + 1), at(i + 1, j));
            let _ = writeln!(s, "f {} {} {}", at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        }
    }
    s
}

const SCENE: &str = r#"[image]
width = 320
height = 240

[camera]
eye = [0.0, 3.0, 7.0]
look_at = [0.0, 0.0, 0.0]
fov = 45

[ambient]
intensity = [0.1, 0.1, 0.1]

[material.ground]
kd = [0.5, 0.6, 0.4]

[material.chrome]
kd = [0.1, 0.1, 0.1]
ks = 0.6
n = 60
kr = 0.6

[[point_light]]
position = [4.0, 6.0, 3.0]
intensity = [1.0, 1.0, 1.0]

[[mesh]]
file = "field.obj"
material = "ground"

[[sphere]]
center = [0.0, 0.8, 0.0]
radius = 0.8
material = "chrome"

[[sphere]]
center = [1.5, 0.5, 1.0]
radius = 0.4

[animation]
frames = 24

[[animation.key]]
path = "camera.eye"
frame = 0
value = [0.0, 3.0, 7.0]
interpolation = "smooth"

[[animation.key]]
path = "camera.eye"
frame = 12
value = [7.0, 3.0, 0.0]
interpolation = "smooth"

[[animation.key]]
path = "camera.eye"
frame = 23
value = [0.0, 3.0, -7.0]
"#;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn spread(v: &[f64]) -> String {
    let lo = v.iter().cloned().fold(f64::MAX, f64::min);
    let hi = v.iter().cloned().fold(0.0, f64::max);
    format!("{lo:.3}-{hi:.3}")
}

fn run(dir: &Path, args: &[&str]) {
    let out =
        Command::new(env!("CARGO_BIN_EXE_glint")).current_dir(dir).args(args).output().expect("glint runs");
    assert!(out.status.success(), "glint {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let rounds: usize = value("--rounds").and_then(|r| r.parse().ok()).unwrap_or(3).max(1);
    let n: usize = value("--n").and_then(|r| r.parse().ok()).unwrap_or(400).max(1);
    let dir = std::env::temp_dir().join(format!("glint-frames-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("field.obj"), height_field(n)).expect("write the mesh");
    std::fs::write(dir.join("anim.toml"), SCENE).expect("write the scene");
    let (mut one, mut many) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        run(
            &dir,
            &[
                "render",
                "anim.toml",
                "--frames",
                "0..23",
                "-o",
                "seq_{frame:02}.png",
                "--stats-json",
                "seq_{frame:02}.json",
                "--quiet",
            ],
        );
        one.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for f in 0..24 {
            let (frame, out) = (f.to_string(), format!("proc_{f:02}.png"));
            run(&dir, &["render", "anim.toml", "--frame", &frame, "-o", &out, "--quiet"]);
        }
        many.push(t.elapsed().as_secs_f64());
    }
    // The images agree: the sequence's frames are the single frames' renders.
    for f in 0..24 {
        let a = std::fs::read(dir.join(format!("seq_{f:02}.png"))).expect("frame");
        let b = std::fs::read(dir.join(format!("proc_{f:02}.png"))).expect("frame");
        assert!(a == b, "frame {f}: the sequence's image differs from its own process's");
    }
    let phase = |f: usize, k: &str| -> f64 {
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(format!("seq_{f:02}.json"))).expect("stats"))
                .expect("json");
        j["seconds"][k].as_f64().unwrap_or(0.0)
    };
    let mean = |k: &str, from: usize| (from..24).map(|f| phase(f, k)).sum::<f64>() / (24 - from) as f64;
    println!("{} triangles, 24 frames at 320 x 240, {rounds} rounds", 2 * n * n);
    println!("| run | whole s (spread) |");
    println!("|---|---|");
    let (s1, s2) = (spread(&one), spread(&many));
    let (m1, m2) = (median(&mut one), median(&mut many));
    println!("| one process, --frames 0..23 | {m1:.3} ({s1}) |");
    println!("| 24 processes, --frame K | {m2:.3} ({s2}) |");
    println!("| ratio one / 24 | {:.3} |", m1 / m2);
    println!(
        "sequence, per frame (last round): frame 0 parse {:.3} s build {:.3} s render {:.3} s; frames 1-23 mean parse {:.3} s build {:.3} s render {:.3} s",
        phase(0, "parse"),
        phase(0, "build"),
        phase(0, "render"),
        mean("parse", 1),
        mean("build", 1),
        mean("render", 1)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
