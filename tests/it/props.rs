//! Property tests: intersections against float64 solutions written here from scratch,
//! at scales from 1e-3 to 1e4 and far from the origin; watertightness of closed meshes over 10^6
//! rays; rays exactly through shared edges and vertices; reintersection of spawned rays; and the
//! invariants of every shading term.
//!
//! Placement: a shape of size `s = 10^e` (e in [-3, 4]) sits at up to 1000·s from the origin,
//! the most a float32 scene can resolve (a 1e-3 sphere at 1e4 would be one ulp wide).

use glam::{DVec3, Vec3A};
use glint::geometry::{offset_ray_origin, Cone, Ray, Shape, Sphere, Triangle, WatertightRay};
use glint::scene::SceneBuilder;
use proptest::prelude::*;

use crate::rng;
use rng::Rng;

/// Cases per property. CI runs a fixed seed (reproducible); `GLINT_PROPTEST_RANDOM=1` explores
/// with fresh seeds, `PROPTEST_CASES` changes the count.
const CASES: u32 = 4000;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(CASES);
    let seed = if std::env::var_os("GLINT_PROPTEST_RANDOM").is_some() {
        proptest::test_runner::RngSeed::Random
    } else {
        proptest::test_runner::RngSeed::Fixed(0x6c69_6e74)
    };
    ProptestConfig { cases, rng_seed: seed, failure_persistence: None, ..ProptestConfig::default() }
}

fn d(v: Vec3A) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn v3(a: [f32; 3]) -> Vec3A {
    Vec3A::from_array(a)
}

/// A unit vector from two uniform numbers.
fn unit(u: f32, w: f32) -> Vec3A {
    let z = 2.0 * u - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * w;
    Vec3A::new(r * phi.cos(), r * phi.sin(), z)
}

fn intersect(shape: &Shape, ray: &Ray) -> Option<f32> {
    shape.intersect(ray, &WatertightRay::new(ray.dir)).map(|h| h.t)
}

/// Scale, centre and a ray origin some sizes away, aimed at a point near the centre.
fn placement() -> impl Strategy<Value = (f32, Vec3A, Vec3A, Vec3A)> {
    (
        -3.0f32..4.0,
        prop::array::uniform3(-1000.0f32..1000.0),
        2.0f32..10.0,
        (0.0f32..1.0, 0.0f32..1.0),
        prop::array::uniform3(-1.5f32..1.5),
    )
        .prop_map(|(e, c, dist, (u, w), aim)| {
            let s = 10f32.powf(e);
            let center = s * v3(c);
            let origin = center + s * dist * unit(u, w);
            let target = center + s * v3(aim);
            (s, center, origin, (target - origin).normalize())
        })
}

/// The tolerance on a distance: a few tens of float32 ulps of the largest coordinate involved.
fn tol(origin: Vec3A, center: Vec3A, s: f32) -> f64 {
    4e-6 * (origin.length() + center.length() + s) as f64
}

/// Sphere: `|o + t d - c|² = r²` solved in float64.
fn sphere_ref(c: DVec3, r: f64, o: DVec3, dir: DVec3) -> Option<(f64, f64)> {
    let f = o - c;
    let b = f.dot(dir);
    let disc = b * b - (f.length_squared() - r * r);
    let roots = if disc < 0.0 { vec![] } else { vec![-b - disc.sqrt(), -b + disc.sqrt()] };
    roots.into_iter().find(|&t| t > 0.0).map(|t| (t, disc / (r * r)))
}

/// Triangle: the plane's hit point and its barycentric coordinates, in float64.
fn triangle_ref(p: [DVec3; 3], o: DVec3, dir: DVec3) -> Option<(f64, f64)> {
    let n = (p[1] - p[0]).cross(p[2] - p[0]);
    let denom = n.dot(dir);
    if denom.abs() < 1e-9 * n.length() {
        return None;
    }
    let t = n.dot(p[0] - o) / denom;
    let x = o + t * dir;
    let area = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a).dot(n) / n.length_squared();
    let bary = [area(x, p[1], p[2]), area(p[0], x, p[2]), area(p[0], p[1], x)];
    let margin = bary.iter().copied().fold(f64::INFINITY, f64::min);
    (t > 0.0).then_some((t, margin))
}

/// Cone from `base` (radius r0) to `apex` (radius r1): in an orthonormal frame with the axis as z,
/// `x² + y² = (r0 + k z)²` for `0 ≤ z ≤ h`. Returns the nearest valid root, and how far it and
/// the other candidates are from the cases where float32 may rightly disagree (0 = borderline).
fn cone_ref(base: DVec3, r0: f64, apex: DVec3, r1: f64, o: DVec3, dir: DVec3) -> Option<(Option<f64>, f64)> {
    let h = (apex - base).length();
    let ez = (apex - base) / h;
    let helper = if ez.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let ex = helper.cross(ez).normalize();
    let ey = ez.cross(ex);
    let lo = o - base;
    let (ox, oy, oz) = (lo.dot(ex), lo.dot(ey), lo.dot(ez));
    let (dx, dy, dz) = (dir.dot(ex), dir.dot(ey), dir.dot(ez));
    let k = (r1 - r0) / h;
    // (ox + t dx)² + (oy + t dy)² - (r0 + k (oz + t dz))² = 0
    let ro = r0 + k * oz;
    let a = dx * dx + dy * dy - k * k * dz * dz;
    let b = 2.0 * (ox * dx + oy * dy - k * dz * ro);
    let c = ox * ox + oy * oy - ro * ro;
    if a.abs() < 1e-6 {
        return None;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Some((None, -disc / (b * b + 1e-300)));
    }
    let sq = disc.sqrt();
    let mut roots = [(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)];
    roots.sort_by(f64::total_cmp);
    let mut margin = disc / (b * b + 4.0 * a.abs() * c.abs() + 1e-300);
    let mut best = None;
    for t in roots {
        if t <= 0.0 {
            continue;
        }
        let z = oz + t * dz;
        margin = margin.min((z / h).abs()).min(((z - h) / h).abs());
        let radius = r0 + k * z;
        if (0.0..=h).contains(&z) && radius >= 0.0 && best.is_none() {
            best = Some(t);
        }
    }
    Some((best, margin))
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn sphere_matches_float64((s, center, origin, dir) in placement(), rf in 0.5f32..2.0) {
        let r = s * rf;
        let sphere = Shape::Sphere(Sphere::new(center, r));
        let got = intersect(&sphere, &Ray::new(origin, dir));
        let reference = sphere_ref(d(center), r as f64, d(origin), d(dir));
        match reference {
            Some((t, margin)) if margin > 1e-3 => {
                let g = got.ok_or_else(|| TestCaseError::fail("missed a clear hit"))?;
                prop_assert!((g as f64 - t).abs() <= tol(origin, center, s), "t {g} vs {t}");
            }
            None => prop_assert!(got.is_none() || sphere_ref(d(center), r as f64 * (1.0 + 1e-4), d(origin), d(dir)).is_some()),
            _ => {}
        }
    }

    #[test]
    fn triangle_matches_float64((s, center, origin, dir) in placement(), p in prop::array::uniform3(prop::array::uniform3(-1.0f32..1.0))) {
        let verts = p.map(|q| center + s * v3(q));
        let tri = Triangle::new(verts[0], verts[1], verts[2]);
        prop_assume!(tri.cross().length() > 0.05 * s * s);
        let got = intersect(&Shape::Triangle(tri), &Ray::new(origin, dir));
        let reference = triangle_ref(verts.map(d), d(origin), d(dir));
        match reference {
            Some((t, margin)) if margin > 1e-4 => {
                let g = got.ok_or_else(|| TestCaseError::fail("missed a clear hit"))?;
                prop_assert!((g as f64 - t).abs() <= tol(origin, center, s), "t {g} vs {t}");
            }
            Some((_, margin)) if margin < -1e-4 => prop_assert!(got.is_none(), "hit outside the triangle"),
            None => prop_assert!(got.is_none()),
            _ => {}
        }
    }

    #[test]
    fn cone_and_cylinder_match_float64(
        (s, center, origin, dir) in placement(),
        axis in (0.0f32..1.0, 0.0f32..1.0),
        len in 0.5f32..2.0,
        r0 in 0.0f32..1.0,
        r1 in 0.0f32..1.0,
        cylinder in any::<bool>(),
    ) {
        let apex = center + s * len * unit(axis.0, axis.1);
        let (r0, r1) = (s * r0.max(0.05), if cylinder { s * r0.max(0.05) } else { s * r1 });
        let Some(cone) = Cone::new(center, r0, apex, r1, false) else { return Ok(()) };
        let got = intersect(&Shape::Cone(cone), &Ray::new(origin, dir));
        let Some((reference, margin)) = cone_ref(d(center), r0 as f64, d(apex), r1 as f64, d(origin), d(dir)) else { return Ok(()) };
        if margin < 1e-3 {
            return Ok(());
        }
        match reference {
            Some(t) => {
                let g = got.ok_or_else(|| TestCaseError::fail("missed a clear hit"))?;
                prop_assert!((g as f64 - t).abs() <= tol(origin, center, s), "t {g} vs {t}");
            }
            None => prop_assert!(got.is_none(), "hit where float64 finds none: {got:?}"),
        }
    }

    /// The cone's single-precision rejection (`misses_bound`) never turns away a ray the
    /// double-precision solve hits: rays aimed to pass the axis at `R·(1 + δ)`, `R` the larger
    /// radius and `|δ| ≤ 1e-3` (the rejection's margin is 1e-4), from near-parallel to square on,
    /// from far off and from on the surface, at scales 1e-3 to 1e4 and up to 1e3 scales from the
    /// world's origin. The two answers must be the same, bit for bit.
    #[test]
    fn cone_rejection_never_loses_a_hit(
        e in -3.0f32..4.0,
        base in prop::array::uniform3(-1000.0f32..1000.0),
        axis in (0.0f32..1.0, 0.0f32..1.0),
        len in 0.2f32..5.0,
        r in (0.01f32..1.0, 0.0f32..1.0),
        cylinder in any::<bool>(),
        along in -0.5f32..1.5,
        around in 0.0f32..1.0,
        delta in -1e-3f32..1e-3,
        tilt in (0.0f32..1.0, -1.0f32..1.0),
        back in 0.0f32..20.0,
    ) {
        let s = 10f32.powf(e);
        let base = s * v3(base);
        let a = unit(axis.0, axis.1);
        let apex = base + s * len * a;
        let (r0, r1) = (s * r.0, if cylinder { s * r.0 } else { s * r.1 });
        let Some(cone) = Cone::new(base, r0, apex, r1, false) else { return Ok(()) };
        let big = r0.max(r1);
        // A frame around the axis: the point the ray passes at distance R(1 + δ) from it, and a
        // direction through that point perpendicular to the offset, tilted towards the axis by up
        // to nearly parallel.
        let u = a.any_orthonormal_vector();
        let v = a.cross(u);
        let phi = std::f32::consts::TAU * around;
        let off = phi.cos() * u + phi.sin() * v;
        let p = base + s * len * along * a + big * (1.0 + delta) * off;
        let side = a.cross(off);
        let dir = (side * (1.0 - tilt.0) + a * tilt.1.signum() * tilt.0 * 4.0).normalize();
        for origin in [p - s * back * dir, p] {
            let ray = Ray::new(origin, dir);
            let (fast, full) = (cone.intersect(&ray).map(|h| h.t.to_bits()), cone.solve(&ray).map(|h| h.t.to_bits()));
            prop_assert_eq!(fast, full, "R {} delta {} origin {:?} dir {:?}", big, delta, origin, dir);
        }
    }

    /// A ray spawned from a hit (reflected, refracted, or a shadow ray towards a light on the
    /// normal's side) never hits the surface it leaves at a spurious distance: reflected and
    /// shadow rays leave a convex shape or a triangle for good, a refracted ray into a sphere
    /// next meets its far side, a chord away.
    #[test]
    fn spawned_rays_do_not_reintersect((s, center, origin, dir) in placement(), kind in 0u8..3, light in (0.0f32..1.0, 0.0f32..1.0), tri in prop::array::uniform3(prop::array::uniform3(-1.0f32..1.0))) {
        let cam = glint::camera::Camera::look_at(Vec3A::ZERO, Vec3A::Z, Vec3A::Y, 40.0).unwrap();
        let mut b = SceneBuilder::new(cam, Default::default());
        let m = b.default_material();
        match kind {
            0 => b.add_sphere(center, s, false, m),
            1 => {
                let v = tri.map(|q| center + s * v3(q));
                prop_assume!(b.add_triangle(Triangle::new(v[0], v[1], v[2]), None, None, m));
                prop_assume!(Triangle::new(v[0], v[1], v[2]).cross().length() > 0.05 * s * s);
            }
            _ => {
                let c = Cone::new(center, s, center + s * unit(light.1, light.0), 0.3 * s, false).unwrap();
                b.add_cone(c, m);
            }
        }
        let (scene, _, _) = b.finish();
        let ray = Ray::new(origin, dir);
        let Some(hit) = scene.accel.closest_hit(&ray) else { return Ok(()) };
        let surf = scene.surface(&hit, &ray);
        let ng = if surf.ng.dot(dir) < 0.0 { surf.ng } else { -surf.ng };
        // The cone is open: only hits on its outside, which is convex, are considered.
        if kind == 2 {
            prop_assume!(surf.ng.dot(dir) < 0.0);
        }
        let reflected = Ray::new(offset_ray_origin(surf.p, ng), glint::shade::reflect(dir, ng));
        let again = scene.accel.closest_hit(&reflected);
        prop_assert!(again.is_none(), "reflected ray hit again at t = {:?}", again.map(|h| h.t));
        let mut l = unit(light.0, light.1);
        if l.dot(ng) < 0.0 {
            l = -l;
        }
        let shadow = Ray::segment(offset_ray_origin(surf.p, ng), l, 100.0 * s);
        prop_assert!(!scene.accel.occluded(&shadow), "the shadow ray is blocked by its own surface");
        if let (0, Some(t_dir)) = (kind, glint::shade::refract(dir, ng, 1.0 / 1.5)) {
            let inside = Ray::new(offset_ray_origin(surf.p, -ng), t_dir);
            let far = scene.accel.closest_hit(&inside).ok_or_else(|| TestCaseError::fail("the refracted ray left the sphere"))?;
            let chord = 2.0 * s * -t_dir.dot(ng);
            // The spawned origin sits up to 256 ulps of each coordinate inside (Wächter and
            // Binder's offset): about 3.1e-5 of the hit point's magnitude.
            // Near the origin (|p| < 1/32) it is an absolute 1/65536 instead.
            let offset = (3.1e-5 * surf.p.abs().max_element()).max(1.0 / 65536.0) * 1.01;
            prop_assert!((far.t - chord).abs() <= 1e-4 * s + offset + tol(origin, center, s) as f32, "t {} vs chord {chord}", far.t);
        }
    }

    /// Every term of the model is finite, non-negative and at most its analytic maximum, for any
    /// valid input; Fresnel lies in [0, 1].
    #[test]
    fn shading_terms_are_bounded(
        ka in prop::array::uniform3(0.0f32..1.0), kd in prop::array::uniform3(0.0f32..1.0),
        ks in prop::array::uniform3(0.0f32..1.0), ia in prop::array::uniform3(0.0f32..100.0),
        ip in prop::array::uniform3(0.0f32..1e4), n_exp in 0.0f32..10000.0,
        nv in (0.0f32..1.0, 0.0f32..1.0), lv in (0.0f32..1.0, 0.0f32..1.0), vv in (0.0f32..1.0, 0.0f32..1.0),
        att in prop::array::uniform3(0.0f32..10.0), dist in 0.0f32..1e6, mu in 1.0f32..3.0, blinn in any::<bool>(),
    ) {
        use glint::color::Rgb;
        let rgb = |a: [f32; 3]| Rgb::new(a[0], a[1], a[2]);
        let (n, l, v) = (unit(nv.0, nv.1), unit(lv.0, lv.1), unit(vv.0, vv.1));
        let ok = |c: Rgb, max: Rgb| {
            let (c, m) = (c.to_array(), max.to_array());
            (0..3).all(|i| c[i].is_finite() && c[i] >= 0.0 && c[i] <= m[i] * (1.0 + 1e-5) + 1e-30)
        };
        prop_assert!(ok(glint::shade::ambient(rgb(ka), rgb(ia)), rgb(ka) * rgb(ia)));
        prop_assert!(ok(glint::shade::diffuse(rgb(kd), n.dot(l)), rgb(kd)));
        let cos = glint::shade::highlight_cos(if blinn { glint::shade::Highlight::Blinn } else { glint::shade::Highlight::Phong }, n, l, v);
        prop_assert!(ok(glint::shade::specular(rgb(ks), cos, n_exp), rgb(ks)));
        let dprime = glint::shade::attenuation(1.0 + att[0], att[1], att[2], dist);
        prop_assert!(dprime.is_finite() && dprime >= 1.0);
        let hl = if blinn { glint::shade::Highlight::Blinn } else { glint::shade::Highlight::Phong };
        let (dt, st) = glint::shade::local(Rgb::ONE, rgb(ip) / dprime, &glint::shade::Lobe { kd: rgb(kd), ks_eff: rgb(ks), n: n_exp, highlight: hl }, &glint::shade::Vectors { n, l, v });
        prop_assert!(ok(dt, rgb(kd) * rgb(ip) / dprime) && ok(st, rgb(ks) * rgb(ip) / dprime));
        for (c, m) in [(n.dot(v).abs(), mu), (n.dot(v).abs(), 1.0 / mu)] {
            let f = glint::shade::fresnel(c, m);
            prop_assert!(f.is_finite() && (0.0..=1.0).contains(&f), "F({c}, {m}) = {f}");
        }
    }
}

/// Fresnel is continuous in the angle of incidence, across the critical angle too: the largest
/// step between neighbouring angles shrinks as the sweep gets finer (a jump would not). Near the
/// critical angle F rises like √Δφ, so 16 times finer steps must at least halve the largest one.
#[test]
fn fresnel_is_continuous() {
    let worst = |mu: f32, steps: u32| {
        let mut last = glint::shade::fresnel(1.0, mu);
        let mut worst = 0.0f32;
        for i in 1..=steps {
            let phi = std::f32::consts::FRAC_PI_2 * i as f32 / steps as f32;
            let f = glint::shade::fresnel(phi.cos(), mu);
            assert!((0.0..=1.0).contains(&f));
            worst = worst.max((f - last).abs());
            last = f;
        }
        worst
    };
    for mu in [1.0f32 / 2.4, 1.0 / 1.5, 1.0 / 1.33, 1.0, 1.33, 1.5, 2.4] {
        let (coarse, fine) = (worst(mu, 10_000), worst(mu, 160_000));
        assert!(fine <= 0.5 * coarse + 1e-6, "mu {mu}: largest step {coarse} at 1e4 steps, {fine} at 1.6e5");
    }
}

// --- Watertightness -------------------------------------------------------------------------------

/// An icosphere: an icosahedron subdivided `level` times, vertices pushed to the unit sphere and
/// shared exactly between neighbouring triangles.
fn icosphere(level: u32) -> Vec<[Vec3A; 3]> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3A> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| v3(p).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: usize, b: usize, verts: &mut Vec<Vec3A>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a] + verts[b]) * 0.5).normalize());
                verts.len() - 1
            })
        };
        let mut next = Vec::new();
        for [a, b, c] in faces {
            let (ab, bc, ca) =
                (midpoint(a, b, &mut verts), midpoint(b, c, &mut verts), midpoint(c, a, &mut verts));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    faces.iter().map(|f| f.map(|i| verts[i])).collect()
}

/// The cube [-1, 1]³, each face cut along a diagonal.
fn cube() -> Vec<[Vec3A; 3]> {
    let mut tris = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |a: f32, b: f32| {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[w] = b;
                v3(p)
            };
            let (p00, p10, p11, p01) =
                (corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0));
            tris.push([p00, p10, p11]);
            tris.push([p00, p11, p01]);
        }
    }
    tris
}

fn build(tris: &[[Vec3A; 3]]) -> glint::accel::Accel {
    let shapes: Vec<Shape> = tris.iter().map(|t| Shape::Triangle(Triangle::new(t[0], t[1], t[2]))).collect();
    glint::accel::Accel::build(&shapes)
}

/// Rays from inside closed meshes never escape: from random points inside the tessellated sphere
/// and the cube, in random directions, and towards every vertex and along every edge.
#[test]
fn no_ray_escapes_a_closed_mesh() {
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let mut total = 0u64;
    let mut leaks = 0u64;
    for (name, tris, inner) in [("icosphere", icosphere(4), 0.9f32), ("cube", cube(), 0.99)] {
        for scale in [1e-3f32, 1.0, 1e4] {
            let offset = Vec3A::new(0.37, -0.21, 0.11) * scale * 100.0;
            let placed: Vec<[Vec3A; 3]> = tris.iter().map(|t| t.map(|p| p * scale + offset)).collect();
            let accel = build(&placed);
            let mut shoot = |o: Vec3A, dir: Vec3A| {
                total += 1;
                if accel.closest_hit(&Ray::new(o, dir.normalize())).is_none() {
                    leaks += 1;
                }
            };
            for _ in 0..150_000 {
                let o = offset + rng.dir() * (inner * scale * rng.next().cbrt());
                shoot(o, rng.dir());
            }
            // From the centre straight at every vertex, and at points along every edge.
            for t in &placed {
                for k in 0..3 {
                    shoot(offset, t[k] - offset);
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    for j in 1..4 {
                        shoot(offset, a + (b - a) * (j as f32 / 4.0) - offset);
                    }
                }
            }
            let _ = name;
        }
    }
    assert!(total >= 1_000_000, "{total} rays");
    assert_eq!(leaks, 0, "{leaks} of {total} rays escaped");
}

/// The bunny the repository ships is a scan with holes: a ray may leave through one. A leak is a
/// ray the BVH lets through where a float64 intersection with every triangle finds a clear hit.
#[test]
fn no_ray_leaks_through_the_bunny() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/models/bunny.obj");
    let (scene, _settings, _) = glint::scene::load(
        glint::scene::Input::Path(&path),
        &glint::scene::LoadOptions { mtl: None, ..Default::default() },
    )
    .unwrap();
    let tris: Vec<[Vec3A; 3]> = scene
        .shapes()
        .iter()
        .filter_map(|s| if let Shape::Triangle(t) = s { Some(t.vertices()) } else { None })
        .collect();
    let (lo, hi) = tris
        .iter()
        .flatten()
        .fold((Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN)), |(a, b), p| (a.min(*p), b.max(*p)));
    let center = (lo + hi) * 0.5;
    let extent = (hi - lo) * 0.1;
    let accel = build(&tris);
    let mut rng = Rng(0xB0B_CAFE);
    let (mut misses, mut leaks) = (0, 0);
    let n = 200_000;
    for _ in 0..n {
        let o = center + extent * Vec3A::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
        let dir = rng.dir();
        if accel.closest_hit(&Ray::new(o, dir)).is_some() {
            continue;
        }
        misses += 1;
        let clear =
            tris.iter().any(|t| matches!(triangle_ref(t.map(d), d(o), d(dir)), Some((_, m)) if m > 1e-7));
        if clear {
            leaks += 1;
        }
    }
    assert!(misses > 0 && misses < n, "{misses} misses: the origins are not inside a holey bunny");
    assert_eq!(leaks, 0, "{leaks} of {misses} missed rays had a triangle in the way");
}

/// Rays exactly through the cube's face diagonals and its vertices: each hits exactly one of the
/// triangles that share the edge or vertex (so a transparent shadow ray counts the face once),
/// and the BVH finds it. From the centre, `(a, a, 1)` with `a = k/1024` lies exactly in the plane
/// of the diagonal in the tracer's sheared frame (the two products of the edge test are equal).
#[test]
fn rays_through_shared_edges_and_vertices_hit_exactly_one_triangle() {
    let tris = cube();
    let shapes: Vec<Shape> = tris.iter().map(|t| Shape::Triangle(Triangle::new(t[0], t[1], t[2]))).collect();
    let accel = glint::accel::Accel::build(&shapes);
    let mut rays = Vec::new();
    for k in -1023..=1023 {
        let a = k as f32 / 1024.0;
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                for diag in [1.0f32, -1.0] {
                    let mut p = [0.0f32; 3];
                    p[axis] = sign;
                    p[(axis + 1) % 3] = a;
                    p[(axis + 2) % 3] = diag * a;
                    rays.push(v3(p));
                }
            }
        }
    }
    for x in [-1.0f32, 1.0] {
        for y in [-1.0f32, 1.0] {
            for z in [-1.0f32, 1.0] {
                rays.push(Vec3A::new(x, y, z));
            }
        }
    }
    let mut bad = Vec::new();
    for dir in &rays {
        // Unnormalised on purpose: (a, a, 1) is exact; the tests take t in units of |d|.
        let ray = Ray { origin: Vec3A::ZERO, dir: *dir, tmin: 0.0, tmax: f32::INFINITY };
        let w = WatertightRay::new(*dir);
        let hits = shapes.iter().filter(|s| s.intersect(&ray, &w).is_some()).count();
        if hits != 1 || accel.closest_hit(&Ray::new(Vec3A::ZERO, dir.normalize())).is_none() {
            bad.push((*dir, hits));
        }
    }
    assert!(rays.len() > 24_000);
    assert!(bad.is_empty(), "{} of {} rays: {:?}", bad.len(), rays.len(), &bad[..bad.len().min(5)]);
}

/// Pixel rays: a camera at the centre of the cube, looking at a face with a square image, has
/// pixels whose rays run exactly along the face diagonals. None may see the background.
#[test]
fn camera_inside_a_cube_sees_no_background() {
    let mut text = String::from(
        "[image]\nwidth = 255\nheight = 255\nbackground = [1, 0, 0]\n\
         [camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov = 90\n\
         [ambient]\nintensity = [0, 0.5, 0]\n[material.m]\nka = [1, 1, 1]\nkd = [0, 0, 0]\n",
    );
    for t in cube() {
        let f = |p: Vec3A| format!("[{}, {}, {}]", p.x, p.y, p.z);
        text.push_str(&format!(
            "[[triangle]]\nvertices = [{}, {}, {}]\nmaterial = \"m\"\n",
            f(t[0]),
            f(t[1]),
            f(t[2])
        ));
    }
    let (scene, settings, _) = glint::scene::load(
        glint::scene::Input::toml(&text, "cube.toml", std::path::Path::new(".")),
        &Default::default(),
    )
    .unwrap();
    let (film, _) = glint::render::render(&scene, &settings, None).unwrap();
    let red = film.pixels.iter().filter(|p| p[0] > 0.0).count();
    assert_eq!(red, 0, "{red} pixels saw the background");
}
