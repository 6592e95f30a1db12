//! Region renders and farming out: a crop is the same window of the full render, bit for bit;
//! tiles merged are the full render; merge refuses other images and reports gaps and overlaps.

use crate::run::glint;

use std::path::{Path, PathBuf};
use std::process::Command;

fn scene(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name).to_str().unwrap().to_string()
}

/// Channels by name, the display window's size and the data window's position.
type Channels = (Vec<(String, Vec<f32>)>, (usize, usize), (i32, i32));

/// Every channel of an EXR by name, with the display window and the data window's position.
fn channels(path: &Path) -> Channels {
    let img = exr::prelude::read_first_flat_layer_from_file(path).expect("exr");
    let d = img.attributes.display_window.size;
    let p = img.layer_data.attributes.layer_position;
    let ch = img
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| {
            let exr::prelude::FlatSamples::F32(v) = &c.sample_data else { panic!("not f32") };
            (c.name.to_string(), v.clone())
        })
        .collect();
    (ch, (d.0, d.1), (p.0, p.1))
}

#[test]
fn a_crop_is_that_window_of_the_full_render() {
    use glint::scene::Sampling::{Adaptive, Corners, Stratified};
    let cases = [("whitted.toml", Stratified, 4), ("spd_mini.nff", Corners, 1)];
    // Adaptive sampling's squares are refined from full-image coordinates: the same in a window.
    let cases = cases.into_iter().chain([("whitted.toml", Adaptive, 1), ("spd_mini.nff", Adaptive, 1)]);
    for (file, sampling, samples) in cases {
        let (s, mut settings, _) =
            glint::scene::load(glint::scene::Input::Path(Path::new(&scene(file))), &Default::default())
                .unwrap();
        settings.width = 50;
        settings.height = 40;
        (settings.sampling, settings.samples) = (sampling, samples);
        settings.layers = glint::aov::AovSet::all();
        let full = glint::render::render(&s, &settings, None).unwrap().0;
        settings.window = Some(glint::scene::Window { x0: 7, x1: 31, y0: 13, y1: 38 });
        let part = glint::render::render(&s, &settings, None).unwrap().0;
        assert_eq!((part.width, part.height, part.origin, part.display), (24, 25, (7, 13), (50, 40)));
        for y in 0..25 {
            for x in 0..24 {
                assert_eq!(part.get(x, y), full.get(x + 7, y + 13), "{file} {sampling:?} ({x},{y})");
                for layer in ["diffuse", "N", "Z", "samples"] {
                    assert_eq!(part.layer(layer, x, y), full.layer(layer, x + 7, y + 13), "{layer}");
                }
            }
        }
    }
}

#[test]
fn tiles_merged_are_the_full_render() {
    tiles_merged(&[]);
    tiles_merged(&["--sampling", "adaptive"]);
}

fn tiles_merged(sampling: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut common = vec!["--width", "64", "--height", "50", "--aov", "all", "--quiet"];
    common.extend_from_slice(sampling);
    let run = |extra: &[&str], out: &str| {
        let mut args = vec!["render", "-o", out];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        let o = glint(&args, d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[], "full.exr");
    for i in 0..3 {
        run(&["--tile", &format!("{i}/3")], &format!("t{i}.exr"));
    }
    let (_, disp, pos) = channels(&d.join("t1.exr"));
    assert_eq!((disp, pos), ((64, 50), (0, 16)), "tile 1 of 3 is rows 16..33");
    let o = glint(&["merge", "t0.exr", "t1.exr", "t2.exr", "-o", "merged.exr"], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, _, _) = channels(&d.join("full.exr"));
    let (b, _, _) = channels(&d.join("merged.exr"));
    assert_eq!(a.len(), b.len());
    for ((na, va), (nb, vb)) in a.iter().zip(&b) {
        assert_eq!(na, nb);
        assert!(va.iter().zip(vb).all(|(x, y)| x.to_bits() == y.to_bits()), "channel {na} differs");
    }
    // The tile index may come from the batch scheduler.
    let o = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["render", "-o", "auto.exr", "--tile", "auto/3"])
        .args(common)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .current_dir(d)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("auto.exr")).unwrap(), std::fs::read(d.join("t1.exr")).unwrap());
}

#[test]
fn merge_reports_gaps_and_overlaps_and_refuses_other_images() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let crop = |c: &str, out: &str, w: &str| {
        let o = glint(&["render", "--width", w, "--height", "20", "--crop", c, "-o", out, "--quiet"], d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    crop("0,20,0,12", "a.exr", "20");
    crop("0,20,8,18", "b.exr", "20");
    // Rows 18..20 covered by none (40 pixels, the first at 0,18): nothing is written, and an
    // existing output is left as it was.
    std::fs::write(d.join("m.exr"), b"precious").unwrap();
    let o = glint(&["merge", "a.exr", "b.exr", "-o", "m.exr"], d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("m.exr: not written: 40 pixel(s) covered by no part (the first at 0,18)"), "{err}");
    assert_eq!(std::fs::read(d.join("m.exr")).unwrap(), b"precious");
    // With the gap filled: rows 8..12 twice (80 pixels), a warning, and the image written.
    crop("0,20,18,20", "c.exr", "20");
    let o = glint(&["merge", "a.exr", "b.exr", "c.exr", "-o", "m.exr"], d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning: 80 pixel(s) covered by more than one part"), "{err}");
    assert_ne!(std::fs::read(d.join("m.exr")).unwrap(), b"precious");
    crop("0,10,0,20", "other.exr", "30");
    let o = glint(&["merge", "a.exr", "other.exr", "-o", "x.exr"], d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("other.exr: a part of another image"));
    assert!(!d.join("x.exr").exists());
    // An empty window is a malformed argument: clap's exit status 2.
    let o = glint(&["render", "--crop", "5,5,0,10", "-o", "bad.exr"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the window 5,5,0,10 is empty"));
    // A window outside this scene's image is known only once the scene is read: exit 1.
    let o = glint(&["render", "--width", "20", "--height", "20", "--crop", "0,30,0,10", "-o", "bad.exr"], d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--crop: window 0,30,0,10 is empty or outside"));
}

/// The Slurm job array script, run as Slurm would run each task (SLURM_ARRAY_TASK_ID set), then
/// merged: the full render, byte for byte. Needs only bash.
#[test]
fn the_slurm_task_script_farms_tiles_that_merge_to_the_full_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/farm/slurm/render-tiles.sbatch");
    let args = "--width 48 --height 40 --aov diffuse,Z";
    for i in 0..4 {
        let o = Command::new("bash")
            .arg(&script)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SCENE", scene("whitted.toml"))
            .env("TILES", "4")
            .env("GLINT", env!("CARGO_BIN_EXE_glint"))
            .env("GLINT_ARGS", args)
            .current_dir(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "task {i}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let o = glint(&["merge", "tile_0.exr", "tile_1.exr", "tile_2.exr", "tile_3.exr", "-o", "merged.exr"], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut full = vec!["render", "-o", "full.exr", "--quiet"];
    full.extend(args.split(' '));
    let s = scene("whitted.toml");
    full.insert(1, &s);
    assert!(glint(&full, d).status.success());
    assert_eq!(std::fs::read(d.join("merged.exr")).unwrap(), std::fs::read(d.join("full.exr")).unwrap());
}

/// A real Slurm job array through scenes/farm/slurm/run.sh, where a cluster answers (run it with
/// `--ignored` where `sinfo` answers).
#[test]
#[ignore = "needs a Slurm cluster that answers sinfo"]
fn a_real_slurm_job_array_when_a_cluster_is_there() {
    let up = Command::new("sinfo").arg("-h").output().map(|o| o.status.success() && !o.stdout.is_empty());
    assert!(matches!(up, Ok(true)), "no Slurm cluster answers sinfo");
    let dir = tempfile::tempdir().unwrap();
    let run = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/farm/slurm/run.sh");
    let o = Command::new("bash")
        .args([
            run.to_str().unwrap(),
            &scene("whitted.toml"),
            "3",
            "full.exr",
            "--width",
            "60",
            "--height",
            "45",
        ])
        .env("GLINT", env!("CARGO_BIN_EXE_glint"))
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let s = scene("whitted.toml");
    assert!(glint(
        &["render", &s, "--width", "60", "--height", "45", "-o", "ref.exr", "--quiet"],
        dir.path()
    )
    .status
    .success());
    assert_eq!(
        std::fs::read(dir.path().join("full.exr")).unwrap(),
        std::fs::read(dir.path().join("ref.exr")).unwrap()
    );
}
