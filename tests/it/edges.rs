//! The rough edges a new user hits: malformed arguments, late or silent errors, surprising
//! outputs, files that are not what they claim. Each test fails on the behaviour it replaced.

use crate::run::{glint, glint_within, root, stderr};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn glint_env(args: &[&str], cwd: &Path, env: (&str, &str)) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(cwd).env(env.0, env.1).output().unwrap()
}

const CAMERA: &str = "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n";

fn scene(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, format!("{CAMERA}{body}")).unwrap();
    p
}

#[test]
fn every_malformed_argument_exits_2_with_clap_s_message() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--tonemap", "foo"][..],
        &["--crop", "1,2"],
        &["--crop", "5,5,0,4"],
        &["--tile", "x/4"],
        &["--tile", "5/4"],
        &["--tile", "1/0"],
        &["--exposure", "nan"],
        &["--exposure", "inf"],
        &["--exposure", "abc"],
        &["--threads", "0"],
        &["--width", "abc"],
        &["--aov", "bogus"],
        &["--layer", "nosuch"],
    ] {
        let mut all = vec!["render"];
        all.extend_from_slice(args);
        let o = glint(&all, dir.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("error: invalid value"), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--help"), "{args:?}: {}", stderr(&o));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_misspelt_layer_gets_the_closest_name() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "--aov", "difuse"], dir.path());
    assert!(stderr(&o).contains("unknown layer \"difuse\" (did you mean \"diffuse\"?)"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("albedo"), "the whole list instead of one name: {}", stderr(&o));
    let s = scene(dir.path(), "a.toml", "[image]\naov = [\"difuse\"]\n");
    let o = glint(&["render", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("(did you mean \"diffuse\"?)"), "{}", stderr(&o));
}

#[test]
fn every_unknown_key_is_reported_and_errors_come_in_file_order() {
    let dir = tempfile::tempdir().unwrap();
    let body = "[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nraduis = 1.0\n";
    let s = dir.path().join("k.toml");
    std::fs::write(
        &s,
        format!("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfvo = 40.0\n{body}"),
    )
    .unwrap();
    let err = stderr(&glint(&["render", s.to_str().unwrap()], dir.path()));
    let located: Vec<&str> =
        err.lines().filter(|l| l.starts_with("k.toml:") || l.contains("/k.toml:")).collect();
    assert_eq!(located.len(), 2, "{err}");
    assert!(located[0].contains(":4:1: unknown key `fvo` (did you mean `fov`?)"), "{err}");
    assert!(located[1].contains(":7:1: unknown key `raduis` (did you mean `radius`?)"), "{err}");
    // Validation errors of different kinds (a sphere's before a material's in the file): in
    // line order, not in the order the checks run.
    let s = scene(
        dir.path(),
        "v.toml",
        "[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = -1.0\n[material.m]\nkd = [0.0, -1.0, 0.0]\n",
    );
    let err = stderr(&glint(&["render", s.to_str().unwrap()], dir.path()));
    let lines: Vec<usize> = err
        .lines()
        .filter_map(|l| l.split_once("v.toml:").and_then(|(_, r)| r.split(':').next()?.parse().ok()))
        .collect();
    assert_eq!(lines, [7, 9], "{err}");
}

#[test]
fn outputs_are_checked_before_the_first_ray() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    for (args, want) in [
        (&["-o", "nodir/a.png"][..], "nodir/a.png: cannot write: there is no folder nodir"),
        (&["-o", "sub.png", "-o", "sub"], "sub: unknown output format"),
        (&["-o", "a.png", "--stats-json", "nodir/s.json"], "nodir/s.json: cannot write: there is no folder"),
        (&["-o", "a.png", "-o", "./a.png"], "named twice as an output"),
        (&["--layer", "light7"], "layer \"light7\" asked for, but the scene has 2 lights"),
        (&["--aov", "light3", "-o", "a.exr"], "layer \"light3\" asked for, but the scene has 2 lights"),
    ] {
        let mut all = vec!["render", "--width", "64", "--height", "48"];
        all.extend_from_slice(args);
        let o = glint(&all, dir.path());
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        // Refused before the render: no summary of rays traced, nothing written.
        assert!(!stderr(&o).contains("Mrays/s"), "{args:?} rendered first: {}", stderr(&o));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "{args:?} wrote something");
    }
    // A folder named as an output.
    let o = glint(&["render", "-o", "sub/"], dir.path());
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn the_stats_file_is_an_output_too() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("gone")).unwrap();
    // The stats folder exists when checked; still, stats and images go in together: here both.
    let o = glint(
        &[
            "render",
            "--width",
            "16",
            "--height",
            "12",
            "-o",
            "ok.png",
            "--stats-json",
            "gone/s.json",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("ok.png").exists() && dir.path().join("gone/s.json").exists());
    let o = glint(&["render", "-o", "new.png", "--stats-json", "nodir/s.json"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(!dir.path().join("new.png").exists(), "an image written without its stats");
}

#[test]
fn a_light_layer_holds_that_light_alone() {
    use glint::aov::AovSet;
    let (s, mut settings, _) = glint::scene::load(glint::scene::Input::Default, &Default::default()).unwrap();
    (settings.width, settings.height) = (8, 6);
    settings.layers = AovSet::parse_list("light1").unwrap();
    let (film, _) = glint::render::render(&s, &settings, None).unwrap();
    let names: Vec<&str> = film.layers.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["light1"]);
    assert!(AovSet::parse_list("light3").unwrap().check_lights(2).is_err());
    assert!(AovSet::parse_list("light2,lights").unwrap().check_lights(2).is_ok());
}

#[test]
fn a_depth_png_spans_the_nearest_to_the_farthest_hit() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "--width", "64", "--height", "48", "--layer", "Z", "-o", "z.png"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(dir.path().join("z.png")).unwrap().to_rgb8();
    let values: Vec<u8> = img.pixels().map(|p| p[0]).collect();
    // The nearest hit is white, the sky (no hit) black, and the floor runs between.
    assert_eq!(values.iter().max(), Some(&255));
    assert_eq!(img.get_pixel(0, 0)[0], 0, "the sky");
    let between = values.iter().filter(|&&v| v > 20 && v < 235).count();
    assert!(between > 200, "only {between} pixels between near and far");
}

#[test]
fn scenes_are_known_by_their_extension() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "scene.txt", "");
    let o = glint(&["render", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("scenes are known by their extension (.toml, .nff, .obj, .ply, .gltf, .glb)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_named_mtl_must_exist_and_stay_inside_a_restricted_folder() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("inner");
    std::fs::create_dir(&inner).unwrap();
    std::fs::write(inner.join("t.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(dir.path().join("out.mtl"), "newmtl m\nKd 1 0 0\n").unwrap();
    let o = glint(&["render", "inner/t.obj", "--mtl", "nothere.mtl", "-o", "a.png"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothere.mtl"), "{}", stderr(&o));
    let o =
        glint(&["render", "inner/t.obj", "--mtl", "out.mtl", "--restrict-paths", "-o", "a.png"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("outside the scene's folder"), "{}", stderr(&o));
    assert!(!dir.path().join("a.png").exists());
    // A scene's own mtl key names a file it needs, as its mesh file is.
    let s = scene(&inner, "m.toml", "[[mesh]]\nfile = \"t.obj\"\nmtl = \"gone.mtl\"\n");
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(":7:7: cannot read MTL \"gone.mtl\""), "{}", stderr(&o));
}

#[test]
fn the_command_line_and_the_file_follow_one_sampling_rule() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(
        &["render", "--set", "image.sampling=\"corners\"", "--samples", "4", "-o", "a.png"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("sampling \"corners\" takes one ray per point: samples must be 1, not 4"));
    // Without a sampling of the scene's own, --samples picks stratified, as documented.
    let o =
        glint(&["render", "--samples", "4", "--width", "16", "--height", "12", "-o", "b.png"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn uv_scale_takes_a_number_or_two() {
    let dir = tempfile::tempdir().unwrap();
    for (v, ok) in [("2.0", true), ("2", true), ("[2.0, 3.0]", true), ("[1.0, 2.0, 3.0]", false)] {
        let s = scene(dir.path(), "u.toml", &format!("[material.m]\nuv_scale = {v}\n"));
        let o = glint(&["check", s.to_str().unwrap()], dir.path());
        assert_eq!(o.status.success(), ok, "uv_scale = {v}: {}", stderr(&o));
    }
}

#[test]
fn check_counts_instances_and_says_one_in_the_singular() {
    let o = glint(&["check", "scenes/spot.toml"], &root());
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("instances: 2 instances of 1 mesh"), "{out}");
    // The cows stand above the floor: the bounds reach above y = 1.
    let bounds = out.lines().find(|l| l.contains("bounds:")).unwrap();
    let top_y: f32 = bounds.rsplit(", ").nth(1).unwrap().parse().unwrap();
    assert!(top_y > 1.0, "{bounds}");
    let nodes: usize =
        out.lines().find_map(|l| l.trim().strip_prefix("BVH nodes: ")).unwrap().parse().unwrap();
    assert!(nodes > 100, "{out}");
    let o = glint(&["check", "scenes/whitted.toml"], &root());
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("1 sample,") && out.contains("2 spheres") && !out.contains("sample(s)"), "{out}");
}

#[test]
fn merge_refusals_are_in_words() {
    let dir = tempfile::tempdir().unwrap();
    for (name, w) in [("a.exr", "16"), ("b.exr", "20")] {
        let o = glint(
            &["render", "--width", w, "--height", "12", "--tile", "0/2", "-o", name, "--quiet"],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = glint(&["merge", "a.exr", "b.exr", "-o", "full.exr"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("display window is 0,0 to 20x12, the first part's 0,0 to 16x12"), "{err}");
    assert!(!err.contains("IntegerBounds") && !err.contains("Vec2"), "{err}");
}

#[test]
fn the_memory_refusal_states_its_rule_and_a_bad_cap_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint_env(&["render", "-o", "a.png"], dir.path(), ("GLINT_MAX_MEMORY", "5M"));
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.starts_with("glint: "), "{err}");
    assert!(err.contains("90% of the 5.0 MiB of memory available"), "{err}");
    let o = glint_env(&["render", "-o", "a.png"], dir.path(), ("GLINT_MAX_MEMORY", "lots"));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("GLINT_MAX_MEMORY is \"lots\""), "{}", stderr(&o));
    assert!(!dir.path().join("a.png").exists());
}

#[test]
fn files_that_are_not_regular_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.obj");
    let made = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    let mut cases = vec![("[[mesh]]\nfile = \"/dev/zero\"\n", "/dev/zero")];
    if made {
        cases.push(("[[mesh]]\nfile = \"pipe.obj\"\n", "pipe.obj"));
    }
    for (body, what) in cases {
        let s = scene(dir.path(), "f.toml", body);
        for extra in [&[][..], &["--restrict-paths"]] {
            let mut args = vec!["check", s.to_str().unwrap()];
            args.extend_from_slice(extra);
            let o = glint_within(&args, dir.path(), Duration::from_secs(10));
            assert_eq!(o.status.code(), Some(1), "{what}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(
                err.contains("not a regular file") || err.contains("--restrict-paths forbids"),
                "{what}: {err}"
            );
        }
    }
    if made {
        let o = glint_within(&["render", "pipe.obj"], dir.path(), Duration::from_secs(10));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    }
}

#[test]
fn long_values_are_quoted_short_and_cost_little() {
    let dir = tempfile::tempdir().unwrap();
    let name = "x".repeat(5_000_000);
    let s = scene(dir.path(), "l.toml", &format!("[material.red]\nkd = [1.0, 0.0, 0.0]\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"{name}\"\n"));
    let t0 = Instant::now();
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    let took = t0.elapsed();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.len() < 1000, "a message of {} bytes", err.len());
    assert!(err.contains("(5000000 characters)"), "{err}");
    // Generous for a loaded 2-core machine; the quadratic search took seconds.
    assert!(took < Duration::from_secs(5), "{took:?}");
}

#[test]
fn the_terminal_bar_starts_from_nothing_done() {
    // `script` (util-linux) gives the render a terminal.
    let s = Command::new("script").arg("--version").output().expect("script (util-linux) is on the PATH");
    assert!(s.status.success());
    let dir = tempfile::tempdir().unwrap();
    let cmd =
        format!("{} render --width 1200 --height 900 --samples 4 -o p.png", env!("CARGO_BIN_EXE_glint"));
    let o =
        Command::new("script").args(["-qec", &cmd, "/dev/null"]).current_dir(dir.path()).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let shown: Vec<u32> = text
        .split(['\r', '\n'])
        .filter_map(|frame| {
            let (before, _) = frame.split_once("% ")?;
            before.rsplit(' ').next()?.trim().parse().ok()
        })
        .collect();
    if shown.is_empty() {
        return; // the render finished before a frame was drawn
    }
    assert!(shown[0] < 100, "the first frame reads {}%: {shown:?}", shown[0]);
    assert!(shown.windows(2).all(|w| w[0] <= w[1]), "{shown:?}");
    // The rate is of the work done since the render began, from the first frame on: rays counted
    // before the display first looked, over the time since, read thousands of Mrays/s. A 2-core
    // machine traces far fewer than 1000 million rays a second.
    let rates: Vec<f64> = text
        .split(['\r', '\n'])
        .filter_map(|frame| frame.split_once(" Mrays/s")?.0.rsplit(' ').next()?.parse().ok())
        .collect();
    assert!(rates.iter().all(|&r| r < 1000.0), "{rates:?}");
}

#[test]
fn the_scene_reference_and_the_example_hold_the_same_keys() {
    let reference = std::fs::read_to_string(root().join("docs/scene-format.md")).unwrap();
    let start = reference.find("```toml\n").unwrap() + 8;
    let block = &reference[start..start + reference[start..].find("```").unwrap()];
    let keys = |text: &str| {
        let mut out: Vec<String> = text
            .lines()
            .filter_map(|l| {
                let l = l.trim_start().trim_start_matches("# ").trim_start();
                if l.starts_with('[') {
                    return Some(l.split(']').next()?.trim_start_matches('[').to_string());
                }
                let (k, _) = l.split_once(" = ")?;
                (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
                    .then(|| k.to_string())
            })
            .collect();
        out.sort();
        out.dedup();
        out
    };
    let want = keys(block);
    let example = std::fs::read_to_string(root().join("scenes/example.toml")).unwrap();
    let have = keys(&example);
    for k in [
        "sampling",
        "hither",
        "angle",
        "projection",
        "ortho_height",
        "aperture",
        "focus_distance",
        "highlight",
        "kd_texture",
        "uv_scale",
        "checker",
        "inside_only",
        "normals",
        "uv",
        "mtl",
        "spot_light",
        "area_light",
        "cylinder",
        "cone",
        "polygon",
        "quad",
        "aov",
        "gltf",
        "use_camera",
        "use_lights",
    ] {
        assert!(want.contains(&k.to_string()), "the reference lacks {k}");
    }
    let missing: Vec<&String> = want.iter().filter(|k| !have.contains(k)).collect();
    assert!(missing.is_empty(), "scenes/example.toml lacks {missing:?}");
}

#[test]
fn the_spd_figures_the_readme_gives_are_what_glint_counts() {
    let spd = root().join("scenes/spd");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for s in ["rings_std", "gears_std"] {
        let row =
            readme.lines().find(|l| l.starts_with(&format!("| {s} |"))).unwrap_or_else(|| panic!("{s}"));
        let cells: Vec<u64> = row.split('|').filter_map(|c| c.trim().replace(',', "").parse().ok()).collect();
        let nff = spd.join(format!("{s}.nff"));
        let o = glint(
            &["render", nff.to_str().unwrap(), "-o", "x.png", "--stats-json", "s.json", "--quiet"],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
        let p = &j["primitives"];
        let prims =
            p["spheres"].as_u64().unwrap() + p["triangles"].as_u64().unwrap() + p["cones"].as_u64().unwrap();
        let r = &j["rays"];
        let want = [
            prims,
            r["primary"].as_u64().unwrap(),
            r["reflected"].as_u64().unwrap(),
            r["refracted"].as_u64().unwrap(),
            r["shadow"].as_u64().unwrap(),
        ];
        assert_eq!(cells, want, "{row}");
    }
}

#[test]
fn the_reference_says_what_the_reader_does() {
    let reference = std::fs::read_to_string(root().join("docs/scene-format.md")).unwrap();
    // A cylinder of radius 0 is refused, and the reference says so.
    let line =
        reference.lines().skip_while(|l| !l.starts_with("[[cylinder]]")).find(|l| l.starts_with("radius"));
    assert!(line.is_some_and(|l| l.contains("> 0")), "{line:?}");
    let dir = tempfile::tempdir().unwrap();
    let s = scene(
        dir.path(),
        "c.toml",
        "[[cylinder]]\nbase = [0.0, 0.0, 0.0]\napex = [0.0, 1.0, 0.0]\nradius = 0.0\n",
    );
    assert_eq!(glint(&["check", s.to_str().unwrap()], dir.path()).status.code(), Some(1));
    // A mesh's materials are said once: its MTL's unless `material` is given.
    assert!(!reference.contains("MTL files are not read"));
    assert!(reference.contains("`material` key for every face, else its MTL's"));
}

#[test]
fn merge_refuses_a_part_that_is_not_a_regular_file() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("part.exr");
    assert!(Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()), "mkfifo");
    let o = glint_within(&["merge", "part.exr", "-o", "full.exr"], dir.path(), Duration::from_secs(10));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("part.exr: not a regular file"), "{}", stderr(&o));
}

#[test]
fn every_kind_of_error_comes_in_one_run_in_file_order() {
    // A bad value, a wrong type, a misspelt key, an unknown name and a bad animation key: once
    // each, in the order of the file, the misspelt key's missing value no error of its own.
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("all.toml");
    std::fs::write(
        &s,
        "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n\
         [material.red]\nkd = [1.0, -1.0, 0.0]\nks = \"shiny\"\n\
         [[sphere]]\ncenter = [0.0, 0.0, 0.0]\nraduis = 1.0\nmaterial = \"red\"\n\
         [[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"rde\"\n\
         [animation]\nframes = 4\n[[animation.key]]\npath = \"camera.fvo\"\nframe = 0\nvalue = 1.0\n",
    )
    .unwrap();
    let o = glint(&["check", s.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    let located: Vec<&str> = err.lines().filter(|l| l.contains("all.toml:")).collect();
    let want = [
        ":6:6: material \"red\": kd must not be negative",
        ":7:6: expected a number or an array of three numbers, not \"shiny\"",
        ":10:1: unknown key `raduis` (did you mean `radius`?)",
        ":15:12: unknown material \"rde\" (did you mean \"red\"?)",
        ":19:8: animation key: unknown key `fvo` (did you mean `fov`?)",
    ];
    assert_eq!(located.len(), want.len(), "{err}");
    for (line, w) in located.iter().zip(want) {
        assert!(line.contains(w), "{w}: {err}");
    }
}
