//! Keyframes: the interpolated values against values worked out by hand at keys, between them
//! and outside them; a frame's render equal to the render of the same file with those values as
//! `--set`, bit for bit; frame sequences on the command line; keys in error at their location.

use glint::scene::formats::toml::animation;
use glint::scene::Source;
use std::path::Path;
use std::process::Command;

const SCENE: &str = r#"[image]
width = 48
height = 36

[camera]
eye = [0.0, 1.0, 6.0]
look_at = [0.0, 1.0, 0.0]
fov = 40.0

[[point_light]]
position = [4.0, 9.0, 8.0]
intensity = [1.0, 1.0, 1.0]

[material.ball]
kd = [0.8, 0.2, 0.1]

[[sphere]]
center = [0.0, 1.0, 0.0]
radius = 1.0
material = "ball"

[animation]
frames = 11

[[animation.key]]
path = "camera.eye"
frame = 2
value = [0.0, 1.0, 6.0]

[[animation.key]]
path = "camera.eye"
frame = 6
value = [4.0, 3.0, 2.0]
interpolation = "step"

[[animation.key]]
path = "camera.eye"
frame = 8
value = [2.0, 1.0, 4.0]

[[animation.key]]
path = "material.ball.kd"
frame = 0
value = [0.0, 0.0, 0.0]
interpolation = "smooth"

[[animation.key]]
path = "material.ball.kd"
frame = 2
value = [1.0, 0.5, 0.0]
interpolation = "smooth"

[[animation.key]]
path = "material.ball.kd"
frame = 8
value = [0.0, 0.5, 1.0]

[[animation.key]]
path = "image.width"
frame = 5
value = 64
"#;

fn sets(frame: u32) -> Vec<String> {
    let src = Source { file: "a.toml", text: SCENE };
    let def = glint::scene::formats::toml::build::parse(&src).unwrap().animation.unwrap();
    let a = animation::read(&src, &def).unwrap();
    assert_eq!(a.frames, 11);
    a.sets(frame, &src).unwrap().into_iter().map(|s| s.line).collect()
}

/// The numbers of `path=[a, b, c]` (or `path=a`) among `sets`.
fn value(sets: &[String], path: &str) -> Vec<f64> {
    let line = sets.iter().find(|s| s.starts_with(&format!("{path}="))).unwrap();
    let v = &line[path.len() + 1..];
    v.trim_matches(|c| c == '[' || c == ']').split(',').map(|x| x.trim().parse().unwrap()).collect()
}

fn close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "{got:?} against {want:?} by hand");
    }
}

#[test]
fn values_are_the_keys_between_and_outside_them() {
    // camera.eye: held before its first key (frame 2) and after its last (8); linear from 2 to
    // 6, the step key holding (4, 3, 2) from 6 until 8.
    close(&value(&sets(0), "camera.eye"), &[0.0, 1.0, 6.0]);
    close(&value(&sets(2), "camera.eye"), &[0.0, 1.0, 6.0]);
    close(&value(&sets(3), "camera.eye"), &[1.0, 1.5, 5.0]);
    close(&value(&sets(5), "camera.eye"), &[3.0, 2.5, 3.0]);
    close(&value(&sets(6), "camera.eye"), &[4.0, 3.0, 2.0]);
    close(&value(&sets(7), "camera.eye"), &[4.0, 3.0, 2.0]);
    close(&value(&sets(8), "camera.eye"), &[2.0, 1.0, 4.0]);
    close(&value(&sets(10), "camera.eye"), &[2.0, 1.0, 4.0]);
    // material.ball.kd, smooth through keys at 0, 2, 8 (uneven): tangents m0 = (v2 - v0)/2
    // (one-sided), m2 = (v8 - v0)/8, m8 = (v8 - v2)/6 (one-sided). At frame 1 (s = 1/2 of
    // [0, 2]): h00 = h01 = 1/2, h10 = 1/8, h11 = -1/8; times df = 2.
    let (v0, v2, v8) = ([0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [0.0, 0.5, 1.0]);
    let m0: Vec<f64> = (0..3).map(|c| (v2[c] - v0[c]) / 2.0).collect();
    let m2: Vec<f64> = (0..3).map(|c| (v8[c] - v0[c]) / 8.0).collect();
    let m8: Vec<f64> = (0..3).map(|c| (v8[c] - v2[c]) / 6.0).collect();
    let at1: Vec<f64> =
        (0..3).map(|c| 0.5 * v0[c] + 0.125 * 2.0 * m0[c] + 0.5 * v2[c] - 0.125 * 2.0 * m2[c]).collect();
    close(&value(&sets(1), "material.ball.kd"), &at1);
    // Frame 5: s = 1/2 of [2, 8], df = 6.
    let at5: Vec<f64> =
        (0..3).map(|c| 0.5 * v2[c] + 0.125 * 6.0 * m2[c] + 0.5 * v8[c] - 0.125 * 6.0 * m8[c]).collect();
    close(&value(&sets(5), "material.ball.kd"), &at5);
    close(&value(&sets(2), "material.ball.kd"), &v2);
    close(&value(&sets(10), "material.ball.kd"), &v8);
    // A whole number steps; before its only key it holds it.
    assert!(sets(0).contains(&"image.width=64".to_string()));
    assert!(sets(9).contains(&"image.width=64".to_string()));
}

fn glint(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir).output().unwrap()
}

#[test]
fn a_frame_is_its_set_twin_and_sequences_are_written_frame_by_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("a.toml"), SCENE).unwrap();
    // The twin: the same file without its animation, given the frame's values as --set.
    std::fs::write(d.join("still.toml"), &SCENE[..SCENE.find("[animation]").unwrap()]).unwrap();
    std::fs::create_dir(d.join("out")).unwrap();
    let o = glint(
        d,
        &[
            "render",
            "a.toml",
            "--frames",
            "3..5",
            "-o",
            "out/f_{frame:04}.png",
            "-o",
            "out/f{frame}.exr",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in 3..=5u32 {
        // The same file with the values as --set (worked out as above for frames 3 to 5).
        let mut args = vec![
            "render".to_string(),
            "still.toml".into(),
            "--quiet".into(),
            "-o".into(),
            format!("twin{f}.exr"),
        ];
        for s in sets(f) {
            args.push("--set".into());
            args.push(s);
        }
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        assert!(glint(d, &a).status.success());
        let ours = std::fs::read(d.join(format!("out/f{f}.exr"))).unwrap();
        assert!(
            ours == std::fs::read(d.join(format!("twin{f}.exr"))).unwrap(),
            "frame {f} is its --set twin"
        );
        assert!(d.join(format!("out/f_{f:04}.png")).exists());
    }
    assert!(!d.join("out/f_0002.png").exists() && !d.join("out/f_0006.png").exists());
    // --no-overwrite skips frames on disk: frame 4's file, changed, stays as it is.
    std::fs::write(d.join("out/f_0004.png"), b"kept").unwrap();
    std::fs::remove_file(d.join("out/f4.exr")).unwrap();
    let o = glint(
        d,
        &["render", "a.toml", "--frames", "4..5", "-o", "out/f_{frame:04}.png", "--no-overwrite", "--quiet"],
    );
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("out/f_0004.png")).unwrap(), b"kept");
    // --frame auto from the scheduler's index; with --tile auto as well, an error.
    let o = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["render", "a.toml", "--frame", "auto", "-o", "auto_{frame}.png", "--quiet"])
        .env("SLURM_ARRAY_TASK_ID", "7")
        .current_dir(d)
        .output()
        .unwrap();
    assert!(o.status.success() && d.join("auto_7.png").exists(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = glint(d, &["render", "a.toml", "--frame", "auto", "--tile", "auto/2", "-o", "x.png"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot be both"));
    // Several frames into one file: refused before anything is rendered.
    let o = glint(d, &["render", "a.toml", "-o", "one.png"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("{frame"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!d.join("one.png").exists());
    for bad in [&["--frames", "5..3"][..], &["--frames", "x"], &["--frame", "-1"]] {
        let mut a = vec!["render", "a.toml", "-o", "x_{frame}.png"];
        a.extend(bad);
        assert_eq!(glint(d, &a).status.code(), Some(2), "{bad:?}");
    }
    let o = glint(d, &["render", "a.toml", "--frames", "9..11", "-o", "x_{frame}.png"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn keys_in_error_are_located() {
    let bad = |extra: &str| {
        let text = format!("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n[animation]\nframes = 4\n{extra}");
        let input = glint::scene::Input::toml(&text, "k.toml", Path::new("."));
        glint::scene::load(input, &Default::default()).err().map(|e| e.to_string()).unwrap_or_default()
    };
    let key = |path: &str, value: &str, more: &str| {
        format!("[[animation.key]]\npath = \"{path}\"\nframe = 1\nvalue = {value}\n{more}")
    };
    let e = bad(&key("camera.eyes", "[1.0, 2.0, 3.0]", ""));
    assert!(e.starts_with("k.toml:11:8:") && e.contains("eyes"), "{e}");
    let e = bad(&key("camera.eye", "[1.0, 2.0]", ""));
    assert!(e.starts_with("k.toml:13:") && e.contains("3 number(s), this key 2"), "{e}");
    let e = bad(&key("sphere.0.radius", "\"big\"", ""));
    assert!(e.contains("a number or an array of numbers"), "{e}");
    let e = bad(&key("image.width", "64", "interpolation = \"linear\""));
    assert!(e.contains("\"step\" only"), "{e}");
    let e = bad(&key("camera.fov", "30.0", "interpolation = \"cubic\""));
    assert!(e.contains("\"linear\", \"step\" or \"smooth\""), "{e}");
    let e = bad("[[animation.key]]\npath = \"camera.fov\"\nframe = 9\nvalue = 30.0\n");
    assert!(e.contains("past the last frame, 3"), "{e}");
    let e = bad("[[animation.key]]\npath = \"camera.fov\"\nframe = 0\nvalue = 30.0\nspeed = 2\n");
    assert!(e.contains("unknown key `speed`"), "{e}");
}

/// An animated scene with one key on `path`, frames 0 to 3.
fn keyed(path: &str, from: &str, to: &str) -> String {
    format!(
        "[image]\nwidth = 32\nheight = 24\n[camera]\neye = [0.0, 1.0, 6.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 40\n\
         [[point_light]]\nposition = [3.0, 5.0, 4.0]\nintensity = [1.0, 1.0, 1.0]\n\
         [material.m]\nkd = [0.7, 0.3, 0.2]\nks = 0.4\n\
         [[sphere]]\ncenter = [0.0, 0.5, 0.0]\nradius = 0.5\nmaterial = \"m\"\n\
         [[sphere]]\ncenter = [1.2, 0.4, 0.3]\nradius = 0.4\n\
         [animation]\nframes = 4\n\
         [[animation.key]]\npath = \"{path}\"\nframe = 0\nvalue = {from}\n\
         [[animation.key]]\npath = \"{path}\"\nframe = 3\nvalue = {to}\n"
    )
}

#[test]
fn frames_share_the_bvh_where_only_camera_lights_or_materials_move() {
    use glint::scene::{load, Input, LoadOptions, Reuse};
    let frames = |text: &str| -> Vec<(bool, Vec<[f32; 4]>)> {
        let reuse = Reuse::default();
        (0..4)
            .map(|f| {
                let opts = LoadOptions { frame: Some(f), reuse: Some(reuse.clone()), ..Default::default() };
                let (scene, settings, report) =
                    load(Input::toml(text, "k.toml", Path::new(".")), &opts).unwrap();
                let film = glint::render::render(&scene, &settings, None).unwrap().0;
                reuse.keep(scene);
                (report.bvh_reused, film.pixels)
            })
            .collect()
    };
    let alone = |text: &str, f: u32| {
        let opts = LoadOptions { frame: Some(f), ..Default::default() };
        let (scene, settings, _) = load(Input::toml(text, "k.toml", Path::new(".")), &opts).unwrap();
        glint::render::render(&scene, &settings, None).unwrap().0.pixels
    };
    for (path, from, to) in [
        ("camera.eye", "[0.0, 1.0, 6.0]", "[3.0, 2.0, 5.0]"),
        ("point_light.0.intensity", "[1.0, 1.0, 1.0]", "[0.2, 0.4, 0.9]"),
        ("material.m.kd", "[0.7, 0.3, 0.2]", "[0.1, 0.8, 0.3]"),
    ] {
        let text = keyed(path, from, to);
        for (f, (reused, pixels)) in frames(&text).into_iter().enumerate() {
            // Frame 0 has no earlier frame to take a BVH from.
            assert_eq!(reused, f > 0, "{path}: frame {f}");
            assert!(pixels == alone(&text, f as u32), "{path}: frame {f} differs from its own load");
        }
    }
    // A moving sphere is new geometry each frame: frames 1 to 3 build their own BVH, and still
    // render as their own loads do.
    let text = keyed("sphere.1.center", "[1.2, 0.4, 0.3]", "[-1.0, 0.4, 0.8]");
    let got = frames(&text);
    assert!(!got[0].0, "frame 0 follows no frame");
    for (f, (reused, pixels)) in got.into_iter().enumerate().skip(1) {
        assert!(!reused, "frame {f}: the sphere moved, yet the BVH was reused");
        assert!(pixels == alone(&text, f as u32), "frame {f} differs from its own load");
    }
}
