//! Ear clipping: the triangles cover the polygon exactly (same area, none outside it), for a
//! generated gear outline and for every polygon of the SPD's gears scenes when ../shared is there.

use glam::{vec3a, DVec2, Vec3A};
use glint::geometry::polygon::triangulate;

/// Shoelace area of the polygon projected onto the plane orthogonal to `drop` (absolute).
fn projected(v: &[Vec3A], drop: usize) -> Vec<DVec2> {
    let (i, j) = [(1, 2), (2, 0), (0, 1)][drop];
    v.iter().map(|p| DVec2::new(p[i] as f64, p[j] as f64)).collect()
}

fn shoelace(p: &[DVec2]) -> f64 {
    (0..p.len()).map(|k| p[k].perp_dot(p[(k + 1) % p.len()])).sum::<f64>() * 0.5
}

/// Even-odd point-in-polygon.
fn inside(p: &[DVec2], q: DVec2) -> bool {
    let mut c = false;
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        if (a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x {
            c = !c;
        }
    }
    c
}

/// Checks one polygon: triangle areas sum to the polygon's, every triangle's centroid is inside,
/// and each keeps the polygon's orientation.
fn check(v: &[Vec3A]) {
    let t = triangulate(v).expect("polygon with area");
    assert!(!t.not_simple);
    let n = glint::geometry::polygon::newell_normal(v);
    let drop = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
        0
    } else if n.y.abs() >= n.z.abs() {
        1
    } else {
        2
    };
    let p = projected(v, drop);
    let area = shoelace(&p).abs();
    let mut sum = 0.0;
    for [a, b, c] in &t.triangles {
        let tri = [p[*a], p[*b], p[*c]];
        let ta = shoelace(&tri);
        assert!(ta * shoelace(&p) >= 0.0, "a triangle is flipped");
        sum += ta.abs();
        let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
        if ta.abs() > 1e-9 * area {
            assert!(inside(&p, centroid), "triangle {:?} lies outside the polygon", [a, b, c]);
        }
    }
    assert!((sum - area).abs() <= 1e-6 * area, "area {sum} vs {area}");
}

#[test]
fn a_gear_outline_is_covered_exactly() {
    // 36 teeth, 4 vertices a tooth: a 144-vertex concave outline like the SPD's gear faces,
    // tilted out of the coordinate planes.
    let mut v = Vec::new();
    for k in 0..36 {
        for (j, r) in [(0.0, 1.0), (0.2, 1.2), (0.5, 1.2), (0.7, 1.0)] {
            let a = (k as f64 + j) * std::f64::consts::TAU / 36.0;
            let (x, y) = (r * a.cos(), r * a.sin());
            v.push(vec3a(x as f32, (0.3 * y) as f32, (0.95 * y) as f32 + 2.0));
        }
    }
    assert_eq!(v.len(), 144);
    check(&v);
    let reversed: Vec<Vec3A> = v.iter().rev().copied().collect();
    check(&reversed);
}

#[test]
fn collinear_vertices_and_duplicates_are_harmless() {
    let v = [
        vec3a(0.0, 0.0, 0.0),
        vec3a(1.0, 0.0, 0.0),
        vec3a(2.0, 0.0, 0.0),
        vec3a(2.0, 0.0, 0.0),
        vec3a(2.0, 2.0, 0.0),
        vec3a(1.0, 1.0, 0.0),
        vec3a(0.0, 2.0, 0.0),
    ];
    check(&v);
}

#[test]
#[ignore = "needs the SPD's gears_1 and gears_2 beside the repository, in ../shared/scenes/spd"]
fn every_spd_gears_polygon_is_covered_exactly() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/spd");
    let files = ["gears_1.nff", "gears_2.nff"];
    let mut polygons = 0;
    for f in files {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let mut tok = text.split_whitespace();
        while let Some(t) = tok.next() {
            if t == "p" {
                let n: usize = tok.next().unwrap().parse().unwrap();
                let v: Vec<Vec3A> = (0..n)
                    .map(|_| {
                        let mut c = || tok.next().unwrap().parse::<f32>().unwrap();
                        vec3a(c(), c(), c())
                    })
                    .collect();
                check(&v);
                polygons += 1;
            }
        }
    }
    assert!(polygons > 1000, "{polygons}");
}
