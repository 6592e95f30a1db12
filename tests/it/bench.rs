//! `glint bench`: its JSON against `glint render --stats-json` of the same scene files in
//! `scenes/spd`, the SPD's published counts, the chart as XML with one bar per scene, the flags
//! it refuses; and with POV-Ray and Tachyon installed, `--peers`. No time is asserted.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn glint(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir).output().unwrap()
}

fn spd(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/spd").join(format!("{name}.nff"))
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn bench_counts_the_rays_render_counts_and_compares_them_with_the_spd() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = glint(
        d,
        &["bench", "--runs", "1", "--scenes", "tetra_std,tree_std", "--json", "b.json", "--plot", "b.svg"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| tetra_std |") && table.contains("| tree_std |"), "{table}");
    let b = json(&d.join("b.json"));
    assert!(b["machine"]["cpu"].is_string() && b["machine"]["threads"].as_u64().unwrap() >= 1);
    assert!(b["glint"]["version"].is_string());
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/spd/published.toml"))
            .unwrap();
    let published: toml::Table = toml::from_str(&text).unwrap();
    let scenes = b["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 2);
    for (s, name) in scenes.iter().zip(["tetra_std", "tree_std"]) {
        assert_eq!(s["name"], name);
        let stats = d.join(format!("{name}.json"));
        let file = spd(name);
        let o = glint(
            d,
            &[
                "render",
                file.to_str().unwrap(),
                "-o",
                "x.png",
                "--quiet",
                "--stats-json",
                stats.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r = json(&stats);
        for k in ["primary", "primary_hits", "reflected", "refracted", "shadow", "total"] {
            assert_eq!(s["rays"][k], r["rays"][k], "{name}: {k}");
        }
        let p = &r["primitives"];
        let prims =
            p["spheres"].as_u64().unwrap() + p["triangles"].as_u64().unwrap() + p["cones"].as_u64().unwrap();
        assert_eq!(s["primitives"].as_u64(), Some(prims), "{name}");
        for k in ["parse", "build", "render", "total"] {
            assert!(s["seconds"][k].as_f64().is_some_and(|t| t >= 0.0), "{name}: seconds.{k}");
        }
        let mrays = s["rays"]["total"].as_f64().unwrap() / s["seconds"]["render"].as_f64().unwrap() / 1e6;
        assert!((s["mrays_per_s"].as_f64().unwrap() - mrays).abs() <= 1e-9 * mrays, "{name}");
        assert!(s.get("peers").is_none(), "{name}: peers without --peers");
        // The published counts are the file's, and each is within 10% of glint's.
        let pubd = &s["published"];
        assert_eq!(pubd["within_10_percent"], true, "{name}");
        for k in ["primary_hits", "reflected", "refracted", "shadow"] {
            let want = published.get(name).and_then(|t| t.get(k)).and_then(|v| v.as_integer());
            assert_eq!(pubd[k].as_i64(), want, "{name}: published {k}");
            let (p, g) = (want.unwrap() as f64, r["rays"][k].as_f64().unwrap());
            assert!((g - p).abs() <= 0.1 * p, "{name}: {k} {g} against the SPD's {p}");
        }
    }
    // The chart: XML, and one bar of glint's colour per scene.
    let svg = std::fs::read_to_string(d.join("b.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("the chart parses as XML");
    let bars = doc
        .descendants()
        .filter(|n| {
            n.has_tag_name("rect") && n.attribute("fill").is_some_and(|f| f.eq_ignore_ascii_case("#2B6CB0"))
        })
        .count();
    assert_eq!(bars, 2, "bars of glint's rays per second");
    assert!(svg.contains("tetra_std") && svg.contains("tree_std"));
}

#[test]
fn bad_flags_exit_2_and_bad_outputs_are_refused_before_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        &["bench", "--runs", "0"][..],
        &["bench", "--scenes", "ball"],
        &["bench", "--threads", "0"],
        &["bench", "--nonsense"],
    ] {
        let o = glint(d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let o = glint(d, &["bench", "--runs", "1", "--scenes", "tetra_std", "--json", "no/such/folder/b.json"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/folder/b.json"));
    assert!(o.stdout.is_empty(), "nothing measured before the outputs are known to be writable");
}

/// With POV-Ray and Tachyon on the PATH (`.ci/run` installs them and runs this ignored test),
/// each is timed on the scene, in the JSON and the table.
#[test]
#[ignore = "times POV-Ray and Tachyon: needs povray and tachyon (.ci/run installs them and runs it)"]
fn peers_are_timed_where_installed() {
    let have = |p: &str| {
        Command::new("sh").args(["-c", &format!("command -v {p}")]).output().is_ok_and(|o| o.status.success())
    };
    assert!(
        have("povray") && have("tachyon"),
        "POV-Ray or Tachyon is not installed (Debian: povray, tachyon)"
    );
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = glint(
        d,
        &["bench", "--runs", "1", "--scenes", "tetra_std", "--peers", "--json", "p.json", "--plot", "p.svg"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p = &json(&d.join("p.json"))["scenes"][0]["peers"];
    for k in ["povray", "tachyon"] {
        assert!(p[k].as_f64().is_some_and(|s| s > 0.0), "{k}: {p}");
    }
    assert!(String::from_utf8_lossy(&o.stdout).contains("faster peer / glint"));
    roxmltree::Document::parse(&std::fs::read_to_string(d.join("p.svg")).unwrap()).expect("XML");
}
