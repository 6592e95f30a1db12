//! MTL materials onto the model, row by row of the illum table, and the OBJ loader around them:
//! warnings with file and line, map options, a mesh used twice read once.

use glam::Vec3;
use glint::material::Material;
use glint::shade::Highlight;
use std::path::Path;

const MTL: &str = "\
# every illum model once
newmtl m0
Kd 0.5 0.4 0.3
illum 0
newmtl m1
Kd 0.5 0.5 0.5
Ks 0.9 0.9 0.9
illum 1
newmtl m2
Ka 0.1 0.2 0.3
Kd 0.6 0.6 0.6
Ks 0.5
Ns 77
illum 2
newmtl m3
Ks 0.3 0.4 0.5
illum 3
newmtl m4
Ks 0.2
d 0.25
illum 4
newmtl m5
Ks 0.2
illum 5
newmtl m6
Ks 0.2
Tf 1 0.5 0.5
Ni 1.33
illum 6
newmtl m7
Ks 0.2
Tr 0.6
Ni 2.4
illum 7
newmtl m8
Ks 0.2
illum 8
newmtl m9
Ks 0.2
d 0.5
illum 9
newmtl m10
Ks 0.2
illum 10
map_Kd -s 2 3 1 -o 0.5 0.25 0 -clamp on tex.png
Pr 0.5
Pm 0
Ke 0 0 0
";

fn setup(dir: &Path) {
    std::fs::write(dir.join("m.mtl"), MTL).unwrap();
    let mut obj = String::from("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
    for k in 0..=10 {
        obj += &format!("usemtl m{k}\nf 1 2 3\n");
    }
    obj += "usemtl nosuch\nf 1 2 3\n";
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let mut img = image::RgbImage::new(1, 1);
    img.put_pixel(0, 0, image::Rgb([255, 255, 255]));
    img.save(dir.join("tex.png")).unwrap();
}

/// The scene of a camera and `mesh`, with what loading it reported.
fn load_reported(dir: &Path, mesh: &str) -> glint::scene::Loaded {
    let toml = format!("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n{mesh}");
    let input = glint::scene::Input::toml(&toml, "t.toml", dir);
    glint::scene::load(input, &Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The material of the k-th face (in file order: m0 .. m10, then the unknown one).
fn mat(s: &glint::Scene, k: usize) -> &Material {
    &s.materials[s.prims[k].material as usize]
}

#[test]
fn every_illum_row_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let (s, _, report) = load_reported(dir.path(), "[[mesh]]\nfile = \"m.obj\"\n");
    let v = Vec3::splat;
    // 0: the colour is kd, unlit.
    assert!(mat(&s, 0).unlit && mat(&s, 0).kd == Vec3::new(0.5, 0.4, 0.3));
    // 1: ambient + diffuse only, whatever Ks says.
    assert_eq!((mat(&s, 1).ks, mat(&s, 1).kr, mat(&s, 1).kt), (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO));
    // 2: Ka, Kd, Ks (one number: a grey), Ns, Blinn's highlight, no rays.
    let m = mat(&s, 2);
    assert_eq!((m.ka, m.kd, m.ks, m.n), (Vec3::new(0.1, 0.2, 0.3), v(0.6), v(0.5), 77.0));
    assert_eq!((m.highlight, m.kr), (Highlight::Blinn, Vec3::ZERO));
    // 3: + reflected ray, kr = Ks.
    assert_eq!((mat(&s, 3).ks, mat(&s, 3).kr), (Vec3::new(0.3, 0.4, 0.5), Vec3::new(0.3, 0.4, 0.5)));
    // 4: as 3, kt = 1 - d.
    assert_eq!((mat(&s, 4).kr, mat(&s, 4).kt), (v(0.2), v(0.75)));
    // 5: as 3 with Fresnel.
    assert!(mat(&s, 5).fresnel && mat(&s, 5).kr == v(0.2) && mat(&s, 5).kt == Vec3::ZERO);
    // 6: + refracted ray, kt = (1 - Ks)·Tf, ior = Ni.
    let m = mat(&s, 6);
    assert_eq!((m.kr, m.kt, m.ior, m.fresnel), (v(0.2), Vec3::new(0.8, 0.4, 0.4), 1.33, false));
    // 7: as 6 with Fresnel (Tf absent: white; Tr does not enter kt).
    let m = mat(&s, 7);
    assert_eq!((m.kt, m.ior, m.fresnel), (v(0.8), 2.4, true));
    // 8, 9: as 2 and 4, with warnings; 10: as 1, with a warning.
    assert_eq!((mat(&s, 8).ks, mat(&s, 8).kr), (v(0.2), Vec3::ZERO));
    assert_eq!((mat(&s, 9).kr, mat(&s, 9).kt), (v(0.2), v(0.5)));
    assert_eq!(mat(&s, 10).ks, Vec3::ZERO);
    // map_Kd's -s and -o options are kept, the other options skipped.
    let t = mat(&s, 10).kd_texture.expect("map_Kd read");
    assert_eq!((t.scale, t.offset), ([2.0, 3.0], [0.5, 0.25]));
    // The unknown usemtl: the default material.
    assert_eq!(*mat(&s, 11), Material::default());
    let w = report.warnings.join("\n");
    for want in [
        "m.mtl:37: material \"m8\": illum 8",
        "m.mtl:41: material \"m9\": illum 9",
        "m.mtl:44: material \"m10\": illum 10",
        "m.mtl:46: `Pr` is not used by glint",
        "m.obj:27: usemtl \"nosuch\" is not in",
    ] {
        assert!(w.contains(want), "no `{want}` in:\n{w}");
    }
    // Statements of zeros lose nothing by being ignored: no warning.
    assert!(!w.contains("`Ke`") && !w.contains("`Pm`"), "{w}");
}

#[test]
fn a_missing_mtl_warns_and_the_faces_stay_visible() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a.obj"),
        "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
    )
    .unwrap();
    let (s, _, report) = load_reported(dir.path(), "[[mesh]]\nfile = \"a.obj\"\n");
    assert_eq!(*mat(&s, 0), Material::default());
    assert!(
        report.warnings.iter().any(|w| w.contains("a.obj:1: mtllib: cannot read") && w.contains("gone.mtl")),
        "{:?}",
        report.warnings
    );
}

#[test]
fn a_mesh_used_twice_is_read_once() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let two = "[[mesh]]\nfile = \"m.obj\"\n[[mesh]]\nfile = \"m.obj\"\ntranslate = [5.0, 0.0, 0.0]\n";
    let toml = format!("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n{two}");
    let input = glint::scene::Input::toml(&toml, "t.toml", dir.path());
    let (s, _settings, report) = glint::scene::load(input, &Default::default()).unwrap();
    // One mesh of 12 triangles, shared by two instances: 24 triangles rendered, 12 stored.
    assert_eq!(report.meshes_read, 1);
    assert_eq!((s.meshes.len(), s.instances.len(), s.shapes().len()), (1, 2, 0));
    assert_eq!(s.meshes[0].shapes.len(), 12);
    assert_eq!(s.primitive_counts().1, 24);
    // Materials were added once, not per entry: 11 from the MTL plus the default.
    assert_eq!(s.materials.len(), 12);
}

#[test]
fn an_instanced_mesh_renders_as_its_flattened_copies() {
    // The same scene twice: two entries of one file (instanced), and of two identical files
    // (flattened into the scene's BVH). Rotated, scaled, mirrored and moved copies of the bunny.
    let dir = tempfile::tempdir().unwrap();
    let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/models/bunny.obj");
    std::fs::copy(&bunny, dir.path().join("a.obj")).unwrap();
    std::fs::copy(&bunny, dir.path().join("b.obj")).unwrap();
    let scene = |second: &str| {
        format!(
            "[image]\nwidth = 64\nheight = 48\n[camera]\neye = [0.0, 1.0, 4.0]\nlook_at = [0.0, 0.8, 0.0]\nfov = 40.0\n\
             [material.glass]\nkd = [0.1, 0.1, 0.1]\nkt = 0.8\nkr = 0.1\n[material.red]\nkd = [0.8, 0.2, 0.1]\nks = 0.3\n\
             [[point_light]]\nposition = [2.0, 4.0, 3.0]\nintensity = [1.0, 1.0, 1.0]\n\
             [[mesh]]\nfile = \"a.obj\"\nmaterial = \"red\"\nscale = 10.0\nrotate = [0.0, 30.0, 0.0]\ntranslate = [-0.8, -0.3, 0.0]\n\
             [[mesh]]\nfile = \"{second}\"\nmaterial = \"glass\"\nscale = [-8.0, 8.0, 8.0]\nrotate = [10.0, -40.0, 5.0]\ntranslate = [0.8, -0.2, 0.5]\n\
             [[quad]]\ncorner = [-4.0, 0.0, 4.0]\nedge1 = [8.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -8.0]\nmaterial = \"red\"\n"
        )
    };
    let load = |text: String| {
        glint::scene::load(glint::scene::Input::toml(&text, "t.toml", dir.path()), &Default::default())
            .unwrap()
    };
    let (inst, settings, _) = load(scene("a.obj"));
    let (flat, _, _) = load(scene("b.obj"));
    assert_eq!((inst.instances.len(), flat.instances.len()), (2, 0));
    assert_eq!(inst.primitive_counts(), flat.primitive_counts());
    let a = glint::render::render(&inst, &settings, None).unwrap().0;
    let b = glint::render::render(&flat, &settings, None).unwrap().0;
    // Transforming rays instead of vertices rounds differently: equal to 1e-3, but for a few
    // pixels whose rays graze an edge.
    let differ = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| (0..4).any(|k| (p[k] - q[k]).abs() > 1e-3 * (1.0 + q[k].abs())))
        .count();
    assert!(differ <= 6, "{differ} of {} pixels differ", a.pixels.len());
    assert!(a.pixels.iter().filter(|p| p[3] == 1.0).count() > 1000);
}

#[test]
fn an_explicit_mtl_textures_a_mesh_that_names_none() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let (s, _settings, report) =
        glint::scene::load(glint::scene::Input::Path(&dir.join("spot.toml")), &Default::default()).unwrap();
    assert_eq!(s.textures.len(), 1, "the texture is read once for both cows");
    assert_eq!(report.meshes_read, 1);
    // Both cows are instances of one mesh, every face textured.
    assert_eq!((s.meshes.len(), s.instances.len()), (1, 2));
    assert_eq!(s.meshes[0].shapes.len(), 5856);
    assert!(s.meshes[0].prims.iter().all(|p| s.materials[p.material as usize].kd_texture.is_some()));
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

#[test]
fn a_bare_obj_is_framed_lit_and_rendered_in_one_command() {
    let dir = tempfile::tempdir().unwrap();
    let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/models/bunny.obj");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
        .args([
            "render",
            bunny.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "-o",
            "b.exr",
            "--quiet",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The whole bunny in view: some pixels hit, the border does not, the background is grey.
    let (s, mut settings, _) = glint::scene::load(
        glint::scene::Input::Path(&bunny),
        &glint::scene::LoadOptions { mtl: None, ..Default::default() },
    )
    .unwrap();
    assert_eq!(s.background, Vec3::splat(0.18));
    assert_eq!(s.lights.len(), 2);
    settings.width = 64;
    settings.height = 48;
    let film = glint::render::render(&s, &settings, None).unwrap().0;
    let hits = film.pixels.iter().filter(|p| p[3] == 1.0).count();
    assert!(hits > 200, "{hits} pixels show the bunny");
    for x in 0..64 {
        assert_eq!(film.get(x, 0)[3], 0.0, "the bunny touches the top edge");
        assert_eq!(film.get(x, 47)[3], 0.0, "the bunny touches the bottom edge");
    }
    // Without an MTL: the neutral grey plastic with Blinn's highlight.
    let m = &s.materials[s.prims[0].material as usize];
    assert_eq!((m.kd, m.highlight), (Vec3::splat(0.6), Highlight::Blinn));
}

#[test]
fn the_cow_with_the_shipped_mtl_is_textured() {
    let spot = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/models/spot");
    let (s, _settings, _) = glint::scene::load(
        glint::scene::Input::Path(&spot.join("spot_triangulated.obj")),
        &glint::scene::LoadOptions { mtl: Some(spot.join("spot.mtl")), ..Default::default() },
    )
    .unwrap();
    assert_eq!(s.textures.len(), 1);
    assert!(s.prims.iter().all(|p| s.materials[p.material as usize].kd_texture.is_some()));
}

/// A wavy 2 × 2 plate, flat compared with its width (the shape a bounding sphere frames worst).
fn plate_obj() -> String {
    let n = 24;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (2.0 * i as f32 / n as f32 - 1.0, 2.0 * j as f32 / n as f32 - 1.0);
            s += &format!("v {x} {} {z}\n", 0.05 * (3.0 * x).sin() * (3.0 * z).cos());
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            s += &format!("f {a} {} {}\nf {a} {} {}\n", a + n + 1, a + n + 2, a + n + 2, a + 1);
        }
    }
    s
}

/// The automatic camera shows all eight corners of the model's box inside the frame with the
/// 1/1.08 margin, and is no farther than that needs (the box touches the margin one way),
/// whatever the image's shape. Checked by projecting the corners by hand.
#[test]
fn the_automatic_camera_fits_the_box_at_any_aspect() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plate.obj"), plate_obj()).unwrap();
    let (s, _settings, _) = glint::scene::load(
        glint::scene::Input::Path(&dir.path().join("plate.obj")),
        &glint::scene::LoadOptions { mtl: None, ..Default::default() },
    )
    .unwrap();
    let (lo, hi) = s.accel.bounds().unwrap();
    for aspect in [4.0 / 3.0, 16.0 / 9.0, 1.0, 0.5, 0.2] {
        let c = glint::camera::Camera::framing(lo, hi, aspect).unwrap();
        let tan = (35.0f64.to_radians() / 2.0).tan();
        let mut reach = 0.0f64;
        for k in 0..8 {
            let p = [
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ];
            let q: Vec<f64> = (0..3).map(|i| (p[i] - c.eye[i]) as f64).collect();
            let along = |v: glam::Vec3A| q[0] * v.x as f64 + q[1] * v.y as f64 + q[2] * v.z as f64;
            let depth = along(c.forward);
            assert!(depth > 0.0, "a corner behind the eye");
            // Image coordinates in [-1, 1] across the full width and height.
            let x = along(c.right) / depth / (tan * aspect as f64);
            let y = along(c.up) / depth / tan;
            reach = reach.max(x.abs()).max(y.abs());
        }
        assert!((reach - 1.0 / 1.08).abs() < 1e-4, "aspect {aspect}: the box reaches {reach}");
    }
}

/// `--width` and `--height` frame a bare OBJ anew: a wide plate in a tall image stays off every edge.
#[test]
fn a_bare_obj_is_framed_for_the_image_it_is_rendered_to() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plate.obj"), plate_obj()).unwrap();
    for (w, h) in [("80", "60"), ("30", "90"), ("120", "40")] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(["render", "plate.obj", "--width", w, "--height", h, "-o", "p.png", "--quiet"])
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(dir.path().join("p.png")).unwrap().to_rgb8();
        let bg = img.get_pixel(0, 0);
        let (iw, ih) = img.dimensions();
        let edge =
            (0..iw).flat_map(|x| [(x, 0), (x, ih - 1)]).chain((0..ih).flat_map(|y| [(0, y), (iw - 1, y)]));
        for (x, y) in edge {
            assert_eq!(img.get_pixel(x, y), bg, "{w}x{h}: the plate reaches the edge at ({x}, {y})");
        }
        // Framed closely: the plate spans half the width or the height at least (aimed at the
        // box's centre, only the nearest corner reaches the margin).
        let shown: Vec<(u32, u32)> =
            img.enumerate_pixels().filter(|p| p.2 != bg).map(|p| (p.0, p.1)).collect();
        let span = |f: fn(&(u32, u32)) -> u32, n: u32| {
            let (lo, hi) = (shown.iter().map(f).min().unwrap_or(0), shown.iter().map(f).max().unwrap_or(0));
            (hi - lo + 1) as f32 / n as f32
        };
        let (sx, sy) = (span(|p| p.0, iw), span(|p| p.1, ih));
        assert!(sx.max(sy) > 0.5, "{w}x{h}: the plate spans {sx} of the width, {sy} of the height");
    }
}
