//! Cones and cylinders against their analytic solutions: hand-worked rays, random rays against a
//! double-precision solution in the cone's own frame, normals against the numerical gradient,
//! open ends, inside-only visibility and reintersection.

use glam::{vec3a, DVec3, Vec3A};
use glint::accel::Accel;
use glint::geometry::{offset_ray_origin, Cone, Ray, Shape};

use crate::brute;

fn cyl() -> Cone {
    Cone::new(Vec3A::ZERO, 1.0, vec3a(0.0, 2.0, 0.0), 1.0, false).unwrap()
}

fn t_of(c: &Cone, o: Vec3A, d: Vec3A) -> Option<f32> {
    c.intersect(&Ray::new(o, d.normalize())).map(|h| h.t)
}

#[test]
fn cylinder_by_hand() {
    let c = cyl();
    // From outside, square on: the near wall at x = -1.
    assert!((t_of(&c, vec3a(-5.0, 1.0, 0.0), Vec3A::X).unwrap() - 4.0).abs() < 1e-6);
    // From the axis: the wall at distance 1.
    assert!((t_of(&c, vec3a(0.0, 1.0, 0.0), Vec3A::X).unwrap() - 1.0).abs() < 1e-6);
    // Grazing: 0.999 off the axis, the wall at x = -√(1 - 0.999²).
    let t = t_of(&c, vec3a(-5.0, 1.0, 0.999), Vec3A::X).unwrap() as f64;
    assert!((t - (5.0 - (1.0f64 - 0.999 * 0.999).sqrt())).abs() < 1e-5, "{t}");
    // Past the ends (above y = 2): a miss; open ends let axial rays through.
    assert!(t_of(&c, vec3a(-5.0, 2.5, 0.0), Vec3A::X).is_none());
    assert!(t_of(&c, vec3a(0.0, -1.0, 0.0), Vec3A::Y).is_none());
    // Entering through the open bottom, it meets the inside wall: from (0, -1, 0) along
    // (1, 2, 0)/√5 it reaches x = 1 (at y = 1, between the ends) at t = √5.
    let t = t_of(&c, vec3a(0.0, -1.0, 0.0), vec3a(1.0, 2.0, 0.0)).unwrap() as f64;
    assert!((t - 5f64.sqrt()).abs() < 1e-5, "{t}");
}

#[test]
fn cone_by_hand() {
    // Base radius 1 at y = 0 narrowing to a point at y = 1: at y = 0.5 the radius is 0.5.
    let c = Cone::new(Vec3A::ZERO, 1.0, Vec3A::Y, 0.0, false).unwrap();
    let t = t_of(&c, vec3a(-5.0, 0.5, 0.0), Vec3A::X).unwrap();
    assert!((t - 4.5).abs() < 1e-6);
    // The outward normal there is at 45°: (-1, 1, 0)/√2.
    let (p, n) = c.surface_at(vec3a(-0.5, 0.5, 0.0));
    assert!((p - vec3a(-0.5, 0.5, 0.0)).length() < 1e-6);
    assert!((n - vec3a(-1.0, 1.0, 0.0).normalize()).length() < 1e-6, "{n:?}");
    // A cylinder's normal is radial.
    let (_, n) = cyl().surface_at(vec3a(0.0, 1.3, 1.0));
    assert!((n - Vec3A::Z).length() < 1e-6);
}

#[test]
fn inside_only_sees_the_far_wall() {
    let c = Cone::new(Vec3A::ZERO, 1.0, vec3a(0.0, 2.0, 0.0), 1.0, true).unwrap();
    assert!((t_of(&c, vec3a(-5.0, 1.0, 0.0), Vec3A::X).unwrap() - 6.0).abs() < 1e-6);
    assert!((t_of(&c, vec3a(0.0, 1.0, 0.0), Vec3A::X).unwrap() - 1.0).abs() < 1e-6);
    assert!((t_of(&c, vec3a(5.0, 1.0, 0.0), -Vec3A::X).unwrap() - 6.0).abs() < 1e-6);
}

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn v(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0) * s
    }
}

/// The nearest root in the cone's own frame (axis = z), double precision, plain quadratic.
fn reference_t(base: DVec3, r0: f64, apex: DVec3, r1: f64, o: DVec3, d: DVec3) -> Option<f64> {
    reference_roots(base, r0, apex, r1, o, d, f64::INFINITY).first().copied()
}

#[test]
fn random_rays_match_the_analytic_solution() {
    let mut rng = Rng(5);
    let mut hits = 0;
    for i in 0..20_000 {
        let scale = [0.01, 1.0, 100.0][i % 3];
        let base = rng.v(10.0 * scale);
        let apex = base + rng.v(3.0 * scale);
        let (r0, r1) = (rng.f() * scale + 0.01 * scale, if i % 2 == 0 { rng.f() * scale } else { 0.0 });
        let Some(cone) = Cone::new(base.as_vec3a(), r0 as f32, apex.as_vec3a(), r1 as f32, false) else {
            continue;
        };
        // Origins outside and inside (near the axis), aimed near the cone.
        let o = if i % 4 == 0 { (base + apex) * 0.5 + rng.v(0.1 * r0) } else { base + rng.v(8.0 * scale) };
        let target = base + (apex - base) * rng.f() + rng.v(r0);
        let d = (target - o).normalize();
        let (of, df) = (o.as_vec3a(), d.as_vec3a());
        let got = cone.intersect(&Ray::new(of, df)).map(|h| h.t as f64);
        // The reference sees the f32-rounded ray and cone, as glint does.
        let (ob, db) = (of.as_dvec3(), df.as_dvec3());
        let want = reference_t(
            cone.base.as_dvec3(),
            cone.base_radius as f64,
            (cone.base + cone.height * cone.axis).as_dvec3(),
            cone.apex_radius as f64,
            ob,
            db,
        );
        match (got, want) {
            (Some(g), Some(w)) => {
                hits += 1;
                assert!((g - w).abs() <= 1e-4 * (w + scale), "ray {i}: {g} vs {w}");
            }
            (None, None) => {}
            (g, w) => {
                // Only where the ray grazes the surface or an end circle may the two disagree.
                let t = g.or(w).unwrap();
                let p = ob + t * db;
                let s = (p - cone.base.as_dvec3()).dot(cone.axis.as_dvec3());
                let near_end = s.abs() < 1e-4 * scale || (s - cone.height as f64).abs() < 1e-4 * scale;
                let (_, n) = cone.surface_at(p.as_vec3a());
                let grazing = (n.as_dvec3().dot(db)).abs() < 1e-2;
                assert!(near_end || grazing, "ray {i}: glint {g:?} vs reference {w:?}");
            }
        }
    }
    assert!(hits > 5000, "{hits}");
}

#[test]
fn normals_are_the_gradient() {
    let mut rng = Rng(9);
    for _ in 0..2000 {
        let base = rng.v(5.0);
        let apex = base + rng.v(3.0);
        let Some(c) =
            Cone::new(base.as_vec3a(), (rng.f() + 0.1) as f32, apex.as_vec3a(), rng.f() as f32, false)
        else {
            continue;
        };
        let a = c.axis.as_dvec3();
        let k = (c.apex_radius as f64 - c.base_radius as f64) / c.height as f64;
        // The implicit function |x⊥|² - r(s)² and its central-difference gradient.
        let f = |x: DVec3| {
            let rel = x - c.base.as_dvec3();
            let s = rel.dot(a);
            (rel - s * a).length_squared() - (c.base_radius as f64 + k * s).powi(2)
        };
        let s = rng.f() * c.height as f64;
        let radial = a.any_orthonormal_vector();
        let radial = (radial * (rng.f() * 6.0).cos() + a.cross(radial) * (rng.f() * 6.0).sin()).normalize();
        let p = c.base.as_dvec3() + s * a + (c.base_radius as f64 + k * s) * radial;
        let e = 1e-6;
        let g = DVec3::new(
            f(p + DVec3::X * e) - f(p - DVec3::X * e),
            f(p + DVec3::Y * e) - f(p - DVec3::Y * e),
            f(p + DVec3::Z * e) - f(p - DVec3::Z * e),
        )
        .normalize();
        let (_, n) = c.surface_at(p.as_vec3a());
        assert!((n.as_dvec3() - g).length() < 1e-3, "{n:?} vs {g:?}");
    }
}

#[test]
fn spawned_rays_leave_the_outside_of_a_cone() {
    let mut rng = Rng(13);
    let mut checked = 0;
    for i in 0..3000 {
        let scale = [0.01, 1.0, 1000.0][i % 3];
        let base = rng.v(100.0 * scale);
        let apex = base + rng.v(3.0 * scale);
        let Some(c) = Cone::new(
            base.as_vec3a(),
            (scale * (rng.f() + 0.2)) as f32,
            apex.as_vec3a(),
            (scale * rng.f()) as f32,
            false,
        ) else {
            continue;
        };
        let accel = Accel::build(&[Shape::Cone(c)]);
        let mid = (base + apex) * 0.5;
        let o = mid + rng.v(1.0).normalize() * 10.0 * scale;
        let d = (mid + rng.v(0.3 * scale) - o).normalize().as_vec3a();
        let ray = Ray::new(o.as_vec3a(), d);
        let Some(hit) = accel.closest_hit(&ray) else { continue };
        let (p, n) = c.surface_at(ray.at(hit.t));
        if d.dot(n) >= 0.0 {
            continue; // came in through an open end and hit the inside
        }
        // The outside of a cone is convex: a reflected ray and a shadow ray on the same side
        // must never hit it again.
        let r = glint::shade::reflect(d, n);
        assert!(accel.closest_hit(&Ray::new(offset_ray_origin(p, n), r)).is_none(), "scale {scale}: re-hit");
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

/// Thin cones lying every way, as the SPD rings' segments do: the BVH cuts the long diagonal ones
/// into pieces, each with its own box. Every query must still answer as for the whole cones: the
/// nearest hit as a brute-force test of every whole cone finds it, bit for bit, and a shadow ray
/// shown each cone once for each time it crosses the whole cone (a piece reports only the
/// crossings within its own part of the axis), whether the ray starts off the cones or on one.
#[test]
fn cones_cut_for_the_bvh_answer_as_whole_ones() {
    use brute::brute_force_closest;
    use glint::accel::{Visit, Width};
    let mut rng = Rng(29);
    let mut shapes = Vec::new();
    while shapes.len() < 300 {
        let base = rng.v(10.0);
        let apex = base + rng.v(4.0);
        let r0 = 0.05 + 0.1 * rng.f();
        let r1 = if shapes.len() % 3 == 0 { 0.0 } else { r0 * rng.f() };
        let inside = shapes.len() % 7 == 0;
        if let Some(c) = Cone::new(base.as_vec3a(), r0 as f32, apex.as_vec3a(), r1 as f32, inside) {
            shapes.push(Shape::Cone(c));
        }
    }
    let cut = shapes.iter().filter(|s| matches!(s, Shape::Cone(c) if c.piece_count() > 1)).count();
    assert!(cut > 100, "only {cut} of 300 cones cut");
    let axis_aligned = Cone::new(Vec3A::ZERO, 0.1, vec3a(0.0, 0.0, 5.0), 0.1, false).unwrap();
    assert_eq!(axis_aligned.piece_count(), 1, "a cylinder along an axis fills its box");
    for width in [Width::Widest, Width::Four] {
        let accel = Accel::build_width(&shapes, width);
        let listed: Vec<Shape> = accel.shapes().into_iter().map(|(_, s)| s).collect();
        assert_eq!(listed, shapes, "each cone listed once, whole");
        let (mut hits, mut crossings) = (0, 0);
        for i in 0..20_000 {
            let o = if i % 2 == 0 {
                rng.v(14.0).as_vec3a()
            } else {
                // From a point on a cone's surface, as a spawned ray starts.
                let Shape::Cone(c) = shapes[i % shapes.len()] else { unreachable!() };
                let on = c.base + c.axis * (c.height * rng.f() as f32);
                let (p, n) = c.surface_at(Vec3A::from(on) + rng.v(1.0).as_vec3a());
                offset_ray_origin(p, n)
            };
            let d = (rng.v(10.0).as_vec3a() - o).normalize();
            let tmax = if i % 3 == 0 { (rng.f() * 20.0) as f32 } else { f32::INFINITY };
            let ray = Ray::segment(o, d, tmax);
            let got = accel.closest_hit(&ray).map(|h| (h.prim, h.t));
            let want = brute_force_closest(&shapes, &ray).map(|h| (h.prim, h.t));
            assert_eq!(got, want, "ray {i}");
            hits += got.is_some() as usize;
            let mut shown = Vec::new();
            accel.occluded_by(&ray, |prim, _| {
                shown.push(prim);
                Visit::Continue
            });
            shown.sort_unstable();
            let crossed: Vec<u32> = (0..shapes.len() as u32)
                .flat_map(|k| {
                    let Shape::Cone(c) = shapes[k as usize] else { unreachable!() };
                    // The whole cone's crossings, each a showing; at least one exactly where the
                    // nearest-hit test finds it.
                    let n = Shape::Cone(c).crossings(&ray, &glint::geometry::WatertightRay::new(ray.dir));
                    assert_eq!(n > 0, c.intersect(&ray).is_some(), "ray {i}");
                    std::iter::repeat_n(k, n as usize)
                })
                .collect();
            assert_eq!(shown, crossed, "ray {i}: each cone shown once per crossing");
            crossings += crossed.len();
        }
        assert!(hits > 3000 && crossings > hits, "{hits} hits, {crossings} crossings");
    }
}

/// Every root in the cone's own frame within `(0, tmax)` and between the ends, nearest first,
/// double precision, plain quadratic.
fn reference_roots(base: DVec3, r0: f64, apex: DVec3, r1: f64, o: DVec3, d: DVec3, tmax: f64) -> Vec<f64> {
    let h = (apex - base).length();
    let z = (apex - base) / h;
    let x = z.any_orthonormal_vector();
    let y = z.cross(x);
    let to_local = |v: DVec3| DVec3::new(v.dot(x), v.dot(y), v.dot(z));
    let (lo, ld) = (to_local(o - base), to_local(d));
    let k = (r1 - r0) / h;
    let a = ld.x * ld.x + ld.y * ld.y - k * k * ld.z * ld.z;
    let b = 2.0 * (lo.x * ld.x + lo.y * ld.y - k * ld.z * (r0 + k * lo.z));
    let c = lo.x * lo.x + lo.y * lo.y - (r0 + k * lo.z).powi(2);
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 || a.abs() < 1e-12 {
        return Vec::new();
    }
    let mut roots = [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)];
    roots.sort_by(f64::total_cmp);
    roots.into_iter().filter(|&t| t > 0.0 && t < tmax && (0.0..=h).contains(&(lo.z + t * ld.z))).collect()
}

/// A shadow ray crosses an open cone as often as its quadratic has roots on the surface inside
/// the segment: twice through, once from inside or where the segment ends inside, none beside.
/// Rays whose roots lie within a hair of an end or of the segment's end are left out (either
/// count is right there).
#[test]
fn crossings_count_every_root_on_the_surface() {
    let mut rng = Rng(41);
    let (mut twice, mut once) = (0, 0);
    for i in 0..20_000 {
        let base = rng.v(5.0);
        let apex = base + rng.v(3.0);
        let (r0, r1) = (0.2 + rng.f(), if i % 2 == 0 { 0.2 + rng.f() } else { 0.0 });
        let Some(cone) = Cone::new(base.as_vec3a(), r0 as f32, apex.as_vec3a(), r1 as f32, false) else {
            continue;
        };
        let o = if i % 3 == 0 { (base + apex) * 0.5 + rng.v(0.05) } else { base + rng.v(8.0) };
        let d = ((base + (apex - base) * rng.f() + rng.v(r0)) - o).normalize();
        let tmax = if i % 4 == 0 { rng.f() * 10.0 } else { 1e30 };
        let want = reference_roots(base, r0, apex, r1, o, d, tmax);
        let h = (apex - base).length();
        let near_edge = want.iter().any(|&t| (t - tmax).abs() < 1e-3 || t < 1e-3)
            || reference_roots(base, r0, apex, r1, o, d, 1e30).iter().any(|&t| {
                let s = (o + t * d - base).dot((apex - base) / h);
                s.abs() < 1e-3 || (s - h).abs() < 1e-3
            });
        if near_edge {
            continue;
        }
        let ray = Ray::segment(o.as_vec3a(), d.as_vec3a(), tmax as f32);
        assert_eq!(cone.crossings(&ray) as usize, want.len(), "ray {i}");
        twice += (want.len() == 2) as usize;
        once += (want.len() == 1) as usize;
    }
    assert!(twice > 1000 && once > 500, "{twice} twice, {once} once");
}
