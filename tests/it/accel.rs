//! The BVH against a brute-force intersector, intersections against double precision,
//! reintersection of spawned rays, and watertightness of shared edges and closed meshes.

use glam::{vec3a, Vec3A};
use glint::accel::{Accel, Width};
use glint::geometry::{offset_ray_origin, Ray, Shape, Sphere, Triangle};
use glint::scene::SceneBuilder;

use crate::rng;
use rng::Rng;

use crate::brute;
use brute::brute_force_closest;

fn random_shapes(rng: &mut Rng, n: usize) -> Vec<Shape> {
    (0..n)
        .map(|i| {
            let c = rng.point(20.0);
            if i % 3 == 0 {
                Shape::Sphere(Sphere::new(c, rng.range(0.05, 1.5)))
            } else {
                Shape::Triangle(Triangle::new(c, c + rng.point(1.5), c + rng.point(1.5)))
            }
        })
        .collect()
}

/// The BVH's hit `a` of ray `i` is brute force's `b`, bit for bit: the same `t`, the same
/// barycentrics, and the same primitive, at an exact tie (two shapes through one point at the same
/// distance) too, where the lowest index wins as brute force in index order finds. Whether it hit.
fn same_hit(i: usize, a: Option<glint::accel::Hit>, b: Option<glint::accel::Hit>) -> bool {
    match (a, b) {
        (None, None) => false,
        (Some(a), Some(b)) => {
            assert_eq!(a.t, b.t, "ray {i}: t differs");
            assert_eq!(a.prim, b.prim, "ray {i}: prim differs");
            assert_eq!((a.b1, a.b2), (b.b1, b.b2), "ray {i}: barycentrics differ");
            true
        }
        _ => panic!("ray {i}: BVH {a:?} vs brute force {b:?}"),
    }
}

#[test]
fn bvh_agrees_with_brute_force() {
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let shapes = random_shapes(&mut rng, 3000);
    // The 4-wide tree, and the 8-wide one where the CPU has AVX (else 4-wide again).
    for width in [Width::Widest, Width::Four] {
        let accel = Accel::build_width(&shapes, width);
        assert!(width == Width::Widest || accel.node_width() == 4);
        agrees_with_brute_force(&accel, &shapes, &mut rng);
    }
}

fn agrees_with_brute_force(accel: &Accel, shapes: &[Shape], rng: &mut Rng) {
    let mut hits = 0;
    for i in 0..20_000 {
        let o = rng.point(30.0);
        // Half the rays aim into the cloud, half anywhere; some with a finite tmax.
        let d = if i % 2 == 0 { (rng.point(15.0) - o).normalize() } else { rng.dir() };
        let mut ray = Ray::new(o, d);
        if i % 5 == 0 {
            ray.tmax = rng.range(1.0, 40.0);
        }
        let a = accel.closest_hit(&ray);
        let b = brute_force_closest(shapes, &ray);
        hits += same_hit(i, a, b) as usize;
        assert_eq!(accel.occluded(&ray), b.is_some(), "ray {i}: occluded disagrees");
    }
    assert!(hits > 5000, "too few hits ({hits}) to mean anything");
}

#[test]
fn empty_scene_misses_everything() {
    let accel = Accel::build(&[]);
    let ray = Ray::new(Vec3A::ZERO, Vec3A::X);
    assert!(accel.closest_hit(&ray).is_none());
    assert!(!accel.occluded(&ray));
}

#[test]
fn occluded_by_sees_each_blocker_once() {
    // Five parallel slabs (pairs of triangles) along x: the visitor must see ten triangles once each.
    let mut shapes = Vec::new();
    for k in 0..5 {
        let x = k as f32 + 1.0;
        let (a, b, c, d) =
            (vec3a(x, -1.0, -1.0), vec3a(x, 1.0, -1.0), vec3a(x, 1.0, 1.0), vec3a(x, -1.0, 1.0));
        shapes.push(Shape::Triangle(Triangle::new(a, b, c)));
        shapes.push(Shape::Triangle(Triangle::new(a, c, d)));
    }
    let accel = Accel::build(&shapes);
    let mut seen = Vec::new();
    let ray = Ray::segment(vec3a(0.0, 0.3, 0.2), Vec3A::X, 10.0);
    let stopped = accel.occluded_by(&ray, |p, _| {
        seen.push(p);
        glint::accel::Visit::Continue
    });
    assert!(!stopped);
    seen.sort();
    // The ray at (y, z) = (0.3, 0.2) is in triangle a-b-c (y > z side) of every slab: 0, 2, 4, 6, 8.
    assert_eq!(seen, vec![0, 2, 4, 6, 8]);
}

/// Double-precision ray-sphere distance (plain quadratic, f64).
fn sphere_t64(s: &Sphere, o: Vec3A, d: Vec3A) -> Option<f64> {
    let (o, d, c) = (o.as_dvec3(), d.as_dvec3(), s.center.as_dvec3());
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - (s.radius as f64).powi(2));
    if disc < 0.0 {
        return None;
    }
    let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
    [t0, t1].into_iter().find(|&t| t > 0.0)
}

#[test]
fn sphere_distances_match_double_precision_at_every_scale() {
    let mut rng = Rng(7);
    for scale in [1e-3f32, 1e-1, 1.0, 1e2, 1e4] {
        for _ in 0..2000 {
            let far = rng.point(100.0 * scale);
            let s = Sphere::new(far, scale * rng.range(0.5, 2.0));
            let o = far + rng.point(10.0 * scale);
            let d = (far + rng.point(scale) - o).normalize();
            let got = s.intersect(&Ray::new(o, d)).map(|h| h.t as f64);
            let want = sphere_t64(&s, o, d);
            match (got, want) {
                (Some(g), Some(w)) => {
                    assert!((g - w).abs() <= 1e-4 * w.max(scale as f64), "scale {scale}: {g} vs {w}")
                }
                (None, None) => {}
                // Tangent rays may differ in f32; they must be tangent then.
                (g, w) => {
                    let oc = (o - s.center).as_dvec3();
                    let b = oc.dot(d.as_dvec3());
                    let miss_dist = (oc.length_squared() - b * b).max(0.0).sqrt();
                    assert!(
                        (miss_dist - s.radius as f64).abs() < 1e-4 * s.radius as f64,
                        "scale {scale}: {g:?} vs {w:?}, not tangent"
                    );
                }
            }
        }
    }
}

/// A one-primitive scene, to get the same surface the tracer sees.
fn scene_of(shape: Shape) -> glint::Scene {
    let cam = glint::camera::Camera::look_at(Vec3A::Z, Vec3A::ZERO, Vec3A::Y, 40.0).unwrap();
    let mut b = SceneBuilder::new(cam, Default::default());
    let m = b.default_material();
    match shape {
        Shape::Sphere(s) => b.add_sphere(s.center, s.radius, false, m),
        Shape::Cone(c) => b.add_cone(c, m),
        Shape::Triangle(t) => assert!(b.add_triangle(t, None, None, m)),
    }
    b.finish().0
}

#[test]
fn spawned_rays_do_not_reintersect_their_surface() {
    let mut rng = Rng(42);
    let mut checked = 0;
    for scale in [1e-3f32, 1e-1, 1.0, 1e2, 1e4] {
        for k in 0..400 {
            let far = rng.point(1000.0 * scale);
            let shape = if k % 2 == 0 {
                Shape::Sphere(Sphere::new(far, scale))
            } else {
                Shape::Triangle(Triangle::new(far, far + rng.point(scale), far + rng.point(scale)))
            };
            let scene = scene_of(shape);
            // Outside the sphere: from inside, the reflection off the far wall rightly hits it again.
            let o = far + rng.dir() * rng.range(1.5, 5.0) * scale;
            let target = match shape {
                Shape::Sphere(s) => s.center + 0.9 * s.radius * rng.dir(),
                Shape::Triangle(t) => t.point_at(rng.range(0.05, 0.45), rng.range(0.05, 0.45)),
                Shape::Cone(_) => unreachable!("only spheres and triangles here"),
            };
            let ray = Ray::new(o, (target - o).normalize());
            let Some(hit) = scene.accel.closest_hit(&ray) else { continue };
            let s = scene.surface(&hit, &ray);
            let ng = if ray.dir.dot(s.ng) < 0.0 { s.ng } else { -s.ng };
            // Reflected ray, and a shadow ray to a random point on the same side: the surface
            // faces them away (sphere: convex; triangle: flat), so nothing may be hit.
            let refl = glint::shade::reflect(ray.dir, ng);
            let r = Ray::new(offset_ray_origin(s.p, ng), refl);
            assert!(scene.accel.closest_hit(&r).is_none(), "scale {scale}: reflected ray re-hit {shape:?}");
            let mut l = rng.dir();
            if l.dot(ng) < 0.0 {
                l = -l;
            }
            let sh = Ray::segment(offset_ray_origin(s.p, ng), l, 1e3 * scale);
            assert!(!scene.accel.occluded(&sh), "scale {scale}: shadow ray self-occluded");
            // A ray into the sphere must find its far side, a chord away, not its own entry point.
            if let Shape::Sphere(sp) = shape {
                if ray.dir.dot(s.ng) < 0.0 {
                    let t = glint::shade::refract(ray.dir, ng, 1.0 / 1.5).unwrap();
                    let inside = Ray::new(offset_ray_origin(s.p, -ng), t);
                    let h2 = scene.accel.closest_hit(&inside).expect("refracted ray escaped the sphere");
                    // The far side, a chord away from the (offset) origin, not the entry point.
                    let want = sphere_t64(&sp, inside.origin, t).expect("origin is inside");
                    assert!(
                        (h2.t as f64 - want).abs() < 1e-3 * sp.radius as f64,
                        "scale {scale}: far side at {} vs {want}",
                        h2.t
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 1500);
}

#[test]
fn rays_through_a_shared_edge_never_slip_between() {
    // A quad split along its diagonal x = y; rays aimed at points of the diagonal, exactly and from
    // oblique origins, must hit one of the two triangles.
    let (a, b, c, d) =
        (vec3a(0.0, 0.0, 0.0), vec3a(1.0, 0.0, 0.0), vec3a(1.0, 1.0, 0.0), vec3a(0.0, 1.0, 0.0));
    let shapes = [Shape::Triangle(Triangle::new(a, b, c)), Shape::Triangle(Triangle::new(a, c, d))];
    let accel = Accel::build(&shapes);
    let mut rng = Rng(3);
    for i in 1..10_000 {
        let s = i as f32 / 10_000.0;
        // Straight down onto the edge: the edge point is exactly representable.
        let ray = Ray::new(vec3a(s, s, 1.0), vec3a(0.0, 0.0, -1.0));
        assert!(accel.closest_hit(&ray).is_some(), "axis ray at s = {s} slipped through");
        // From anywhere above, through a point of the edge.
        let o = vec3a(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(0.1, 3.0));
        let ray = Ray::new(o, (vec3a(s, s, 0.0) - o).normalize());
        assert!(accel.closest_hit(&ray).is_some(), "oblique ray at s = {s} slipped through");
    }
}

/// A closed triangulated sphere: an octahedron subdivided `levels` times, pushed onto the sphere.
fn tessellated_sphere(levels: u32) -> Vec<Shape> {
    let v = [Vec3A::X, Vec3A::Y, Vec3A::Z, -Vec3A::X, -Vec3A::Y, -Vec3A::Z];
    let mut tris: Vec<[Vec3A; 3]> = vec![
        [v[0], v[1], v[2]],
        [v[1], v[3], v[2]],
        [v[3], v[4], v[2]],
        [v[4], v[0], v[2]],
        [v[1], v[0], v[5]],
        [v[3], v[1], v[5]],
        [v[4], v[3], v[5]],
        [v[0], v[4], v[5]],
    ];
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                // Midpoints are computed from the same two endpoints on both sides of an edge, and
                // normalised identically, so neighbouring triangles share vertices bit for bit.
                let mid = |p: Vec3A, q: Vec3A| ((p + q) * 0.5).normalize();
                let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    tris.into_iter().map(|[a, b, c]| Shape::Triangle(Triangle::new(a, b, c))).collect()
}

#[test]
fn rays_from_inside_a_closed_mesh_never_escape() {
    let shapes = tessellated_sphere(5); // 8192 triangles
    let accel = Accel::build(&shapes);
    let mut rng = Rng(11);
    let mut leaks = 0;
    for _ in 0..200_000 {
        let o = rng.point(0.5);
        let ray = Ray::new(o, rng.dir());
        if accel.closest_hit(&ray).is_none() {
            leaks += 1;
        }
    }
    // Also straight through every vertex from the centre: the worst case for a non-watertight test.
    for s in &shapes {
        if let Shape::Triangle(t) = s {
            for p in t.vertices() {
                if accel.closest_hit(&Ray::new(Vec3A::ZERO, p.normalize())).is_none() {
                    leaks += 1;
                }
            }
        }
    }
    assert_eq!(leaks, 0);
}

#[test]
fn instances_agree_with_their_flattened_copies() {
    use glam::{Affine3A, Quat, Vec3};
    use glint::accel::Instance;
    let mut rng = Rng(77);
    let mesh: Vec<Shape> = (0..400)
        .map(|_| {
            let c = rng.point(2.0);
            Shape::Triangle(Triangle::new(c, c + rng.point(0.5), c + rng.point(0.5)))
        })
        .collect();
    let transforms: Vec<Affine3A> = (0..6)
        .map(|k| {
            let s = if k % 2 == 0 { Vec3::splat(rng.range(0.5, 2.0)) } else { Vec3::new(-1.5, 0.7, 1.2) };
            let r = Quat::from_euler(
                glam::EulerRot::XYZ,
                rng.range(0.0, 6.0),
                rng.range(0.0, 6.0),
                rng.range(0.0, 6.0),
            );
            Affine3A::from_scale_rotation_translation(s, r, Vec3::from(rng.point(8.0)))
        })
        .collect();
    let instances: Vec<Instance> = transforms.iter().map(|&t| Instance { mesh: 0, to_world: t }).collect();
    let accel = Accel::build_with_instances(&[], &[&mesh[..]], &instances);
    // The flattened twin: every triangle of every copy, in world space.
    let mut flat = Vec::new();
    for t in &transforms {
        for s in &mesh {
            let Shape::Triangle(tri) = s else { unreachable!() };
            flat.push(Shape::Triangle(Triangle::new(
                t.transform_point3a(tri.vertices()[0]),
                t.transform_point3a(tri.vertices()[1]),
                t.transform_point3a(tri.vertices()[2]),
            )));
        }
    }
    let (mut hits, mut disagree) = (0, 0);
    for _ in 0..20_000 {
        let o = rng.point(15.0);
        let ray = Ray::new(o, (rng.point(8.0) - o).normalize());
        let a = accel.closest_hit(&ray);
        let b = brute_force_closest(&flat, &ray);
        // The two queries of the same structure agree exactly.
        assert_eq!(accel.occluded(&ray), a.is_some());
        match (a, b) {
            (Some(a), Some(b)) => {
                hits += 1;
                let same = (a.prim as usize) * mesh.len() + a.sub as usize == b.prim as usize;
                if !same || (a.t - b.t).abs() > 1e-4 * b.t.max(1.0) {
                    disagree += 1;
                }
            }
            (None, None) => {}
            _ => disagree += 1,
        }
    }
    assert!(hits > 3000, "{hits}");
    // Rounding differs between moving rays and moving vertices: only grazing rays may disagree.
    assert!(disagree * 1000 <= hits, "{disagree} of {hits} disagree");
}

/// A build's per-primitive passes run in parallel from 65,536 primitives on: the BVH must come
/// out the same whatever the number of threads. Every triangle is there twice, so that which copy
/// a ray reports depends on the BVH's order.
#[test]
fn large_builds_are_the_same_whatever_the_thread_count() {
    let mut rng = Rng(0xD1B54A32D192ED03);
    let mut shapes = Vec::with_capacity(600_000);
    for _ in 0..300_000 {
        let c = rng.point(50.0);
        let t = Shape::Triangle(Triangle::new(c, c + rng.point(0.5), c + rng.point(0.5)));
        shapes.push(t);
        shapes.push(t);
    }
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
        pool.install(|| Accel::build(&shapes))
    };
    let (one, three) = (build(1), build(3));
    assert_eq!(one.node_count(), three.node_count());
    let mut hits = 0;
    for i in 0..20_000 {
        let o = rng.point(60.0);
        let ray = Ray::new(o, (rng.point(40.0) - o).normalize());
        let (a, b) = (one.closest_hit(&ray), three.closest_hit(&ray));
        assert_eq!(a, b, "ray {i}");
        hits += a.is_some() as u32;
    }
    assert!(hits > 2000, "too few hits ({hits}) to mean anything");
}

/// Leaves full of triangles, as the four-wide packs hold them: a closed fan of thin triangles
/// around shared vertices (leaves of five to eight triangles leave packs partly used), with rays
/// through the shared vertices and edges, where lanes go to the scalar test. Each answer is the
/// brute-force one, the transparent-shadow visitor sees exactly the triangles brute force finds
/// along the segment, each once, and the shapes come back out of the packs exactly as given.
#[test]
fn packed_leaves_agree_with_brute_force() {
    let mut rng = Rng(0x2545F4914F6CDD1D);
    let mut shapes = Vec::new();
    let mut vertices = Vec::new();
    for _ in 0..40 {
        // A cone of 24 triangles around an apex, above a ring.
        let apex = rng.point(10.0);
        let ring: Vec<Vec3A> = (0..24)
            .map(|k| {
                let a = k as f32 / 24.0 * std::f32::consts::TAU;
                apex + vec3a(a.cos(), -1.0, a.sin()) * rng.range(0.5, 1.0)
            })
            .collect();
        for k in 0..24 {
            shapes.push(Shape::Triangle(Triangle::new(apex, ring[k], ring[(k + 1) % 24])));
        }
        vertices.push(apex);
        vertices.extend(ring.iter().copied());
    }
    for width in [Width::Widest, Width::Four] {
        let accel = Accel::build_width(&shapes, width);
        let back: Vec<Shape> = accel.shapes().into_iter().map(|(_, s)| s).collect();
        assert_eq!(back, shapes, "the packs give back the triangles exactly");
        packed_agree(&accel, &shapes, &vertices, &mut rng);
    }
}

fn packed_agree(accel: &Accel, shapes: &[Shape], vertices: &[Vec3A], rng: &mut Rng) {
    let mut hits = 0;
    for i in 0..20_000 {
        let o = rng.point(20.0);
        // Through a shared vertex, the middle of a shared edge, or anywhere.
        let v = vertices[(rng.next() * vertices.len() as f32) as usize % vertices.len()];
        let w = vertices[(rng.next() * vertices.len() as f32) as usize % vertices.len()];
        let target = match i % 3 {
            0 => v,
            1 => (v + w) * 0.5,
            _ => rng.point(10.0),
        };
        let Some(d) = (target - o).try_normalize() else { continue };
        let mut ray = Ray::new(o, d);
        if i % 4 == 0 {
            ray.tmax = rng.range(1.0, 40.0);
        }
        let a = accel.closest_hit(&ray);
        let b = brute_force_closest(shapes, &ray);
        hits += same_hit(i, a, b) as usize;
        let w = glint::geometry::WatertightRay::new(ray.dir);
        let mut want: Vec<u32> =
            (0..shapes.len() as u32).filter(|&k| shapes[k as usize].intersect(&ray, &w).is_some()).collect();
        let mut seen = Vec::new();
        accel.occluded_by(&ray, |p, _| {
            seen.push(p);
            glint::accel::Visit::Continue
        });
        seen.sort();
        want.sort();
        assert_eq!(seen, want, "ray {i}: blockers");
    }
    assert!(hits > 3000, "too few hits ({hits}) to mean anything");
}

/// Eye rays traced eight at a time (`closest_hits`, a packet through the 8-wide tree) find what
/// brute force finds for each ray alone, bit for bit: rays from one eye through neighbouring
/// points of a grid, some with a finite `tmax` of their own, some lanes left out (and a NaN ray
/// in one of them), over triangles, spheres and cones; and rays of mixed directions, which
/// cannot go as one packet and are traced one by one.
#[test]
fn packets_agree_with_brute_force() {
    use glint::accel::PACKET;
    use glint::geometry::Cone;
    let mut rng = Rng(0xD1B54A32D192ED03);
    let mut shapes = random_shapes(&mut rng, 2400);
    for _ in 0..300 {
        let base = rng.point(20.0);
        let apex = base + rng.point(2.0);
        if let Some(c) = Cone::new(base, rng.range(0.0, 0.8), apex, rng.range(0.05, 0.8), false) {
            shapes.push(Shape::Cone(c));
        }
    }
    let accel = Accel::build_width(&shapes, Width::Widest);
    let (mut hits, mut all_missed) = (0, 0);
    for i in 0..6_000 {
        let eye = rng.point(35.0);
        // Every fifth packet looks away from the scene, so that whole packets miss its box.
        let aim = if i % 5 == 1 { 3.0 * eye } else { rng.point(12.0) };
        let (du, dv) = (rng.point(0.05), rng.point(0.05));
        let coherent = i % 4 != 0;
        let mut rays: [Ray; PACKET] = std::array::from_fn(|k| {
            let d = if coherent { aim + du * k as f32 + dv * (k % 3) as f32 - eye } else { rng.dir() };
            Ray::new(eye, d.normalize())
        });
        for (k, r) in rays.iter_mut().enumerate() {
            if (i + k) % 7 == 0 {
                r.tmax = rng.range(1.0, 60.0);
            }
        }
        // Lanes out of the packet: every ninth packet drops two, one of them a NaN ray; every
        // eleventh drops the first, its ray turned round (the lanes left out may hold anything).
        let mut active = (1u32 << PACKET) - 1;
        if i % 9 == 0 {
            active &= !0b1001_0000;
            rays[4].dir = Vec3A::NAN;
        }
        if i % 11 == 0 {
            active &= !1;
            rays[0].dir = -rays[0].dir;
        }
        let mut got = [None; PACKET];
        accel.closest_hits(&rays, active, &mut got);
        all_missed += got.iter().all(Option::is_none) as usize;
        for k in 0..PACKET {
            if active & (1 << k) == 0 {
                assert!(got[k].is_none(), "packet {i}: lane {k} was left out but answered");
                continue;
            }
            let want = brute_force_closest(&shapes, &rays[k]);
            hits += same_hit(i * PACKET + k, got[k], want) as usize;
            assert_eq!(
                format!("{:?}", got[k]),
                format!("{:?}", accel.closest_hit(&rays[k])),
                "packet {i} lane {k}"
            );
        }
    }
    assert!(hits > 8_000, "too few hits ({hits}) to mean anything");
    // That the packet path ran (where the CPU has an 8-wide tree) and mixed directions went one
    // by one is the unit test `accel::tests::packets_go_together_where_they_can`.
    assert!(all_missed > 300, "only {all_missed} packets missed everything");
}

/// A shadow ray multiplies `kt` for every surface it crosses, analytic or tessellated: through
/// a sphere it crosses twice, as it crosses a closed mesh of the same sphere twice (rays near
/// the silhouette aside, where the tessellation's surface lies elsewhere); a segment that ends
/// inside the sphere (a light inside) crosses it once, as a segment that starts inside does.
#[test]
fn shadow_rays_cross_an_analytic_sphere_as_often_as_its_tessellation() {
    use glint::accel::Visit;
    let (c, r) = (Vec3A::new(0.0, 1.0, 0.0), 1.0f32);
    let sphere = [Shape::Sphere(Sphere::new(c, r))];
    // A UV sphere of 256 × 128 quads, each two triangles, vertices on the sphere.
    let (nu, nv) = (256, 128);
    let at = |i: usize, j: usize| {
        let (th, ph) =
            (j as f32 / nv as f32 * std::f32::consts::PI, i as f32 / nu as f32 * std::f32::consts::TAU);
        c + r * Vec3A::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin())
    };
    let mut mesh = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, cc, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            for t in [Triangle::new(a, b, cc), Triangle::new(a, cc, d)] {
                if !t.is_degenerate() {
                    mesh.push(Shape::Triangle(t));
                }
            }
        }
    }
    let (analytic, tessellated) = (Accel::build(&sphere), Accel::build(&mesh));
    let count = |accel: &Accel, ray: &Ray| {
        let mut n = 0;
        accel.occluded_by(ray, |_, _| {
            n += 1;
            Visit::Continue
        });
        n
    };
    let mut rng = Rng(0xC0FFEE);
    let (mut same, mut through, mut total) = (0, 0, 0);
    for _ in 0..4000 {
        // From the floor under the sphere towards a light above it.
        let p = Vec3A::new(rng.range(-1.5, 1.5), 0.0, rng.range(-1.5, 1.5));
        let light = Vec3A::new(rng.range(-1.0, 1.0), 6.0, rng.range(-1.0, 1.0));
        let ray = Ray::segment(p, (light - p).normalize(), (light - p).length());
        let (a, b) = (count(&analytic, &ray), count(&tessellated, &ray));
        assert!(a <= 2 && b <= 2);
        same += (a == b) as usize;
        through += (a == 2) as usize;
        total += 1;
    }
    assert!(through > 1000, "only {through} rays through the sphere");
    assert!(same * 100 >= total * 97, "{same} of {total} rays cross both alike");
    // A light inside the sphere: the segment from outside crosses its surface once.
    // (Off the poles, where all of a fan's triangles meet in one vertex.)
    let p = Vec3A::new(0.11, -2.0, 0.17);
    let ray = Ray::segment(p, Vec3A::Y, 3.0);
    assert_eq!((count(&analytic, &ray), count(&tessellated, &ray)), (1, 1));
    // From inside to a light outside: once.
    let ray = Ray::segment(c, Vec3A::X, 5.0);
    assert_eq!(count(&analytic, &ray), 1);
}
