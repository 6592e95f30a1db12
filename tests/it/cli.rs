//! The command line as users (and tests outside the repo) drive it: bad scenes, outputs, defaults.

use crate::run::{glint, stderr};

use std::path::PathBuf;
use std::process::Command;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_bad_scene_gives_one_located_error_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    let mut files: Vec<_> =
        std::fs::read_dir(manifest().join("tests/bad")).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .expect("first line: # expect: L:C: text");
        let (loc, what) = expect.split_at(expect.find(": ").map_or(expect.len(), |i| i + 2));
        let name = path.file_name().unwrap().to_str().unwrap();
        let out = dir.path().join("out.png");
        // An existing output file must survive a failed render untouched.
        std::fs::write(&out, b"precious").unwrap();
        let o =
            glint(&["render", path.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"], dir.path());
        let err = stderr(&o);
        assert!(!o.status.success(), "{name}: exit status {:?}", o.status);
        assert_eq!(o.status.code(), Some(1), "{name}: not a clean error exit: {err}");
        // One error: one located line, then the offending line with a caret under it.
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        let located = lines.iter().filter(|l| l.contains(".toml:")).count();
        assert_eq!(located, 1, "{name}: expected one error, got:\n{err}");
        assert!(lines.last().is_some_and(|l| l.contains('^')), "{name}: no caret line in:\n{err}");
        let want = format!("{name}:{}", loc.trim_end_matches(' '));
        assert!(lines[0].contains(&want), "{name}: expected `{want}` in `{}`", lines[0]);
        assert!(lines[0].contains(what.trim()), "{name}: expected `{what}` in `{}`", lines[0]);
        assert_eq!(std::fs::read(&out).unwrap(), b"precious", "{name}: output damaged");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "{name}: stray files left");
        n += 1;
    }
    assert!(n >= 20, "only {n} bad scenes found");
}

#[test]
fn missing_scene_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "nowhere.toml"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).starts_with("glint: nowhere.toml: cannot read scene file"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn unknown_output_format_is_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "-o", "x.jpg"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("x.jpg: unknown output format"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_failed_write_leaves_every_output_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("a.png");
    std::fs::write(&good, b"old").unwrap();
    let o = glint(
        &["render", "--width", "8", "--height", "6", "-o", "a.png", "-o", "no/such/dir/b.exr", "--quiet"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no/such/dir/b.exr: cannot write"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&good).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "temporary files left behind");
}

#[test]
fn default_scene_renders_to_whitted_png_with_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "--width", "64", "--height", "48"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(dir.path().join("whitted.png")).expect("whitted.png").to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    // The top row looks at the sky: the background colour of scenes/whitted.toml.
    let sky = [0.25f32, 0.5, 0.95].map(srgb8_by_hand);
    assert_eq!(img.get_pixel(0, 0).0, sky);
    // The stats line reports the rays.
    assert!(stderr(&o).contains("Mrays/s"));
}

#[test]
fn bad_flag_values_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for args in
        [&["render", "--width", "0"][..], &["render", "--samples", "0"], &["render", "--threads", "0"]]
    {
        let o = glint(args, dir.path());
        assert!(!o.status.success(), "{args:?} was accepted");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// The sRGB encoding written out from IEC 61966-2-1, then rounded to 8 bits.
fn srgb8_by_hand(c: f32) -> u8 {
    let c = c as f64;
    let e = if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (e * 255.0).round() as u8
}

#[test]
fn exr_is_linear_float_rgba_and_png_is_srgb() {
    let dir = tempfile::tempdir().unwrap();
    // Nothing in view: every pixel is the background, alpha 0. Background values chosen on both
    // sides of the sRGB curve's linear toe, and one above 1 (clamped in PNG, kept in EXR).
    let scene = r#"
[image]
width = 4
height = 3
background = [0.002, 0.5, 1.7]
[camera]
eye = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
"#;
    std::fs::write(dir.path().join("bg.toml"), scene).unwrap();
    let o = glint(&["render", "bg.toml", "-o", "bg.exr", "-o", "bg.png", "--quiet"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));

    let exr = exr::prelude::read_first_flat_layer_from_file(dir.path().join("bg.exr")).expect("read exr");
    assert_eq!(exr.layer_data.size, exr::math::Vec2(4, 3));
    let channel = |name: &str| {
        let c = exr.layer_data.channel_data.list.iter().find(|c| c.name.to_string() == name).expect(name);
        match &c.sample_data {
            exr::prelude::FlatSamples::F32(v) => v.clone(),
            other => panic!("{name} is not f32: {other:?}"),
        }
    };
    for (name, want) in [("R", 0.002f32), ("G", 0.5), ("B", 1.7), ("A", 0.0)] {
        assert!(channel(name).iter().all(|&v| v == want), "{name}");
    }

    let png = image::open(dir.path().join("bg.png")).unwrap().to_rgb8();
    // 0.002 is in the linear toe: 12.92·0.002·255 = 6.59 -> 7; 0.5 -> 188; 1.7 clamps to 255.
    assert_eq!(png.get_pixel(2, 1).0, [7, 188, 255]);
    assert_eq!(png.get_pixel(2, 1).0, [srgb8_by_hand(0.002), srgb8_by_hand(0.5), 255]);
}

#[test]
fn renders_are_identical_across_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = manifest().join("scenes/whitted.toml");
    let mut files = Vec::new();
    for t in ["1", "2", "3"] {
        let name = format!("t{t}.exr");
        let o = glint(
            &[
                "render",
                scene.to_str().unwrap(),
                "--width",
                "96",
                "--height",
                "72",
                "--samples",
                "4",
                "--threads",
                t,
                "-o",
                &name,
                "--quiet",
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        files.push(std::fs::read(dir.path().join(name)).unwrap());
    }
    assert!(files.windows(2).all(|w| w[0] == w[1]), "EXR bytes differ between thread counts");
}

#[test]
fn check_prints_what_the_scene_holds() {
    let dir = tempfile::tempdir().unwrap();
    let bunny = manifest().join("scenes/bunny.toml");
    let o = glint(&["check", bunny.to_str().unwrap()], dir.path());
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "primitives: 1 sphere, 69453 triangles, 0 cones",
        "lights: 2 (1 point, 1 directional, 0 spot, 0 area)",
        "materials: 3",
        "BVH nodes:",
        "bounds:",
    ] {
        assert!(out.contains(want), "no `{want}` in:\n{out}");
    }
    let bad = manifest().join("tests/bad/unknown_material.toml");
    let o = glint(&["check", bad.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("unknown_material.toml:12:12: unknown material"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "check wrote a file");
}

#[test]
fn progress_on_a_pipe_is_plain_lines() {
    // Long enough for at least one plain progress line (every 5 s) on a 2-core machine.
    let dir = tempfile::tempdir().unwrap();
    let o = glint(
        &["render", "--width", "1600", "--height", "1200", "--samples", "36", "-o", "p.png"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(!err.contains('\r'), "carriage return in piped progress output");
    assert!(err.lines().any(|l| l.starts_with("glint: ") && l.contains("% (") && l.contains("ETA")), "{err}");
    assert!(err.contains("peak memory"), "{err}");
}

#[test]
fn no_overwrite_skips_a_finished_job() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("done.png"), b"kept").unwrap();
    let o = glint(&["render", "-o", "done.png", "--no-overwrite"], dir.path());
    assert!(o.status.success());
    assert_eq!(std::fs::read(dir.path().join("done.png")).unwrap(), b"kept");
    // One output missing: the render runs.
    let o = glint(
        &[
            "render",
            "--width",
            "8",
            "--height",
            "6",
            "-o",
            "done.png",
            "-o",
            "new.exr",
            "--no-overwrite",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success());
    assert!(dir.path().join("new.exr").exists());
}

#[test]
fn sigint_writes_what_is_done_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args([
            "render",
            "--width",
            "3000",
            "--height",
            "3000",
            "--samples",
            "64",
            "-o",
            "part.exr",
            "--quiet",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let k = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted: wrote the"), "{}", stderr(&o));
    // A partial image: some pixels rendered (alpha 1 on the floor), the rest alpha 0.
    let exr =
        exr::prelude::read_first_flat_layer_from_file(dir.path().join("part.exr")).expect("partial EXR");
    let a = exr.layer_data.channel_data.list.iter().find(|c| c.name.to_string() == "A").unwrap();
    let exr::prelude::FlatSamples::F32(a) = &a.sample_data else { panic!() };
    let rendered = a.iter().filter(|&&v| v > 0.0).count();
    assert!(rendered > 0, "nothing was written");
    assert!(rendered < a.len() / 2, "the render was not interrupted ({rendered} of {} pixels)", a.len());
}

#[test]
fn set_overrides_values_and_locates_its_errors() {
    let dir = tempfile::tempdir().unwrap();
    let scene = manifest().join("scenes/whitted.toml");
    let s = scene.to_str().unwrap();
    let o = glint(
        &["render", s, "--set", "image.width=40", "--set", "image.height=30", "-o", "a.png", "--quiet"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(image::open(dir.path().join("a.png")).unwrap().width(), 40);
    // A brighter light makes the lit floor brighter: the same pixel, both lights doubled.
    let px = |extra: &[&str], name: &str| {
        let mut args = vec!["render", s, "--width", "40", "--height", "30", "-o", name, "--quiet"];
        args.extend_from_slice(extra);
        assert!(glint(&args, dir.path()).status.success());
        let img = exr::prelude::read_first_flat_layer_from_file(dir.path().join(name)).unwrap();
        let c = img.layer_data.channel_data.list.iter().find(|c| c.name.to_string() == "R").unwrap();
        let exr::prelude::FlatSamples::F32(v) = &c.sample_data else { panic!() };
        v[29 * 40 + 20] // bottom row, middle: the floor
    };
    let base = px(&[], "b.exr");
    let bright = px(
        &[
            "--set",
            "point_light.0.intensity=[2.0, 2.0, 2.0]",
            "--set",
            "point_light.1.intensity=[0.7,0.7,0.7]",
        ],
        "c.exr",
    );
    assert!(bright > 1.5 * base, "{bright} vs {base}");
    for (set, want) in [
        ("material.glass.kd=[1,0]", "--set:1:19: expected an array of 3 values, not 2 values"),
        ("material.glas.kd=[1,0,0]", "--set:1:1: no `material.glas` in the scene (did you mean `glass`?)"),
        ("sphere.0.radius=-1", "--set:1:17: sphere radius must be positive"),
        ("point_light.7.intensity=[1,1,1]", "--set:1:1: no `point_light.7` in the scene"),
        // An unknown key is located under the key, not its value.
        ("image.widht=5", "--set:1:7: unknown key `widht` (did you mean `width`?)"),
        ("image.width", "--set:1:1: expected PATH=VALUE"),
    ] {
        let o = glint(&["render", s, "--set", set, "-o", "x.png"], dir.path());
        assert_eq!(o.status.code(), Some(1), "{set}");
        assert!(stderr(&o).starts_with(want), "{set}: {}", stderr(&o));
        assert!(!dir.path().join("x.png").exists());
    }
}

#[test]
fn every_independent_error_is_reported_with_a_caret() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n\n[material.red]\nkd = [1.0, -1.0, 0.0]\n\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = -1.0\nmaterial = \"red\"\n\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"rde\"\n";
    std::fs::write(dir.path().join("m.toml"), text).unwrap();
    let o = glint(&["render", "m.toml", "-o", "x.png"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    for want in [
        "m.toml:7:6: material \"red\": kd must not be negative",
        "m.toml:11:10: sphere radius must be positive",
        "m.toml:17:12: unknown material \"rde\" (did you mean \"red\"?)",
    ] {
        assert!(err.contains(want), "no `{want}` in:\n{err}");
    }
    // The caret sits under the value: column 12 of `material = "rde"`, five characters wide.
    assert!(err.contains(" 17 | material = \"rde\"\n    |            ^^^^^"), "{err}");
    assert!(!dir.path().join("x.png").exists());
}
