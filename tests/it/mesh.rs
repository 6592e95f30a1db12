//! OBJ meshes through the scene file: transforms, normals, and what is dropped.

use crate::run::Pair;
use glam::{vec3a, Vec3A};
use glint::geometry::{Ray, Shape};

fn load(dir: &std::path::Path, obj: &str, mesh_keys: &str) -> (glint::Scene, glint::scene::RenderSettings) {
    load_reported(dir, obj, mesh_keys).into_pair()
}

/// The scene of a camera and `obj` as its one mesh, with what loading it reported.
fn load_reported(dir: &std::path::Path, obj: &str, mesh_keys: &str) -> glint::scene::Loaded {
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let toml = format!(
        "[camera]\neye = [0.0, 0.0, 10.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n[[mesh]]\nfile = \"m.obj\"\n{mesh_keys}\n"
    );
    glint::scene::load(glint::scene::Input::toml(&toml, "t.toml", dir), &Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn tri(s: &glint::Scene, i: usize) -> [Vec3A; 3] {
    match s.shapes()[i] {
        Shape::Triangle(t) => t.vertices(),
        _ => panic!("not a triangle"),
    }
}

fn near(a: Vec3A, b: Vec3A) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn transform_is_scale_then_rotate_xyz_then_translate() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _) = load(
        dir.path(),
        "v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n",
        "scale = 2.0\nrotate = [0.0, 90.0, 0.0]\ntranslate = [1.0, 0.0, 0.0]",
    );
    // By hand: scale 2, then 90° about y maps (x, y, z) to (z, y, -x), then +1 in x.
    let p = tri(&s, 0);
    assert!(near(p[0], vec3a(1.0, 0.0, -2.0)), "{:?}", p[0]);
    assert!(near(p[1], vec3a(1.0, 2.0, 0.0)), "{:?}", p[1]);
    assert!(near(p[2], vec3a(3.0, 0.0, 0.0)), "{:?}", p[2]);

    // Rotations compose x first, then y, then z: (0,0,1) by x 90° -> (0,-1,0), by y 90° stays,
    // by z 90° -> (1,0,0).
    let (s, _) = load(dir.path(), "v 0 0 1\nv 0 1 0\nv 1 0 0\nf 1 2 3\n", "rotate = [90.0, 90.0, 90.0]");
    assert!(near(tri(&s, 0)[0], vec3a(1.0, 0.0, 0.0)), "{:?}", tri(&s, 0)[0]);
}

#[test]
fn mirroring_keeps_the_outward_normal() {
    let dir = tempfile::tempdir().unwrap();
    // Counter-clockwise seen from +z: the winding normal is +z.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let (plain, _) = load(dir.path(), obj, "");
    let (mirrored, _) = load(dir.path(), obj, "scale = [-1.0, 1.0, 1.0]");
    for s in [plain, mirrored] {
        let Shape::Triangle(t) = s.shapes()[0] else { panic!() };
        assert!(t.cross().z > 0.0, "normal {:?}", t.cross());
    }
}

#[test]
fn vertex_normals_are_interpolated() {
    let dir = tempfile::tempdir().unwrap();
    // A triangle in z = 0 whose vertex normals lean: at the centroid the mean of the three.
    let obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 1 0 1\nvn -1 0 1\nvn 0 1 1\nf 1//1 2//2 3//3\n";
    let (s, _) = load(dir.path(), obj, "");
    let centroid = vec3a(0.0, -1.0 / 3.0, 0.0);
    let ray = Ray::new(centroid + Vec3A::Z, -Vec3A::Z);
    let hit = s.accel.closest_hit(&ray).expect("hit");
    let surf = s.surface(&hit, &ray);
    let n = (vec3a(1.0, 0.0, 1.0).normalize()
        + vec3a(-1.0, 0.0, 1.0).normalize()
        + vec3a(0.0, 1.0, 1.0).normalize())
    .normalize();
    assert!(near(surf.ns, n), "{:?} vs {n:?}", surf.ns);
    assert!(near(surf.ng, Vec3A::Z));
    // Without vn lines the face normal is used.
    let (flat, _) = load(dir.path(), "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n", "");
    let hit = flat.accel.closest_hit(&ray).unwrap();
    assert_eq!(flat.surface(&hit, &ray).ns, flat.surface(&hit, &ray).ng);
}

#[test]
fn degenerate_and_non_finite_triangles_are_dropped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\nf 1 5 3\n";
    let (s, _, report) = load_reported(dir.path(), obj, "");
    assert_eq!(s.shapes().len(), 1);
    assert_eq!(report.warnings.len(), 1);
    assert!(report.warnings[0].contains("dropped 2 degenerate"), "{}", report.warnings[0]);
}

#[test]
fn bad_obj_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let toml = "[camera]\neye = [0.0, 0.0, 10.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n[[mesh]]\nfile = \"m.obj\"\n";
    let e = match glint::scene::load(
        glint::scene::Input::toml(toml, "t.toml", dir.path()),
        &Default::default(),
    ) {
        Err(e) => e,
        Ok(_) => panic!("out-of-range face indices were accepted"),
    };
    assert_eq!(e.position, Some((6, 8)));
    assert!(e.to_string().starts_with("t.toml:6:8: cannot load mesh \"m.obj\""), "{e}");
}
