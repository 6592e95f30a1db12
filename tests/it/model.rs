//! Each term of the local illumination model against values worked out by hand, then whole renders
//! against hand-computed pixels and against the independent f64 reference in `common`.

use crate::common;

use common::*;
use glam::{vec3, vec3a};
use glint::shade;

fn close(a: f32, b: f64, tol: f64) -> bool {
    ((a as f64) - b).abs() <= tol
}

#[test]
fn ambient_alone_is_ka_times_ia() {
    let c = shade::ambient(vec3(0.5, 0.25, 1.0), vec3(0.2, 0.4, 0.1));
    assert_eq!(c, vec3(0.1, 0.1, 0.1));
}

#[test]
fn lambert_at_known_angles() {
    let kd = vec3(0.8, 0.4, 0.2);
    // N·L = cos 60° = 0.5
    let c = shade::diffuse(kd, 60f32.to_radians().cos());
    assert!(close(c.x, 0.4, 1e-6) && close(c.y, 0.2, 1e-6) && close(c.z, 0.1, 1e-6));
    assert_eq!(shade::diffuse(kd, 1.0), kd);
    // Light behind the surface: nothing.
    assert_eq!(shade::diffuse(kd, -0.3), vec3(0.0, 0.0, 0.0));
    // Through `local`: L at 45° in the plane of N: kd·cos45° · Ip/d'.
    let n = vec3a(0.0, 0.0, 1.0);
    let l = vec3a(0.0, 1.0, 1.0).normalize();
    let (d, s) = shade::local(
        glam::Vec3::ONE,
        glam::Vec3::splat(2.0),
        &shade::Lobe { kd, ks_eff: glam::Vec3::ZERO, n: 10.0, highlight: shade::Highlight::Phong },
        &shade::Vectors { n, l, v: n },
    );
    assert!(close(d.x, 0.8 * 2.0 * 0.5f64.sqrt(), 1e-6));
    assert_eq!(s, glam::Vec3::ZERO);
}

#[test]
fn attenuation_is_kc_kl_d_kq_d2() {
    assert_eq!(shade::attenuation(1.0, 0.5, 0.25, 2.0), 3.0);
    assert_eq!(shade::attenuation(1.0, 0.0, 0.0, 123.0), 1.0);
    assert!(close(shade::attenuation(0.0, 0.0, 1.0, 3.0), 9.0, 0.0));
}

#[test]
fn phong_peak_and_falloff() {
    let ks = glam::Vec3::splat(0.5);
    // R = V: the peak, ks whatever n.
    assert_eq!(shade::specular(ks, 1.0, 200.0), ks);
    // 30° off the mirror direction with n = 10: ks cos(30°)^10 = 0.5 · 0.75^5.
    let c = shade::specular(ks, 30f32.to_radians().cos(), 10.0);
    assert!(close(c.x, 0.5 * 0.75f64.powi(5), 1e-6));
    // Past 90°: nothing.
    assert_eq!(shade::specular(ks, -0.2, 10.0), glam::Vec3::ZERO);
    // R = 2(N·L)N - L for L at 45°: the mirror image in the plane.
    let n = vec3a(0.0, 1.0, 0.0);
    let l = vec3a(1.0, 1.0, 0.0).normalize();
    let r = shade::phong_reflect(n, l);
    assert!((r - vec3a(-1.0, 1.0, 0.0).normalize()).length() < 1e-6);
    // The highlight through `local`: viewer exactly along R gets kd(N·L) + ks, times Ip/d'.
    let kd = glam::Vec3::splat(0.2);
    let (d, s) = shade::local(
        glam::Vec3::ONE,
        glam::Vec3::ONE,
        &shade::Lobe { kd, ks_eff: ks, n: 40.0, highlight: shade::Highlight::Phong },
        &shade::Vectors { n, l, v: r },
    );
    assert!(close(d.x, 0.2 * 0.5f64.sqrt(), 1e-6));
    assert!(close(s.x, 0.5, 1e-5));
}

#[test]
fn fresnel_at_normal_incidence() {
    // ((μ-1)/(μ+1))² = (0.5/2.5)² = 0.04 for glass, and the same from inside (1/μ).
    assert!(close(shade::fresnel(1.0, 1.5), 0.04, 1e-7));
    assert!(close(shade::fresnel(1.0, 1.0 / 1.5), 0.04, 1e-7));
    // Water, μ = 1.333: (0.333/2.333)².
    assert!(close(shade::fresnel(1.0, 1.333), (0.333f64 / 2.333).powi(2), 1e-7));
}

#[test]
fn fresnel_at_brewsters_angle() {
    // tan φ_B = μ: the p-polarised part vanishes and, with θ = 90° - φ, r_s = (1-μ²)/(1+μ²), so
    // F = ½ ((1-μ²)/(1+μ²))² = ½ (1.25/3.25)² = 0.0739645 for μ = 1.5.
    let phi = 1.5f64.atan();
    let expected = 0.5 * (1.25f64 / 3.25).powi(2);
    assert!(close(shade::fresnel(phi.cos() as f32, 1.5), expected, 1e-6));
    assert!((fresnel_sin_tan(phi, 1.5) - expected).abs() < 1e-12);
}

#[test]
fn fresnel_total_internal_reflection_and_grazing() {
    // From glass into air the critical angle is asin(1/1.5) = 41.81°: beyond it F = 1.
    for deg in [41.9f64, 50.0, 70.0, 89.0] {
        assert_eq!(shade::fresnel(deg.to_radians().cos() as f32, 1.0 / 1.5), 1.0, "at {deg}°");
    }
    assert!(shade::fresnel(41.7f64.to_radians().cos() as f32, 1.0 / 1.5) < 1.0);
    // Grazing incidence from outside reflects everything.
    assert!(close(shade::fresnel(0.0, 1.5), 1.0, 1e-6));
}

#[test]
fn fresnel_matches_the_sin_tan_form() {
    for mu in [1.2f64, 1.5, 2.4, 1.0 / 1.5, 1.0 / 1.33] {
        for i in 1..900 {
            let phi = (i as f64 / 10.0).to_radians();
            let f = shade::fresnel(phi.cos() as f32, mu as f32) as f64;
            let r = fresnel_sin_tan(phi, mu);
            assert!((f - r).abs() < 2e-5, "μ={mu} φ={phi}: {f} vs {r}");
        }
    }
}

#[test]
fn fresnel_is_bounded_and_continuous() {
    // Continuous, but steep at the critical angle (F rises like 1 - c·√(φc - φ)): sample finely.
    for mu in [1.5f32, 1.0 / 1.5, 1.0 / 2.4] {
        let mut last = shade::fresnel(1.0, mu);
        for i in 1..=90_000 {
            let phi = (i as f32 / 1000.0).to_radians();
            let f = shade::fresnel(phi.cos(), mu);
            assert!((0.0..=1.0).contains(&f));
            assert!((f - last).abs() < 0.05, "jump at μ={mu} φ={phi}: {last} -> {f}");
            last = f;
        }
    }
}

#[test]
fn snell_refraction_and_tir() {
    let n = vec3a(0.0, 1.0, 0.0);
    // 45° into glass: sin θ = sin45°/1.5.
    let d = vec3a(1.0, -1.0, 0.0).normalize();
    let t = shade::refract(d, n, 1.0 / 1.5).unwrap();
    let sin_t = (45f64.to_radians().sin()) / 1.5;
    assert!(close(t.x, sin_t, 1e-6));
    assert!(close(t.y, -(1.0 - sin_t * sin_t).sqrt(), 1e-6));
    // 60° from glass into air is past the critical angle.
    let d = vec3a(60f32.to_radians().sin(), -60f32.to_radians().cos(), 0.0);
    assert!(shade::refract(d, n, 1.5).is_none());
}

/// One sphere straight ahead, a point light at the eye: the centre pixel worked out by hand.
#[test]
fn centre_pixel_by_hand() {
    let toml = r#"
[image]
width = 3
height = 3
[camera]
eye = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -1.0]
fov = 90.0
[ambient]
intensity = [0.2, 0.2, 0.2]
[material.m]
ka = [0.1, 0.2, 0.3]
kd = [0.5, 0.5, 0.5]
ks = 0.5
n = 10.0
[[point_light]]
position = [0.0, 0.0, 0.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [1.0, 0.5, 0.25]
[[sphere]]
center = [0.0, 0.0, -3.0]
radius = 1.0
material = "m"
"#;
    let film = glint_render(toml, Some(1));
    let p = film.get(1, 1);
    // Hit at z = -2: N = L = V, so N·L = R·V = 1; d = 2, d' = 1 + 0.5·2 + 0.25·4 = 3.
    // I = ka·Ia + Ip/d'·(kd + ks) = ka·0.2 + (0.5 + 0.5)/3.
    let expect = [0.02 + 1.0 / 3.0, 0.04 + 1.0 / 3.0, 0.06 + 1.0 / 3.0];
    for k in 0..3 {
        assert!(close(p[k], expect[k], 1e-6), "channel {k}: {} vs {}", p[k], expect[k]);
    }
    assert_eq!(p[3], 1.0);
    // The corner pixels look past the sphere: background (black), alpha 0.
    assert_eq!(film.get(0, 0), [0.0, 0.0, 0.0, 0.0]);
}

fn floor(mat: usize, y: f64, s: f64) -> [Prim; 2] {
    let (a, b, c, d) = ([-s, y, s], [s, y, s], [s, y, -s], [-s, y, -s]);
    [Prim::Tri { p: [a, b, c], mat }, Prim::Tri { p: [a, c, d], mat }]
}

fn base_scene() -> RefScene {
    RefScene {
        w: 48,
        h: 36,
        eye: [0.0, 1.5, 5.0],
        look: [0.0, 0.8, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 45.0,
        bg: [0.1, 0.2, 0.4],
        ia: [0.15, 0.15, 0.15],
        max_depth: 0,
        mats: vec![],
        prims: vec![],
        lights: vec![],
        nff: false,
        hither: 0.0,
    }
}

fn assert_matches_reference(s: &RefScene, tol: f64, max_bad: usize) {
    let film = glint_render(&s.to_toml(), None);
    let reference = s.render();
    let (bad, worst) = compare(&film, &reference, tol);
    assert!(bad <= max_bad, "{bad} of {} pixels differ by more than {tol} (worst {worst})", reference.len());
}

#[test]
fn local_model_with_shadows_matches_reference() {
    let mut s = base_scene();
    s.mats = vec![
        Mat::matte("floor", [0.6, 0.6, 0.5]),
        Mat { ks: [0.6, 0.5, 0.4], n: 25.0, ..Mat::matte("red", [0.7, 0.1, 0.1]) },
        Mat { ka: [0.0, 0.1, 0.0], ks: [0.3; 3], n: 200.0, ..Mat::matte("green", [0.1, 0.6, 0.2]) },
    ];
    s.prims = floor(0, 0.0, 6.0).to_vec();
    s.prims.push(Prim::Sphere { c: [-0.8, 0.8, 0.0], r: 0.8, mat: 1 });
    s.prims.push(Prim::Sphere { c: [0.9, 0.5, 0.8], r: 0.5, mat: 2 });
    s.lights = vec![
        Light::Point { pos: [3.0, 5.0, 4.0], ip: [0.9, 0.8, 0.7], att: [1.0, 0.05, 0.01] },
        Light::Dir { dir: [-1.0, -2.0, -0.5], ip: [0.3, 0.3, 0.4] },
        Light::Point { pos: [-4.0, 3.0, 1.0], ip: [0.2, 0.3, 0.5], att: [0.5, 0.0, 0.02] },
    ];
    // A pixel whose centre ray grazes a silhouette or a shadow edge may fall either way in f32.
    assert_matches_reference(&s, 1e-4, 2);
}

#[test]
fn whitted_recursion_matches_reference() {
    for fresnel in [false, true] {
        let mut s = base_scene();
        s.max_depth = 5;
        s.mats = vec![
            Mat::matte("floor", [0.7, 0.2, 0.2]),
            Mat { ks: [0.5; 3], n: 60.0, kr: [0.8; 3], fresnel, ..Mat::matte("mirror", [0.1, 0.1, 0.1]) },
            Mat {
                ka: [0.0; 3],
                ks: [0.7; 3],
                n: 150.0,
                kr: [0.2; 3],
                kt: [0.8, 0.85, 0.9],
                ior: 1.5,
                fresnel,
                ..Mat::matte("glass", [0.0, 0.0, 0.0])
            },
        ];
        s.prims = floor(0, 0.0, 6.0).to_vec();
        s.prims.push(Prim::Sphere { c: [-0.9, 1.0, -0.8], r: 1.0, mat: 1 });
        s.prims.push(Prim::Sphere { c: [0.8, 0.7, 1.0], r: 0.7, mat: 2 });
        s.lights = vec![Light::Point { pos: [2.0, 6.0, 5.0], ip: [1.0; 3], att: [1.0, 0.0, 0.0] }];
        assert_matches_reference(&s, 5e-4, 2);
    }
}

#[test]
fn transparent_shadows_multiply_kt() {
    let mut s = base_scene();
    s.mats = vec![
        Mat::matte("floor", [0.8, 0.8, 0.8]),
        Mat { kt: [0.5, 0.25, 1.0], ..Mat::matte("tinted", [0.0, 0.0, 0.0]) },
    ];
    s.prims = floor(0, 0.0, 6.0).to_vec();
    s.prims.push(Prim::Sphere { c: [0.0, 1.0, 0.0], r: 0.6, mat: 1 });
    s.lights = vec![Light::Dir { dir: [0.0, -1.0, 0.0], ip: [1.0; 3] }];
    assert_matches_reference(&s, 1e-4, 2);
    // And by hand: the floor right under the sphere, lit straight down through it, gets
    // ka·Ia + kt²·Ip·kd·1 = 0.8·0.15 + kt²·0.8 per channel: the shadow ray crosses the sphere's
    // surface twice, entering and leaving, and each crossing multiplies by kt (red: kt = 0.5).
    let film = glint_render(&s.to_toml(), Some(1));
    let reference = s.render();
    let shadowed = film
        .pixels
        .iter()
        .zip(&reference)
        .filter(|(p, _)| (p[0] as f64 - (0.12 + 0.5 * 0.5 * 0.8)).abs() < 1e-4)
        .count();
    assert!(shadowed > 10, "no floor pixel shows the shadow through both of the sphere's crossings");
}

#[test]
fn depth_rule_counts_the_eye_ray_as_zero() {
    // A clear sphere (kt = 1, no lights, no ambient) in front of a coloured background: the centre
    // ray enters (depth 1) and leaves (depth 2). Only with max_depth >= 2 does it reach the sky.
    let scene = |max_depth: u32, fresnel: bool| {
        format!(
            r#"
[image]
width = 1
height = 1
max_depth = {max_depth}
background = [0.25, 0.5, 1.0]
[camera]
eye = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 1.0
[material.clear]
kd = [0.0, 0.0, 0.0]
kt = 1.0
fresnel = {fresnel}
[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "clear"
"#
        )
    };
    assert_eq!(glint_render(&scene(0, false), Some(1)).get(0, 0)[..3], [0.0, 0.0, 0.0]);
    assert_eq!(glint_render(&scene(1, false), Some(1)).get(0, 0)[..3], [0.0, 0.0, 0.0]);
    let p = glint_render(&scene(2, false), Some(1)).get(0, 0);
    assert!(close(p[0], 0.25, 1e-6) && close(p[1], 0.5, 1e-6) && close(p[2], 1.0, 1e-6));
    // With Fresnel at normal incidence: kt_eff = 1 - 0.04 at entry and at exit, kr = 0.
    let p = glint_render(&scene(2, true), Some(1)).get(0, 0);
    let t = 0.96f64 * 0.96;
    assert!(close(p[0], 0.25 * t, 1e-5) && close(p[2], t, 1e-5), "{p:?}");
}

#[test]
fn total_internal_reflection_without_fresnel_feeds_the_reflected_ray() {
    // A ray inside a glass block hitting its top face at 60° (past the 41.8° critical angle) is
    // totally reflected: kt is added to kr. The block's top face is a triangle seen from below
    // by a camera inside the block; above it is nothing, and the reflected ray goes down to a
    // white floor lit only by ambient light.
    let toml = r#"
[image]
width = 1
height = 1
max_depth = 1
background = [1.0, 0.0, 0.0]
[camera]
eye = [0.0, 0.0, 0.0]
look_at = [0.8660254037844386, 0.5, 0.0]
fov = 0.5
[ambient]
intensity = [0.0, 1.0, 0.0]
[material.glass]
kd = [0.0, 0.0, 0.0]
kt = 0.7
kr = 0.2
ior = 1.5
[[triangle]]
vertices = [[-50.0, 1.0, -50.0], [50.0, 1.0, 50.0], [50.0, 1.0, -50.0]]
material = "glass"
"#;
    // The winding normal (p1-p0)×(p2-p0) = (100,0,100)×(100,0,0) = (0,10000,0) points up, the
    // way the ray travels: the ray is leaving the glass, with relative index 1/1.5, and at 60°
    // from the normal it is past the critical angle. The reflected ray (depth 1, traced since
    // 0 < max_depth) goes down into nothing: background red, weighted kr + kt = 0.9.
    let p = glint_render(toml, Some(1)).get(0, 0);
    assert!(close(p[0], 0.9, 1e-6), "{p:?}");
    assert_eq!(p[1], 0.0); // the glass has no ambient term (kd = ka = 0)
}

/// The contract's example scene (`scenes/contract.toml`), whole, against the reference. Its bunny
/// (native size, 0.15 units) lies entirely inside the opaque sphere, so no ray that could reach
/// it gets past the sphere: the reference may leave it out, and the images must still agree.
#[test]
fn the_contract_example_scene_matches_reference() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/contract.toml");
    let (scene, mut settings, _) =
        glint::scene::load(glint::scene::Input::Path(&path), &Default::default()).unwrap();
    assert_eq!(scene.shapes().len(), 1 + 1 + 69_451);
    let (w, h) = (64, 48);
    settings.width = w;
    settings.height = h;
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    let red = Mat { ks: [0.5; 3], n: 40.0, ..Mat::matte("red_plastic", [0.8, 0.1, 0.1]) };
    let reference = RefScene {
        w,
        h,
        eye: [0.0, 1.0, 6.0],
        look: [0.0, 1.0, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 40.0,
        bg: [0.0; 3],
        ia: [0.2; 3],
        max_depth: 5,
        mats: vec![red],
        prims: vec![
            Prim::Sphere { c: [0.0, 1.0, 0.0], r: 1.0, mat: 0 },
            Prim::Tri { p: [[-5.0, 0.0, -5.0], [-5.0, 0.0, 5.0], [5.0, 0.0, 5.0]], mat: 0 },
        ],
        lights: vec![
            Light::Point { pos: [5.0, 8.0, 5.0], ip: [1.0; 3], att: [1.0, 0.05, 0.01] },
            Light::Dir { dir: [-1.0, -1.0, -0.5], ip: [0.3; 3] },
        ],
        nff: false,
        hither: 0.0,
    }
    .render();
    let (bad, worst) = compare(&film, &reference, 1e-4);
    assert!(bad <= 2, "{bad} pixels differ, worst {worst}");
    // And one pixel by hand. At 65 x 49 the centre pixel's ray runs straight down the axis and
    // meets the sphere's front at (0, 1, 1), with N = V = (0, 0, 1). Point light: L = (5, 7, 4)/√90,
    // N·L = 4/√90, d = √90, d' = 1 + 0.05·√90 + 0.01·90. Directional light: L = (1, 1, 0.5)/1.5,
    // N·L = 1/3. R·V = N·L for both (R and L mirror about N, V = N), so the highlights are
    // 0.5·(4/√90)^40 and 0.5·(1/3)^40. Nothing shadows that point.
    settings.width = 65;
    settings.height = 49;
    let p = glint::render::render(&scene, &settings, None).unwrap().0.get(32, 24);
    let (nl1, d) = (4.0 / 90f64.sqrt(), 90f64.sqrt());
    let dp = 1.0 + 0.05 * d + 0.01 * 90.0;
    let nl2 = 1.0 / 3.0;
    for (k, kd) in [0.8, 0.1, 0.1].into_iter().enumerate() {
        let want = 0.2 * kd + (kd * nl1 + 0.5 * nl1.powi(40)) / dp + 0.3 * (kd * nl2 + 0.5 * nl2.powi(40));
        assert!(close(p[k], want, 2e-6), "channel {k}: {} vs {want}", p[k]);
    }
}

/// A huge max_depth neither overflows the stack (the tracer keeps its own) nor changes the image
/// once every path's weight has underflowed: depth 10^6 equals depth 10^4 bit for bit.
#[test]
fn huge_max_depth_is_safe() {
    let (scene, mut settings, _) = glint::scene::load(
        glint::scene::Input::toml(glint::scene::DEFAULT_SCENE, "whitted.toml", std::path::Path::new(".")),
        &Default::default(),
    )
    .unwrap();
    settings.width = 24;
    settings.height = 18;
    settings.max_depth = 1_000_000;
    let deep = glint::render::render(&scene, &settings, None).unwrap().0;
    settings.max_depth = 10_000;
    let shallower = glint::render::render(&scene, &settings, None).unwrap().0;
    assert_eq!(deep, shallower);
}

#[test]
fn blinn_peak_and_falloff() {
    use shade::Highlight::Blinn;
    let ks = glam::Vec3::splat(0.5);
    let n = vec3a(0.0, 1.0, 0.0);
    // L at 60° from N, V along N: H halves the angle, N·H = cos 30°, so ks·cos(30°)^n.
    let l = vec3a(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
    let c = shade::highlight_cos(Blinn, n, l, n);
    assert!(close(c, 30f64.to_radians().cos(), 1e-6));
    let (_, s) = shade::local(
        glam::Vec3::ONE,
        glam::Vec3::ONE,
        &shade::Lobe { kd: glam::Vec3::ZERO, ks_eff: ks, n: 8.0, highlight: Blinn },
        &shade::Vectors { n, l, v: n },
    );
    assert!(close(s.x, 0.5 * 0.75f64.powi(4), 1e-6), "{}", s.x); // cos²30° = 0.75
                                                                 // The peak: V the mirror of L, so H = N and (N·H)^n = 1 whatever n.
    let v = vec3a(-l.x, l.y, 0.0);
    let (_, s) = shade::local(
        glam::Vec3::ONE,
        glam::Vec3::ONE,
        &shade::Lobe { kd: glam::Vec3::ZERO, ks_eff: ks, n: 500.0, highlight: Blinn },
        &shade::Vectors { n, l, v },
    );
    assert!(close(s.x, 0.5, 1e-4));
    // Phong's cosine for the same L and V is R·V = cos 60°: it falls off twice as fast in angle.
    assert!(close(shade::highlight_cos(shade::Highlight::Phong, n, l, n), 60f64.to_radians().cos(), 1e-6));
}

#[test]
fn spot_light_inside_outside_and_at_the_edge() {
    // OpenGL: max(-L·s, 0)^exponent inside the cone, 0 outside; the edge itself is inside.
    let cut = 30f32.to_radians().cos();
    assert_eq!(shade::spot_factor(1.0, cut, 4.0), 1.0);
    assert!(close(
        shade::spot_factor(20f32.to_radians().cos(), cut, 2.0),
        20f64.to_radians().cos().powi(2),
        1e-6
    ));
    assert_eq!(shade::spot_factor(31f32.to_radians().cos(), cut, 2.0), 0.0);
    assert!(shade::spot_factor(cut, cut, 1.0) > 0.0);
    // A whole render: a spot 4 units above a white floor pointing down, cutoff 30°, exponent 2,
    // no ambient, seen from 10 units above. At floor offset x: θ = atan(x/4), d = 4/cos θ,
    // N·L = cos θ, factor cos²θ: I = cos³θ / d'(d' = 1) inside, 0 outside.
    let toml = r#"
[image]
width = 9
height = 1
[camera]
eye = [0.0, 10.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 5.0
[material.white]
kd = [1.0, 1.0, 1.0]
[[spot_light]]
position = [0.0, 4.0, 0.0]
direction = [0.0, -1.0, 0.0]
cutoff = 30.0
exponent = 2.0
intensity = [1.0, 1.0, 1.0]
[[quad]]
corner = [-20.0, 0.0, 20.0]
edge1 = [40.0, 0.0, 0.0]
edge2 = [0.0, 0.0, -40.0]
material = "white"
"#;
    let (scene, _settings, _) = glint::scene::load(
        glint::scene::Input::toml(toml, "t", std::path::Path::new(".")),
        &Default::default(),
    )
    .unwrap();
    let film = glint_render(toml, Some(1));
    let raster = scene.camera.raster(9, 1, false);
    let mut inside = 0;
    for px in 0..9 {
        let dir = scene.camera.direction(&raster, px as f32 + 0.5, 0.5);
        let x = (dir.x * (10.0 / -dir.y)) as f64;
        let theta = (x.abs() / 4.0).atan();
        let want = if theta <= 30f64.to_radians() { theta.cos().powi(3) } else { 0.0 };
        inside += (want > 0.0) as u32;
        assert!(
            close(film.get(px, 0)[0], want, 1e-4),
            "pixel {px}: {} vs {want} at x = {x}",
            film.get(px, 0)[0]
        );
    }
    assert!((3..9).contains(&inside), "{inside} pixels inside the cone");
}
