//! The second round of rough edges, each from the outside (the binary, its exit status, its
//! message, the files it leaves): frames, animation values, messages, hints, flags.

use crate::run::{glint, glint_within, root, stderr, stdout};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn orbit() -> String {
    root().join("scenes/orbit.toml").to_string_lossy().into_owned()
}

/// The orbit scene, small, with `extra` appended (keys of its `[animation]`).
fn animated(dir: &Path, name: &str, replace: (&str, &str), extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(orbit())
        .unwrap()
        .replace("width = 640", "width = 32")
        .replace("height = 480", "height = 24")
        .replace(replace.0, replace.1);
    let p = dir.join(name);
    std::fs::write(&p, format!("{text}{extra}")).unwrap();
    p
}

#[test]
fn threads_and_several_frames_render_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("seq")).unwrap();
    let o = glint(
        &[
            "render",
            &orbit(),
            "--threads",
            "2",
            "--frames",
            "0..2",
            "--width",
            "32",
            "--height",
            "24",
            "-o",
            "seq/o_{frame:02}.png",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in 0..3 {
        assert!(dir.path().join(format!("seq/o_{f:02}.png")).exists(), "frame {f}");
    }
}

#[test]
fn frame_counts_and_widths_have_limits_with_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    for frames in ["4294967295", "1000000000", "0"] {
        let s = animated(dir.path(), "big.toml", ("frames = 24", &format!("frames = {frames}")), "");
        // Refused at once, before any frame list could be made.
        let o = glint_within(
            &["render", s.to_str().unwrap(), "-o", "f_{frame}.png"],
            dir.path(),
            Duration::from_secs(10),
        );
        assert_eq!(o.status.code(), Some(1), "{frames}: {}", stderr(&o));
        let line = stderr(&o).lines().next().unwrap_or_default().to_string();
        assert!(
            line.contains("big.toml:")
                && line.contains(&format!("animation frames must be between 1 and 10000000, not {frames}")),
            "{line}"
        );
    }
    // Ten million frames are allowed, and one of them costs no more than a still.
    let s = animated(dir.path(), "many.toml", ("frames = 24", "frames = 10000000"), "");
    let o = glint(
        &["render", s.to_str().unwrap(), "--frame", "9999999", "-o", "last.png", "--quiet"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for (spec, ok) in
        [("{frame:065536}", false), ("{frame:011}", false), ("{frame:00}", false), ("{frame:010}", true)]
    {
        let out = format!("f_{spec}.png");
        let o = glint(
            &["render", &orbit(), "--frame", "3", "--width", "8", "--height", "6", "-o", &out, "--quiet"],
            dir.path(),
        );
        assert_eq!(o.status.success(), ok, "{spec}: {}", stderr(&o));
        if !ok {
            assert_eq!(o.status.code(), Some(1), "{spec}: no panic");
            assert!(stderr(&o).contains("is not {frame} or {frame:0N} (N from 1 to 10)"), "{}", stderr(&o));
        }
    }
    assert!(dir.path().join("f_0000000003.png").exists());
}

#[test]
fn a_fifo_as_the_scene_is_refused_by_render_too() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.toml");
    assert!(Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()), "mkfifo");
    for cmd in ["render", "check", "explain"] {
        let mut args = vec![cmd, "fifo.toml"];
        if cmd == "explain" {
            args.extend(["--pixel", "1,1"]);
        }
        let o = glint_within(&args, dir.path(), Duration::from_secs(10));
        assert_eq!(o.status.code(), Some(1), "{cmd}");
        assert!(stderr(&o).contains("not a regular file"), "{cmd}: {}", stderr(&o));
    }
}

#[test]
fn animation_values_are_checked_where_they_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let key = |path: &str, frame: u32, value: &str, how: &str| {
        format!("\n[[animation.key]]\npath = \"{path}\"\nframe = {frame}\nvalue = {value}\n{how}")
    };
    let line_of = |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    // A NaN value: at the key's value, in the file.
    let s = animated(dir.path(), "nan.toml", ("", ""), &key("camera.fov", 3, "nan", ""));
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let text = std::fs::read_to_string(&s).unwrap();
    let want = format!(
        "nan.toml:{}:9: an animation key's value must be finite, not NaN",
        line_of(&text, "value = nan")
    );
    assert!(stderr(&o).contains(&want), "{want}: {}", stderr(&o));
    // A width that frame 9 makes invalid: check names the key and the frames, render too.
    let extra = key("image.width", 0, "32", "") + &key("image.width", 9, "100000", "");
    let s = animated(dir.path(), "wide.toml", ("", ""), &extra);
    let text = std::fs::read_to_string(&s).unwrap();
    let at = line_of(&text, "value = 100000");
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1), "check passes a file whose frame 9 fails");
    let want = format!(
        "wide.toml:{at}:9: frames 9 to 23: image width must be between 1 and 65536 pixels, not 100000"
    );
    assert!(stderr(&o).contains(&want), "{want}: {}", stderr(&o));
    assert!(!stderr(&o).contains("--set:"), "a place the user never wrote: {}", stderr(&o));
    let o = glint(&["render", s.to_str().unwrap(), "--frame", "9", "-o", "w.png"], dir.path());
    assert!(stderr(&o).contains(&format!("wide.toml:{at}:9: frame 9: image width")), "{}", stderr(&o));
    assert!(!dir.path().join("w.png").exists());
    assert!(glint(&["check", s.to_str().unwrap(), "--frames", "0..8"], dir.path()).status.success());
    // A smooth curve that overshoots past the largest f32: at the key that starts the segment.
    // Tangents (v[k+1] - v[k-1]) / (f[k+1] - f[k-1]): 1.65e37 at frame 10, 0 at 20, so that
    // between them v = 3.3e38 + h10·10·1.65e37 passes 3.4e38 near s = 1/3.
    let smooth = "interpolation = \"smooth\"\n";
    let extra = key("ambient.intensity", 0, "[0.0, 0.0, 0.0]", smooth)
        + &key("ambient.intensity", 10, "[3.3e38, 3.3e38, 3.3e38]", smooth)
        + &key("ambient.intensity", 20, "[3.3e38, 3.3e38, 3.3e38]", smooth);
    let s = animated(dir.path(), "over.toml", ("", ""), &extra);
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let text = std::fs::read_to_string(&s).unwrap();
    let at = text.lines().position(|l| l.starts_with("frame = 10")).unwrap() + 2;
    let want =
        format!("over.toml:{at}:9: frames 11 to 17: `ambient.intensity` comes out past the largest number");
    assert!(stderr(&o).lines().next().is_some_and(|l| l.contains(&want)), "{want}: {}", stderr(&o));
}

#[test]
fn bvh_reused_marks_a_frame_that_took_the_previous_frames() {
    let dir = tempfile::tempdir().unwrap();
    let scene = orbit_small(dir.path());
    let reused = |args: &[&str]| -> Vec<bool> {
        let mut all = vec!["render", &scene, "--quiet"];
        all.extend_from_slice(args);
        let o = glint(&all, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        let mut out = Vec::new();
        for f in 0..24 {
            let p = dir.path().join(format!("s_{f}.json"));
            if let Ok(t) = std::fs::read_to_string(&p) {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                out.push(v["bvh_reused"].as_bool().unwrap());
                std::fs::remove_file(p).unwrap();
            }
        }
        out
    };
    assert_eq!(reused(&["--frame", "3", "-o", "a.png", "--stats-json", "s_3.json"]), [false], "a lone frame");
    assert_eq!(
        reused(&["--frames", "0..2", "-o", "f_{frame}.png", "--stats-json", "s_{frame}.json"]),
        [false, true, true],
        "frame 0 follows no frame"
    );
}

fn orbit_small(dir: &Path) -> String {
    animated(dir, "orbit_small.toml", ("", ""), "").to_string_lossy().into_owned()
}

#[test]
fn messages_are_cut_and_escaped_and_have_one_form() {
    let dir = tempfile::tempdir().unwrap();
    // A megabyte value comes back as 60 characters and its length, from a file or --set.
    let big = "x".repeat(1_000_000);
    let text = std::fs::read_to_string(root().join("scenes/whitted.toml")).unwrap();
    std::fs::write(
        dir.path().join("big.toml"),
        text.replace("material = \"mirror\"", &format!("material = \"{big}\"")),
    )
    .unwrap();
    for args in [
        vec!["render".to_string(), "big.toml".into(), "-o".into(), "x.png".into()],
        vec![
            "render".into(),
            "--set".into(),
            format!("camera.fov=\"{}\"", &big[..100_000]),
            "-o".into(),
            "x.png".into(),
        ],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = glint(&args, dir.path());
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).len() < 2000, "{} bytes", stderr(&o).len());
    }
    let o = glint(&["render", "--aov", &big[..100_000]], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).len() < 2000 && stderr(&o).contains("(100000 characters)"),
        "{} bytes",
        stderr(&o).len()
    );
    // Escape sequences and NUL-like controls in a file name or a value are shown, not obeyed.
    for name in ["a\u{1b}]0;title\u{7}.toml", "b\u{1b}[2J.toml", "c\u{1}.obj"] {
        let o = glint(&["render", name, "-o", "x.png"], dir.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(!err.bytes().any(|b| b < 0x20 && b != b'\n'), "a raw control character: {err:?}");
        assert!(err.contains("\\u{1b}") || err.contains("\\u{1}"), "{err:?}");
    }
    // One form: located messages begin with their place, the rest with `glint: `.
    for (args, begins) in [
        (vec!["render", "-o", "adir"], "glint: "),
        (vec!["render", "nowhere.toml"], "glint: nowhere.toml: "),
        (vec!["render", "--frame", "99"], "glint: "),
    ] {
        let o = glint(&args, dir.path());
        assert!(stderr(&o).starts_with(begins), "{args:?}: {}", stderr(&o));
    }
    // Rust's words are the user's: a number, not an f32.
    let o = glint(&["render", "--set", "camera.fov=\"forty\"", "-o", "x.png"], dir.path());
    assert!(stderr(&o).contains("expected a number, not \"forty\""), "{}", stderr(&o));
    assert!(!stderr(&o).contains("f32"), "{}", stderr(&o));
}

#[test]
fn hints_name_whose_sampling_it_is() {
    let dir = tempfile::tempdir().unwrap();
    // Too many samples: the limit, and no word of the scene's sampling.
    let o = glint(&["render", "--samples", "65537", "--sampling", "stratified", "-o", "x.png"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("samples must be between 1 and 65536"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("the scene names"), "{}", stderr(&o));
    // Two samples under adaptive sampling: the command line's own choice.
    let o = glint(&["render", "--samples", "2", "--sampling", "adaptive", "-o", "x.png"], dir.path());
    assert!(stderr(&o).contains("(--sampling adaptive takes one ray a point"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("the scene names"), "{}", stderr(&o));
    // The scene's own sampling: the hint says so.
    let s = dir.path().join("c.toml");
    let text = std::fs::read_to_string(root().join("scenes/whitted.toml")).unwrap();
    std::fs::write(&s, text.replace("samples = 1", "samples = 1\nsampling = \"corners\"")).unwrap();
    let o = glint(&["render", "c.toml", "--samples", "4", "-o", "x.png"], dir.path());
    assert!(
        stderr(&o).contains("the scene names its sampling, \"corners\": add --sampling stratified"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn explain_and_check_take_what_render_takes_and_refuse_what_they_do_not_write() {
    let dir = tempfile::tempdir().unwrap();
    for flag in [&["-o", "x.png"][..], &["--stats-json", "s.json"], &["--no-overwrite"]] {
        let mut args = vec!["explain", "--pixel", "1,1"];
        args.extend_from_slice(flag);
        let o = glint(&args, dir.path());
        assert_eq!(o.status.code(), Some(1), "{flag:?}");
        assert!(stderr(&o).contains("is for glint render; explain writes no files"), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // check with --set: what would be rendered is what is checked.
    let o = glint(&["check", "--set", "image.width=0"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stderr(&o).contains("image width must be between 1 and 65536"), "{}", stderr(&o));
    let o = glint(&["check", "--set", "image.width=100", "--samples", "4"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("image: 100x480, 4 samples, stratified sampling"), "{}", stdout(&o));
    let o = glint(&["check", &orbit(), "--frame", "5"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_projection_switches_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "render",
        "--set",
        "camera.projection=\"orthographic\"",
        "--set",
        "camera.ortho_height=4",
        "--width",
        "16",
        "--height",
        "12",
        "-o",
        "o.png",
        "--quiet",
    ];
    let o = glint(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    // And back, on a file that says orthographic: a fov is then needed, and taken.
    let text = std::fs::read_to_string(root().join("scenes/whitted.toml")).unwrap();
    let text = text.replace("fov = ", "projection = \"orthographic\"\northo_height = 4.0\n# fov = ");
    std::fs::write(dir.path().join("o.toml"), text).unwrap();
    let o = glint(
        &[
            "render",
            "o.toml",
            "--set",
            "camera.projection=\"perspective\"",
            "--set",
            "camera.fov=40",
            "--width",
            "16",
            "--height",
            "12",
            "-o",
            "p.png",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bench_takes_the_short_names_the_tables_use() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(
        &["bench", "--runs", "1", "--scenes", "tetra,teapot", "--json", "b.json", "--quiet"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("b.json")).unwrap()).unwrap();
    let names: Vec<&str> =
        b["scenes"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["teapot_12", "tetra_std"]);
    let o = glint(&["bench", "--scenes", "teapo"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("the scenes: balls, gears, mount, rings, teapot, tetra, tree"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn version_names_the_commit() {
    let o = glint(&["--version"], Path::new("."));
    let out = stdout(&o);
    assert!(out.starts_with(&format!("glint {}", env!("CARGO_PKG_VERSION"))), "{out}");
    if let Some(commit) = option_env!("GLINT_COMMIT") {
        assert!(out.contains(&format!("(commit {commit})")), "{out}");
    }
}
