//! Reading NFF: each directive and layout on small inline texts, the mapping onto the model, the
//! camera's angle and hither, and errors with file:line:col.

use crate::common;
use crate::run::Pair;

use glam::{vec3a, Vec3A};
use glint::geometry::Shape;
use glint::scene::{Sampling, Scene};

const VIEW: &str = "v\nfrom 0 0 10\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 6\n";

fn nff(body: &str) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(glint::scene::Input::nff(&format!("{VIEW}{body}"), "t.nff"), &Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .into_pair()
}

fn nff_err(text: &str) -> String {
    match glint::scene::load(glint::scene::Input::nff(text, "t.nff"), &Default::default()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

#[test]
fn view_sets_camera_resolution_and_the_spd_procedure() {
    let (s, settings) = nff("");
    assert_eq!((settings.width, settings.height), (8, 6));
    assert_eq!(settings.sampling, Sampling::Corners);
    assert_eq!(settings.max_depth, 4);
    assert_eq!(s.camera.eye, vec3a(0.0, 0.0, 10.0));
    assert_eq!(s.camera.forward, vec3a(0.0, 0.0, -1.0));
    assert_eq!(s.camera.hither, 1.0);
}

#[test]
fn up_need_not_be_perpendicular() {
    let (s, _settings) = nff_body_view("v from 0 0 10 at 0 0 0 up 0 1 1 angle 40 hither 0 resolution 4 4\n");
    let c = s.camera;
    assert!(c.up.dot(c.forward).abs() < 1e-6);
    assert!((c.up - Vec3A::Y).length() < 1e-6, "{:?}", c.up);
    assert!((c.right - Vec3A::X).length() < 1e-6);
}

fn nff_body_view(text: &str) -> (Scene, glint::scene::RenderSettings) {
    glint::scene::load(glint::scene::Input::nff(text, "t.nff"), &Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .into_pair()
}

fn angle_between(a: Vec3A, b: Vec3A) -> f64 {
    (a.dot(b) as f64).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn angle_is_between_the_outermost_eye_rays() {
    let (s, _settings) =
        nff_body_view("v from 0 0 10 at 0 0 0 up 0 1 0 angle 40 hither 0 resolution 16 10\n");
    let c = &s.camera;
    // Corner sampling: the rays through the image's left and right edges (x = 0 and x = W) on the
    // middle row are 40° apart, and so are the top and bottom edges (y = 0 and y = H).
    let r = c.raster(16, 10, true);
    assert!((angle_between(c.direction(&r, 0.0, 5.0), c.direction(&r, 16.0, 5.0)) - 40.0).abs() < 1e-4);
    assert!((angle_between(c.direction(&r, 8.0, 0.0), c.direction(&r, 8.0, 10.0)) - 40.0).abs() < 1e-4);
    // Centre sampling: the rays through the centres of the outermost pixels.
    let r = c.raster(16, 10, false);
    assert!((angle_between(c.direction(&r, 0.5, 5.0), c.direction(&r, 15.5, 5.0)) - 40.0).abs() < 1e-4);
    assert!((angle_between(c.direction(&r, 8.0, 0.5), c.direction(&r, 8.0, 9.5)) - 40.0).abs() < 1e-4);
}

#[test]
fn hither_hides_what_is_nearer() {
    // A sphere 3 units in front of the eye; with hither 5 the eye rays start past it and see the
    // far sphere (red) instead.
    let body = "f 0 1 0 1 0 0 0 1\ns 0 0 7 0.5\nf 1 0 0 1 0 0 0 1\ns 0 0 -5 2\n";
    let text = |h: f32| {
        format!("v from 0 0 10 at 0 0 0 up 0 1 0 angle 10 hither {h} resolution 1 1\nl 0 0 10\n{body}")
    };
    let (near, settings, _) =
        glint::scene::load(glint::scene::Input::nff(&text(0.0), "t.nff"), &Default::default()).unwrap();
    let (far, _, _) =
        glint::scene::load(glint::scene::Input::nff(&text(5.0), "t.nff"), &Default::default()).unwrap();
    let px = |s: &Scene| glint::render::render(s, &settings, None).unwrap().0.get(0, 0);
    let (a, b) = (px(&near), px(&far));
    assert!(a[1] > 0.1 && a[0] == 0.0, "{a:?}");
    assert!(b[0] > 0.1 && b[1] == 0.0, "{b:?}");
}

#[test]
fn background_lights_and_ambient_follow_the_spd() {
    let (s, _settings) = nff("b 0.1 0.2 0.3\nl 1 2 3\nl 4 5 6 1 0.5 0\nl 7 8 9\nl 0 0 20\n");
    assert_eq!(s.background, glam::Vec3::new(0.1, 0.2, 0.3));
    // L = 4: each light √4/(2·4) = 0.25 of its colour, and the ambient term the same.
    let share = 0.25;
    assert_eq!(s.ambient, glam::Vec3::splat(share));
    assert_eq!(s.lights.len(), 4);
    match s.lights[1] {
        glint::light::Light::Point { position, intensity, kc, kl, kq } => {
            assert_eq!(position, vec3a(4.0, 5.0, 6.0));
            assert_eq!(intensity, glam::Vec3::new(1.0, 0.5, 0.0) * share);
            assert_eq!((kc, kl, kq), (1.0, 0.0, 0.0));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.lights[0].intensity(), glam::Vec3::splat(share));
}

#[test]
fn fill_maps_onto_the_model() {
    let (s, _settings) = nff("f 1 0.5 0.25 0.8 0.3 45 0.6 1.33\ns 0 0 0 1\n");
    let m = &s.materials[s.prims[0].material as usize];
    assert_eq!(m.kd, glam::Vec3::new(0.8, 0.4, 0.2));
    assert_eq!(m.ka, m.kd);
    assert_eq!(m.ks, glam::Vec3::splat(0.3));
    assert_eq!(m.kr, glam::Vec3::splat(0.3));
    assert_eq!(m.n, 45.0);
    assert_eq!(m.kt, glam::Vec3::splat(0.6));
    assert_eq!(m.ior, 1.33);
    assert!(!m.fresnel);
    // An opaque surface may say ior 0, as the SPD's generators write it.
    let (s, _settings) = nff("f 1 1 1 1 0 100000 0 0\ns 0 0 0 1\n");
    assert_eq!(s.materials[0].kt, glam::Vec3::ZERO);
}

#[test]
fn cone_layouts_are_alike_and_negative_radii_mean_inside() {
    let (three, _settings) = nff("c\n0 0 0 1\n0 2 0 0.5\n");
    let (one, _settings) = nff("c 0 0 0 1 0 2 0 0.5\n");
    assert_eq!(three.shapes(), one.shapes());
    let Shape::Cone(c) = one.shapes()[0] else { panic!() };
    assert_eq!((c.base_radius, c.apex_radius, c.height, c.inside_only), (1.0, 0.5, 2.0, false));
    assert_eq!(c.axis, glam::Vec3::Y);
    let (inside, _settings) = nff("c 0 0 0 -1 0 2 0 -0.5\n");
    let Shape::Cone(c) = inside.shapes()[0] else { panic!() };
    assert!(c.inside_only && c.base_radius == 1.0);
    let (s, _settings) = nff("s 1 2 3 -4\n");
    let Shape::Sphere(sp) = s.shapes()[0] else { panic!() };
    assert!(sp.inside_only && sp.radius == 4.0);
}

#[test]
fn polygons_and_patches() {
    // A concave L-shaped hexagon: 4 triangles covering area 3.
    let (s, _settings) = nff("p 6\n0 0 0\n2 0 0\n2 1 0\n1 1 0\n1 2 0\n0 2 0\n");
    assert_eq!(s.shapes().len(), 4);
    let area: f32 = s
        .shapes()
        .iter()
        .map(|sh| match sh {
            Shape::Triangle(t) => 0.5 * t.cross().length(),
            _ => 0.0,
        })
        .sum();
    assert!((area - 3.0).abs() < 1e-6);
    // Every triangle keeps the polygon's counter-clockwise winding (normal +z).
    assert!(s.shapes().iter().all(|sh| matches!(sh, Shape::Triangle(t) if t.cross().z > 0.0)));
    // A patch: vertex normals kept (normalised) for smooth shading.
    let (s, _settings) = nff("pp 3\n0 0 0 0 0 2\n1 0 0 1 0 1\n0 1 0 0 1 1\n");
    assert_eq!(s.shapes().len(), 1);
    assert_eq!(s.normals.len(), 1);
    assert_eq!(s.normals[0][0], glam::Vec3::Z);
    assert!((glam::Vec3A::from(s.normals[0][1]) - vec3a(1.0, 0.0, 1.0).normalize()).length() < 1e-6);
}

#[test]
fn comments_and_layout_do_not_matter() {
    let (a, _settings) = nff("f 1 0 0 1 0 0 0 1\ns 0 0 0 1\np 3 0 0 0 1 0 0 0 1 0\n");
    let (b, _settings) = nff("# a comment\nf 1 0 0   # red\n 1 0 0 0 1\ns 0 0 0 1#no space needed\n\np 3\n0 0 0\n1 0 0\r\n0 1 0\r\n");
    assert_eq!(a.shapes(), b.shapes());
    assert_eq!(a.materials, b.materials);
}

#[test]
fn errors_carry_file_line_and_column() {
    let e = nff_err(&format!("{VIEW}s 0 0 0 1\nq 1 2 3\n"));
    assert!(e.starts_with("t.nff:9:1: unknown NFF directive `q`"), "{e}");
    let e = nff_err(&format!("{VIEW}s 0 0 zero 1\n"));
    assert!(e.starts_with("t.nff:8:7: expected the sphere centre (a number), found `zero`"), "{e}");
    let e = nff_err(&format!("{VIEW}s 0 0 0 nan\n"));
    assert!(e.starts_with("t.nff:8:9: the sphere radius must be a finite number"), "{e}");
    let e = nff_err(&format!("{VIEW}p 4\n0 0 0\n1 0 0\n"));
    assert!(e.contains("unexpected end of file: expected a vertex"), "{e}");
    let e = nff_err("s 0 0 0 1\n");
    assert!(e.starts_with("t.nff:1:1: no view"), "{e}");
    let e = nff_err("v from 0 0 10 at 0 0 0 up 0 1 0 angle 180 hither 0 resolution 8 8\n");
    assert!(e.starts_with("t.nff:1:39: the view angle must be between 0 and 180"), "{e}");
    let e = nff_err("v from 0 0 10 at 0 0 0 up 0 0 1 angle 40 hither 0 resolution 8 8\n");
    assert!(e.starts_with("t.nff:1:1: the view's up vector is parallel"), "{e}");
    let e = nff_err(&format!("{VIEW}f 1 1 1 1 0 0 0.5 0\n"));
    assert!(e.starts_with("t.nff:8:19: a transparent surface (T > 0) needs a positive index"), "{e}");
    let e = nff_err(&format!("{VIEW}c 0 0 0 1 0 0 0 1\n"));
    assert!(e.contains("base and apex coincide"), "{e}");
    let e = nff_err(&format!("{VIEW}s 0 0 0 1 2\n"));
    assert!(e.starts_with("t.nff:8:11: unexpected number `2`"), "{e}");
}

#[test]
fn the_cli_reads_nff_and_reports_exact_ray_counts() {
    // In the repo, so it always runs: every directive once.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/spd_mini.nff");
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str| {
        let json = dir.path().join(format!("s{threads}.json"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args([
                "render",
                path.to_str().unwrap(),
                "-o",
                "m.png",
                "--threads",
                threads,
                "--quiet",
                "--stats-json",
            ])
            .arg(&json)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
        v
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a["rays"], b["rays"], "ray counts depend on the thread count");
    let (w, h) = (a["image"]["width"].as_u64().unwrap(), a["image"]["height"].as_u64().unwrap());
    // Corner sampling: (W+1)·(H+1) eye rays.
    assert_eq!(a["rays"]["primary"].as_u64().unwrap(), (w + 1) * (h + 1));
    for k in ["reflected", "refracted", "shadow", "primary_hits"] {
        assert!(a["rays"][k].as_u64().unwrap() > 0, "no {k} rays");
    }
    for k in ["parse", "build", "render", "write"] {
        assert!(a["seconds"][k].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(a["primitives"]["spheres"], 2);
    assert_eq!(a["primitives"]["cones"], 2);
    assert_eq!(a["threads"], 1);
    assert_eq!(b["threads"], 2);
}

/// A whole NFF render against the independent reference with NFF's camera, corner sampling,
/// hither and the SPD's light intensities worked out here: √L/(2L) for L = 2 lights.
#[test]
fn nff_render_matches_reference() {
    use common::*;
    let share = 2f64.sqrt() / 4.0;
    let mut s = RefScene {
        w: 40,
        h: 40,
        eye: [0.0, -6.0, 2.5],
        look: [0.0, 0.0, 0.7],
        up: [0.0, 0.0, 1.0],
        fov: 45.0,
        bg: [0.1, 0.3, 0.7],
        ia: [share; 3],
        max_depth: 4,
        mats: vec![
            Mat::matte("floor", [0.7, 0.7, 0.6]),
            Mat { ks: [0.6; 3], n: 30.0, kr: [0.6; 3], ..Mat::matte("mirror", [0.3, 0.3, 0.4]) },
            Mat {
                ks: [0.1; 3],
                n: 80.0,
                kr: [0.1; 3],
                kt: [0.9; 3],
                ior: 1.5,
                ..Mat::matte("glass", [0.05, 0.05, 0.05])
            },
        ],
        prims: vec![],
        lights: vec![
            Light::Point { pos: [3.0, -4.0, 6.0], ip: [1.0, 1.0, 1.0], att: [1.0, 0.0, 0.0] },
            Light::Point { pos: [-4.0, -2.0, 5.0], ip: [0.8, 0.6, 1.0], att: [1.0, 0.0, 0.0] },
        ],
        nff: true,
        hither: 0.5,
    };
    s.prims = vec![
        Prim::Tri { p: [[-4.0, -4.0, 0.0], [4.0, -4.0, 0.0], [4.0, 4.0, 0.0]], mat: 0 },
        Prim::Tri { p: [[-4.0, -4.0, 0.0], [4.0, 4.0, 0.0], [-4.0, 4.0, 0.0]], mat: 0 },
        Prim::Sphere { c: [-0.9, 0.3, 1.0], r: 1.0, mat: 1 },
        Prim::Sphere { c: [1.0, -1.0, 0.7], r: 0.7, mat: 2 },
    ];
    let text = s.to_nff();
    // The reference shades with the intensities the SPD asks NFF readers to give the lights.
    for l in &mut s.lights {
        if let Light::Point { ip, .. } = l {
            *ip = mul(*ip, share);
        }
    }
    let (scene, settings, _) =
        glint::scene::load(glint::scene::Input::nff(&text, "t.nff"), &Default::default())
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    let (bad, worst) = compare(&film, &s.render(), 5e-4);
    assert!(bad <= 2, "{bad} pixels differ, worst {worst}");
}

/// Every NFF scene has a TOML equivalent: scenes/spd_mini.toml, written by hand from the NFF
/// mapping, renders what scenes/spd_mini.nff renders.
#[test]
fn the_toml_equivalent_renders_the_same() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let (a, settings, _) =
        glint::scene::load(glint::scene::Input::Path(&dir.join("spd_mini.nff")), &Default::default())
            .unwrap();
    let (b, b_settings, _) =
        glint::scene::load(glint::scene::Input::Path(&dir.join("spd_mini.toml")), &Default::default())
            .unwrap();
    assert_eq!(settings, b_settings);
    assert_eq!(a.background, b.background);
    assert_eq!(a.camera, b.camera);
    assert_eq!(a.primitive_counts(), b.primitive_counts());
    let fa = glint::render::render(&a, &settings, None).unwrap().0;
    let fb = glint::render::render(&b, &settings, None).unwrap().0;
    let worst = fa
        .pixels
        .iter()
        .zip(&fb.pixels)
        .flat_map(|(p, q)| (0..4).map(move |k| (p[k] - q[k]).abs()))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "worst difference {worst}");
}
