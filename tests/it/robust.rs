//! Robustness of the renderer itself: bounded recursion, non-finite values, resources
//! checked before they are spent, hostile text, degenerate geometry, outputs that survive a kill,
//! and `--restrict-paths`.

use glint::render::render;
use glint::scene::{self, Files};
use std::path::Path;
use std::process::{Command, Output};

fn glint(args: &[&str], cwd: &Path, env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glint"));
    c.args(args).current_dir(cwd);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run glint")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn load(text: &str) -> Result<(scene::Scene, scene::RenderSettings), scene::SceneError> {
    glint::scene::load(glint::scene::Input::toml(text, "test.toml", Path::new(".")), &Default::default())
        .map(|(s, settings, _)| (s, settings))
}

const CAMERA: &str = "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov = 20\n";

/// Two perfect mirrors (kr = 1, nothing else) face each other with the camera between them: every
/// eye ray bounces between them for ever. With max_depth = 10^6 the tree is capped at
/// MAX_DEPTH levels, with a warning, and each pixel casts exactly MAX_DEPTH reflected rays.
#[test]
fn facing_mirrors_at_a_million_levels_are_capped() {
    let text = format!(
        "[image]\nwidth = 8\nheight = 8\nmax_depth = 1000000\n{CAMERA}\
         [material.mirror]\nkd = [0, 0, 0]\nka = [0, 0, 0]\nkr = 1\n\
         [[quad]]\ncorner = [-1000, -1000, -1]\nedge1 = [2000, 0, 0]\nedge2 = [0, 2000, 0]\nmaterial = \"mirror\"\n\
         [[quad]]\ncorner = [-1000, -1000, 1]\nedge1 = [0, 2000, 0]\nedge2 = [2000, 0, 0]\nmaterial = \"mirror\"\n"
    );
    let input = scene::Input::toml(&text, "test.toml", Path::new("."));
    let (s, settings, report) = scene::load(input, &Default::default()).unwrap();
    assert_eq!(settings.max_depth, glint::limits::MAX_DEPTH);
    assert!(
        report.warnings.iter().any(|w| w.contains("test.toml:4:13") && w.contains("capped at 256")),
        "{:?}",
        report.warnings
    );
    let (_, counts) = render(&s, &settings, None).unwrap();
    assert_eq!(counts.primary, 64);
    assert_eq!(counts.reflected, 64 * glint::limits::MAX_DEPTH as u64);
}

/// The CLI's --max-depth is capped the same way, with a warning.
#[test]
fn cli_max_depth_is_capped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(
        &["render", "--max-depth", "1000000", "--width", "4", "--height", "4", "-o", "x.png"],
        dir.path(),
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("max_depth 1000000 is more than glint traces: capped at 256"),
        "{}",
        stderr(&o)
    );
}

/// A light whose intensity is infinite (only a program can make one: the readers refuse it)
/// makes every lit pixel infinite: those are written black and counted, as pbrt-v4 does; with
/// each pixel the mean of its corners too (the SPD procedure), also where the quad covers only
/// the right two columns of corners: the pixels with a corner on it are black, the others keep
/// the background.
#[test]
fn non_finite_pixels_are_black_and_counted() {
    for (sampling, quad_x, bad) in [("centre", -10.0, 16), ("corners", -10.0, 16), ("corners", 0.2, 8)] {
        let text = format!(
            "[image]\nwidth = 4\nheight = 4\nsampling = \"{sampling}\"\nbackground = [0.25, 0.5, 1]\n\
             {CAMERA}[material.m]\nkd = [0.5, 0.5, 0.5]\n\
             [[directional_light]]\ndirection = [0, 0, -1]\nintensity = [1, 1, 1]\n\
             [[quad]]\ncorner = [{quad_x}, -10, -5]\nedge1 = [20, 0, 0]\nedge2 = [0, 20, 0]\nmaterial = \"m\"\n"
        );
        let (mut s, settings) = load(&text).unwrap();
        if let glint::light::Light::Directional { intensity, .. } = &mut s.lights[0] {
            *intensity = glint::color::Rgb::splat(f32::INFINITY);
        }
        let (film, counts) = render(&s, &settings, None).unwrap();
        assert_eq!(counts.nonfinite_pixels, bad, "{sampling}, quad from x = {quad_x}");
        assert!(film.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
        let black = film.pixels.iter().filter(|p| p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0).count();
        assert_eq!(black, bad as usize, "{sampling}, quad from x = {quad_x}");
        let sky = film.pixels.iter().filter(|p| *p == &[0.25, 0.5, 1.0, 0.0]).count();
        assert_eq!(sky, 16 - bad as usize, "{sampling}, quad from x = {quad_x}");
        if bad == 8 {
            // Alpha is the share of corners that hit: pixel column 2 has one column of its
            // corners on the quad.
            let alpha: Vec<f32> = film.pixels[..4].iter().map(|p| p[3]).collect();
            assert_eq!(alpha, [0.0, 0.0, 0.5, 1.0]);
        }
    }
}

/// Degenerate input that reaches the tracer (a NaN vertex, a NaN sphere, a zero-length light
/// direction) never makes a NaN ray traced or a NaN pixel: the builder drops what it can, the
/// tracer skips rays that are not finite.
#[test]
fn nan_geometry_through_the_builder_renders_finite() {
    use glam::Vec3A;
    use glint::geometry::Triangle;
    let cam = glint::camera::Camera::look_at(Vec3A::ZERO, -Vec3A::Z, Vec3A::Y, 40.0).unwrap();
    let mut b = scene::SceneBuilder::new(cam, Default::default());
    (b.settings_mut().width, b.settings_mut().height) = (8, 8);
    let m = b.default_material();
    let nan = f32::NAN;
    b.add_sphere(Vec3A::new(nan, 0.0, -3.0), 1.0, false, m);
    b.add_sphere(Vec3A::new(0.0, 0.0, -3.0), nan, false, m);
    b.add_sphere(Vec3A::new(0.0, 0.0, -3.0), 1.0, false, m);
    assert!(!b.add_triangle(Triangle::new(Vec3A::new(0.0, nan, -2.0), Vec3A::X, Vec3A::Y), None, None, m));
    b.add_light(glint::light::Light::Directional {
        direction: Vec3A::ZERO,
        intensity: glint::color::Rgb::ONE,
    });
    b.add_light(glint::light::Light::Directional { direction: -Vec3A::Z, intensity: glint::color::Rgb::ONE });
    let (s, settings, _) = b.finish();
    let (film, counts) = render(&s, &settings, None).unwrap();
    assert!(film.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(counts.primary_hits > 0, "the finite sphere is still seen");
}

/// 100000 x 100000 pixels is refused at once, before anything is allocated.
#[test]
fn absurd_image_size_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let o = glint(&["render", "--width", "100000", "--height", "100000", "-o", "x.exr"], dir.path(), &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("image width must be between 1 and 65536 pixels, not 100000"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("x.exr").exists());
}

/// An image within the static limits whose film does not fit the memory available (here capped
/// by GLINT_MAX_MEMORY, as a shared service would) is refused before the render starts.
#[test]
fn film_beyond_available_memory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["render", "--width", "8192", "--height", "8192", "--aov", "all", "-o", "x.exr"];
    let o = glint(&args, dir.path(), &[("GLINT_MAX_MEMORY", "256M")]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("a film of 8192 x 8192 pixels")
            && e.contains(
                "more than the 230.4 MiB glint allows itself (90% of the 256.0 MiB of memory available"
            ),
        "{e}"
    );
    assert!(!dir.path().join("x.exr").exists());
}

/// A mesh whose text would need more memory than there is is refused before it is read.
#[test]
fn mesh_beyond_available_memory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".repeat(30_000);
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let o = glint(&["check", "m.obj"], dir.path(), &[("GLINT_MAX_MEMORY", "1M")]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("a mesh of") && stderr(&o).contains("(90% of the 1.0 MiB of memory available"),
        "{}",
        stderr(&o)
    );
}

/// Every prefix of a real scene (a file cut off anywhere) gives a scene or an error, never a
/// panic; a byte-order mark and CRLF line ends change nothing.
#[test]
fn truncated_bom_and_crlf_scenes() {
    let text = include_str!("../../scenes/whitted.toml");
    let mut cut = 0;
    for i in (0..text.len()).filter(|&i| text.is_char_boundary(i)) {
        if load(&text[..i]).is_err() {
            cut += 1;
        }
    }
    assert!(cut > 0);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("lf.toml"), text).unwrap();
    std::fs::write(dir.path().join("crlf.toml"), format!("\u{feff}{}", text.replace('\n', "\r\n"))).unwrap();
    let (a, settings, _) =
        glint::scene::load(glint::scene::Input::Path(&dir.path().join("lf.toml")), &Default::default())
            .unwrap();
    let (b, _, _) =
        glint::scene::load(glint::scene::Input::Path(&dir.path().join("crlf.toml")), &Default::default())
            .unwrap();
    let fa = render(&a, &settings, None).unwrap().0;
    let fb = render(&b, &settings, None).unwrap().0;
    assert!(fa.pixels == fb.pixels);

    let nff = include_str!("../../scenes/spd_mini.nff");
    for i in (0..nff.len()).filter(|&i| nff.is_char_boundary(i)) {
        let _ = glint::scene::load(glint::scene::Input::nff(&nff[..i], "cut.nff"), &Default::default());
    }
    let crlf = format!("\u{feff}{}", nff.replace('\n', "\r\n"));
    std::fs::write(dir.path().join("crlf.nff"), crlf).unwrap();
    assert!(glint::scene::load(glint::scene::Input::Path(&dir.path().join("crlf.nff")), &Default::default())
        .is_ok());
}

/// Random bytes, numbers beyond f32, 20000-deep nesting and 20000 materials.
#[test]
fn hostile_text() {
    // A fixed pseudo-random stream (xorshift), so that a failure can be replayed.
    let mut x = 0x9E3779B97F4A7C15u64;
    let mut bytes = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x as u8
    };
    for _ in 0..200 {
        let data: Vec<u8> = (0..512).map(|_| bytes()).collect();
        let text = String::from_utf8_lossy(&data);
        let _ = load(&text);
        let _ = glint::scene::load(glint::scene::Input::nff(&text, "r.nff"), &Default::default());
        let files = Files::memory_only().with_file("/r/m.obj", data.clone());
        let _ = glint::scene::load(
            glint::scene::Input::Path(Path::new("/r/m.obj")),
            &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
        );
    }

    let e =
        load(&format!("{CAMERA}[[sphere]]\ncenter = [0, 0, -3]\nradius = 1e39\n")).err().unwrap().to_string();
    assert!(e.starts_with("test.toml:7:10:"), "{e}");
    let e = glint::scene::load(
        glint::scene::Input::nff(
            "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 8\ns 0 0 0 1e39\n",
            "n.nff",
        ),
        &Default::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.starts_with("n.nff:8:9:") && e.contains("finite"), "{e}");

    let deep = format!("a = {}{}", "[".repeat(20_000), "]".repeat(20_000));
    let e = load(&deep).err().unwrap().to_string();
    assert!(e.starts_with("test.toml:1:") && e.contains("recursion limit"), "{e}");
    assert!(e.len() < 1000, "the snippet of a 40000-character line is cut to a window");

    let mut many = format!("{CAMERA}[[point_light]]\nposition = [0, 0, 0]\nintensity = [1, 1, 1]\n");
    for i in 0..20_000 {
        many.push_str(&format!("[material.m{i}]\nkd = [0.5, 0.5, 0.5]\n"));
    }
    many.push_str("[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"m19999\"\n");
    let (s, _) = load(&many).unwrap();
    assert!(s.materials.len() >= 20_000);
}

/// Degenerate OBJ input: zero-area and NaN triangles dropped and counted, point and line
/// elements dropped with a counted warning, an index that names no vertex rejected with its line
/// and column.
#[test]
fn degenerate_obj_geometry() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv nan 0 0\n\
               f 1 2 3\nf 1 2 4\nf 1 2 5\np 1\nl 1 2\nl 2 3\n";
    let files = Files::memory_only().with_file("/d/m.obj", obj);
    let (s, _settings, report) = glint::scene::load(
        glint::scene::Input::Path(Path::new("/d/m.obj")),
        &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
    )
    .unwrap();
    assert_eq!(s.shapes().len(), 1, "the collinear and the NaN triangle are dropped");
    let w = report.warnings.join("\n");
    assert!(w.contains("dropped 2 degenerate triangle(s)"), "{w}");
    assert!(w.contains("dropped 1 point and 2 line element(s)"), "{w}");
    // A polyline of three points is a line too, not a triangle (tobj reads `l` as it reads `f`).
    let poly = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nl 1 2 4\n";
    let files = Files::memory_only().with_file("/d/l.obj", poly);
    let (s, _settings, report) = glint::scene::load(
        glint::scene::Input::Path(Path::new("/d/l.obj")),
        &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
    )
    .unwrap();
    assert_eq!(s.shapes().len(), 1, "the polyline became a triangle");
    assert!(report.warnings.join("\n").contains("dropped 0 point and 1 line element(s)"));

    let bad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2  7\n";
    let files = Files::memory_only().with_file("/d/b.obj", bad);
    let e = glint::scene::load(
        glint::scene::Input::Path(Path::new("/d/b.obj")),
        &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("/d/b.obj:5:8: face vertex index out of bounds"), "{e}");
    let rel = "v 0 0 0\nf -1 -2 -3\nv 1 0 0\nv 0 1 0\n";
    let files = Files::memory_only().with_file("/d/r.obj", rel);
    let e = glint::scene::load(
        glint::scene::Input::Path(Path::new("/d/r.obj")),
        &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("/d/r.obj:2:"), "{e}");
}

/// tobj panics on some MTL input; glint expands what it knows (one-component colours) and turns
/// any other panic into an error instead of a crash.
#[test]
fn mtl_that_would_panic_tobj_is_an_error_or_read() {
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
    for mtl in ["newmtl a\nKs 0.5\n", "newmtl a\nKd 1 2\n", "newmtl a\nKa\n", "newmtl\nNs x\n"] {
        let files = Files::memory_only().with_file("/p/m.obj", obj).with_file("/p/m.mtl", mtl);
        let _ = glint::scene::load(
            glint::scene::Input::Path(Path::new("/p/m.obj")),
            &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
        );
    }
}

/// SIGKILL in the middle of writing a large EXR: the previous file is intact, and the temporary
/// file the killed process left is removed by the next run that writes there.
#[test]
fn sigkill_while_writing_leaves_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.exr");
    let o = glint(&["render", "--width", "16", "--height", "16", "-o", "big.exr"], dir.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(&out).unwrap();

    // A render that is quick but whose EXR (every layer, 1024 x 1024: 70 MB) takes a while to write.
    let args = ["render", "--width", "1024", "--height", "1024", "--aov", "all", "-o", "big.exr", "--quiet"];
    let mut child =
        Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir.path()).spawn().unwrap();
    let tmp_seen = loop {
        let tmp = std::fs::read_dir(dir.path()).unwrap().flatten().find(|e| {
            e.file_name().to_string_lossy().ends_with(".tmp")
                && e.metadata().map(|m| m.len() > 0).unwrap_or(false)
        });
        if let Some(t) = tmp {
            break Some(t.path());
        }
        if child.try_wait().unwrap().is_some() {
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let tmp = tmp_seen.expect("the write was caught in progress");
    let k = Command::new("kill").args(["-KILL", &child.id().to_string()]).status().unwrap();
    assert!(k.success());
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert_eq!(std::fs::read(&out).unwrap(), before, "the previous file is intact");
    assert!(tmp.exists(), "SIGKILL leaves the temporary file behind");

    let o = glint(&["render", "--width", "16", "--height", "16", "-o", "big.exr"], dir.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "stray temporary files: {left:?}");
}

/// `--restrict-paths` confines meshes, MTL files and textures to the scene's folder: absolute
/// paths, `..` escapes and symbolic links out are errors that name the line; inside is fine.
#[test]
fn restrict_paths() {
    let root = tempfile::tempdir().unwrap();
    let scene_dir = root.path().join("scene");
    std::fs::create_dir_all(scene_dir.join("models")).unwrap();
    let tri = "v 0 0 -3\nv 1 0 -3\nv 0 1 -3\nvt 0 0\nvt 1 0\nvt 0 1\n";
    std::fs::write(root.path().join("outside.obj"), format!("{tri}f 1 2 3\n")).unwrap();
    std::fs::write(root.path().join("outside.mtl"), "newmtl a\nKd 1 0 0\n").unwrap();
    std::fs::write(scene_dir.join("models/in.obj"), format!("mtllib in.mtl\n{tri}usemtl a\nf 1/1 2/2 3/3\n"))
        .unwrap();
    std::fs::write(scene_dir.join("models/in.mtl"), "newmtl a\nKd 1 0 0\nillum 1\nmap_Kd ../tex.png\n")
        .unwrap();
    image::RgbImage::from_pixel(2, 2, image::Rgb([200, 100, 50])).save(scene_dir.join("tex.png")).unwrap();
    std::fs::write(scene_dir.join("models/esc.obj"), format!("mtllib ../../outside.mtl\n{tri}f 1 2 3\n"))
        .unwrap();
    std::fs::write(scene_dir.join("models/tex_esc.mtl"), "newmtl a\nKd 1 0 0\n\nmap_Kd ../../t.png\n")
        .unwrap();
    std::fs::write(
        scene_dir.join("models/tex_esc.obj"),
        format!("mtllib tex_esc.mtl\n{tri}usemtl a\nf 1 2 3\n"),
    )
    .unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(root.path().join("outside.obj"), scene_dir.join("models/link.obj")).unwrap();

    let cam = "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov = 40\n";
    let abs = root.path().join("outside.obj");
    let cases: Vec<(&str, String, &str)> = vec![
        ("inside.toml", "[[mesh]]\nfile = \"models/in.obj\"\n".into(), ""),
        ("abs.toml", format!("[[mesh]]\nfile = \"{}\"\n", abs.display()), "abs.toml:7:8:"),
        ("dotdot.toml", "[[mesh]]\nfile = \"models/../../outside.obj\"\n".into(), "dotdot.toml:7:8:"),
        ("mtl.toml", "[[mesh]]\nfile = \"models/esc.obj\"\n".into(), "esc.obj:1: mtllib"),
        ("tex.toml", "[[mesh]]\nfile = \"models/tex_esc.obj\"\n".into(), "tex_esc.mtl:4: map_Kd"),
        #[cfg(unix)]
        ("link.toml", "[[mesh]]\nfile = \"models/link.obj\"\n".into(), "symbolic link"),
    ];
    for (name, body, expect) in &cases {
        std::fs::write(scene_dir.join(name), format!("{cam}\n{body}")).unwrap();
        let free = glint(&["check", name], &scene_dir, &[]);
        assert!(free.status.success(), "{name} without the flag: {}", stderr(&free));
        let o = glint(&["check", "--restrict-paths", name], &scene_dir, &[]);
        if expect.is_empty() {
            assert!(o.status.success(), "{name}: {}", stderr(&o));
        } else {
            assert!(!o.status.success(), "{name} must be refused");
            assert!(
                stderr(&o).contains(expect) && stderr(&o).contains("--restrict-paths"),
                "{name}: {}",
                stderr(&o)
            );
        }
    }
}

/// Malformed OBJ statements are errors at their line and column; malformed MTL statements cost
/// only their own line (a located warning), where tobj would refuse the whole file or panic.
#[test]
fn malformed_obj_and_mtl_statements_are_located() {
    let obj = |text: &str| {
        let files = Files::memory_only().with_file("/m/x.obj", text);
        glint::scene::load(
            glint::scene::Input::Path(Path::new("/m/x.obj")),
            &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default()
    };
    assert!(obj("v 0 0 0\nv 1 0\nf 1 1 1\n").contains("/m/x.obj:2:6: position parse error"));
    assert!(obj("v 0 0 0\nv 1 0 x\n").contains("/m/x.obj:2:7: position parse error"));
    assert!(obj("v 0 0 0 0\n").contains("/m/x.obj:1:9:"));
    assert!(obj("vt\n").contains("/m/x.obj:1:3: texcoord parse error"));
    assert!(obj("vn 1\n").contains("/m/x.obj:1:5: normal parse error"));
    assert!(obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2/x 3\n").contains("/m/x.obj:4:5: face parse error"));
    assert!(obj("v 0 0 0\nf 1/1/1/1 1 1\n").contains("/m/x.obj:2:3: face parse error"));

    let mtl_warnings = |mtl: &str| {
        let o = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
        let files = Files::memory_only().with_file("/m/x.obj", o).with_file("/m/m.mtl", mtl);
        let (s, _settings, report) = glint::scene::load(
            glint::scene::Input::Path(Path::new("/m/x.obj")),
            &glint::scene::LoadOptions { mtl: None, files: Some(files.clone()), ..Default::default() },
        )
        .unwrap();
        (report.warnings.join("\n"), s.materials.iter().map(|m| m.kd.to_array()).collect::<Vec<_>>())
    };
    let (w, kd) = mtl_warnings("newmtl a\nKd 1 2\nKs 0.5\nNi\nillum 300\nKd 0.25 0.5 0.75\n");
    assert!(
        w.contains("/m/m.mtl:2: `Kd` takes one number (a grey) or three (RGB): the line is ignored"),
        "{w}"
    );
    assert!(
        w.contains("/m/m.mtl:4: `Ni` takes a number")
            && w.contains("/m/m.mtl:5: `illum` takes a whole number"),
        "{w}"
    );
    assert!(kd.contains(&[0.25, 0.5, 0.75]), "the rest of the material is read: {kd:?}");
    let (w, _) = mtl_warnings("newmtl\nKd 1 1 1\nnewmtl a\nKd 0 1 0\n\u{a0}\u{a0}\u{a0}newmtl b\n");
    assert!(w.contains("/m/m.mtl:1: `newmtl` without a name"), "{w}");
}

/// Samples cost memory too when layers are asked for: each worker holds a row of layer values per
/// sample of its pixel. 4096 samples of 100 light layers are refused under a 4 MiB cap, before any
/// ray is cast.
#[test]
fn samples_with_layers_beyond_available_memory_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\n");
    text.push_str("[image]\nwidth = 4\nheight = 4\nsamples = 4096\naov = [\"lights\"]\n");
    for _ in 0..100 {
        text.push_str("[[point_light]]\nposition = [0, 0, 5]\nintensity = [0.01, 0.01, 0.01]\n");
    }
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = glint(&["render", "s.toml", "-o", "s.exr"], dir.path(), &[("GLINT_MAX_MEMORY", "4M")]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("4096 sample(s) a pixel needs about"), "{}", stderr(&o));
    let o = glint(
        &["render", "s.toml", "-o", "s.exr", "--samples", "16"],
        dir.path(),
        &[("GLINT_MAX_MEMORY", "4M")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `glint merge` reads each part's header first: a part claiming an absurd image is refused
/// before its pixels are read or the merged image allocated.
#[test]
fn merge_refuses_a_part_of_an_absurd_image() {
    let dir = tempfile::tempdir().unwrap();
    let mut film = glint::Film::new(2, 2);
    film.display = (60_000, 60_000);
    glint::output::write(&film, &dir.path().join("part.exr"), glint::output::Format::Exr).unwrap();
    let o = glint(&["merge", "part.exr", "-o", "full.exr"], dir.path(), &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a 60000x60000 image is larger than glint renders"), "{}", stderr(&o));
    assert!(!dir.path().join("full.exr").exists());
}
