//! Polygons to triangles: ear clipping in the polygon's plane (concave polygons included; the
//! gears of the SPD have 144-vertex concave faces, which a fan would cover wrongly).
//!
//! Eberly, "Triangulation by Ear Clipping" (Geometric Tools, 2002): a vertex is an ear when it is
//! convex and no other vertex lies in the triangle it forms with its neighbours; only reflex
//! vertices need testing. Clipping ears one by one triangulates any simple polygon.

use glam::{DVec2, DVec3, Vec3A};

/// The polygon's normal by Newell's method: its length is twice the polygon's area, its direction
/// follows the vertex order (counter-clockwise seen from the side it points to). Exact for
/// non-convex polygons too, unlike the cross product of the first two edges.
pub fn newell_normal(v: &[Vec3A]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for i in 0..v.len() {
        let (a, b) = (v[i].as_dvec3(), v[(i + 1) % v.len()].as_dvec3());
        n += DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    n
}

/// How triangulating a polygon went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Triangulation {
    /// Vertex indices, each triangle in the polygon's own winding.
    pub triangles: Vec<[usize; 3]>,
    /// The polygon was not simple (self-intersecting or with overlapping edges): some triangles
    /// were cut where no ear existed, and may cover area outside it.
    pub not_simple: bool,
}

/// The map of a polygon's points onto the plane of the two axes other than its normal's dominant
/// one, in an order that keeps the winding counter-clockwise (positive area) in 2D; `None` when
/// the polygon has no normal (fewer than three vertices, all collinear, or non-finite ones).
fn plane_projection(v: &[Vec3A]) -> Option<impl Fn(&Vec3A) -> DVec2> {
    if v.len() < 3 || v.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let n = newell_normal(v);
    if !n.is_finite() || n.length_squared() <= 0.0 {
        return None;
    }
    let na = n.abs();
    let drop = if na.x >= na.y && na.x >= na.z {
        0
    } else if na.y >= na.z {
        1
    } else {
        2
    };
    let (i, j) = [(1, 2), (2, 0), (0, 1)][drop];
    let flip = n[drop] < 0.0;
    Some(move |p: &Vec3A| {
        let p = p.as_dvec3();
        if flip {
            DVec2::new(p[j], p[i])
        } else {
            DVec2::new(p[i], p[j])
        }
    })
}

/// Twice the signed area of the 2D triangle `a, b, c` (positive counter-clockwise).
fn cross(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - b)
}

/// [`triangulate`]'s answer for a polygon of three vertices, without its buffers: `None` where it
/// gives `None`, else whether its one triangle (`[0, 1, 2]`) is there. The SPD's tetra, mount and
/// teapots are made of such polygons, and triangulating each through the general loop, with its
/// three allocations, was a quarter of tetra's parse.
pub fn triangle(v: &[Vec3A; 3]) -> Option<bool> {
    let project = plane_projection(v)?;
    let [a, b, c] = v.each_ref().map(project);
    // As the general loop's: a repeated point leaves fewer than three, and then no area.
    if a == b || b == c || a == c {
        return None;
    }
    Some(cross(a, b, c) != 0.0)
}

/// Triangulates a planar polygon. `None` when it has no area (fewer than three distinct vertices,
/// all collinear, or non-finite coordinates).
pub fn triangulate(v: &[Vec3A]) -> Option<Triangulation> {
    let project = plane_projection(v)?;
    let pts: Vec<DVec2> = v.iter().map(project).collect();
    // Consecutive duplicates carry no area and confuse the convexity test.
    let mut idx: Vec<usize> = Vec::with_capacity(v.len());
    for k in 0..v.len() {
        if idx.last().is_none_or(|&l| pts[l] != pts[k]) {
            idx.push(k);
        }
    }
    while idx.len() > 1 && pts[idx[0]] == pts[idx[idx.len() - 1]] {
        idx.pop();
    }
    if idx.len() < 3 {
        return None;
    }
    let mut out = Triangulation { triangles: Vec::with_capacity(idx.len() - 2), not_simple: false };
    let mut start = 0;
    while idx.len() > 3 {
        let m = idx.len();
        let reflex: Vec<usize> = (0..m)
            .filter(|&k| cross(pts[idx[(k + m - 1) % m]], pts[idx[k]], pts[idx[(k + 1) % m]]) < 0.0)
            .map(|k| idx[k])
            .collect();
        let is_ear = |k: usize| {
            let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let (pa, pb, pc) = (pts[a], pts[b], pts[c]);
            cross(pa, pb, pc) > 0.0
                && !reflex.iter().any(|&r| {
                    r != a && r != b && r != c && {
                        let q = pts[r];
                        q != pa
                            && q != pb
                            && q != pc
                            && cross(pa, pb, q) >= 0.0
                            && cross(pb, pc, q) >= 0.0
                            && cross(pc, pa, q) >= 0.0
                    }
                })
        };
        // Look for an ear from where the last one was: ears cluster, which keeps this near O(n²).
        let found = (0..m).map(|o| (start + o) % m).find(|&k| is_ear(k));
        let k = match found {
            Some(k) => k,
            None => {
                // No strict ear: drop a collinear vertex if there is one (no area is lost) ...
                if let Some(k) = (0..m)
                    .find(|&k| cross(pts[idx[(k + m - 1) % m]], pts[idx[k]], pts[idx[(k + 1) % m]]) == 0.0)
                {
                    idx.remove(k);
                    start = k.min(idx.len() - 1);
                    continue;
                }
                // ... else the polygon is not simple: cut at the first convex vertex, or any.
                out.not_simple = true;
                (0..m)
                    .find(|&k| cross(pts[idx[(k + m - 1) % m]], pts[idx[k]], pts[idx[(k + 1) % m]]) > 0.0)
                    .unwrap_or(0)
            }
        };
        out.triangles.push([idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]]);
        idx.remove(k);
        start = if k == 0 { 0 } else { k - 1 };
    }
    if cross(pts[idx[0]], pts[idx[1]], pts[idx[2]]) != 0.0 {
        out.triangles.push([idx[0], idx[1], idx[2]]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::vec3a;

    #[test]
    fn square_gives_two_triangles() {
        let v = [vec3a(0.0, 0.0, 0.0), vec3a(1.0, 0.0, 0.0), vec3a(1.0, 1.0, 0.0), vec3a(0.0, 1.0, 0.0)];
        let t = triangulate(&v).unwrap();
        assert_eq!(t.triangles.len(), 2);
        assert!(!t.not_simple);
    }

    /// `triangle` answers as `triangulate` does for every polygon of three vertices: random ones
    /// at scales 1e-3 to 1e3, slivers, repeated and collinear vertices, points that project onto
    /// one another, and NaN or infinite coordinates.
    #[test]
    fn triangle_answers_as_triangulate() {
        let mut rng = crate::test_rng::Rng(0xd1b5_4a32_d192_ed03);
        let (mut kept, mut none) = (0, 0);
        for case in 0..50_000 {
            let s = 10f32.powf(rng.f() * 6.0 - 3.0);
            let mut v = [rng.v(s), rng.v(s), rng.v(s)];
            match case % 8 {
                0 => v[2] = v[0] + (v[1] - v[0]) * rng.f(), // collinear
                1 => v[2] = v[(case / 8) % 2],              // repeated
                2 => v[2] = v[0] + (v[1] - v[0]) * rng.f() + rng.v(s * 1e-6), // sliver
                3 => v[(case / 8) % 3].x = [f32::NAN, f32::INFINITY][(case / 24) % 2],
                4 => v[2] = v[1] + vec3a(0.0, 0.0, s * 1e-30), // the same point seen along z
                _ => {}
            }
            let want = triangulate(&v).map(|t| {
                assert!(!t.not_simple);
                match t.triangles[..] {
                    [] => false,
                    [[0, 1, 2]] => true,
                    ref other => panic!("case {case}: {other:?}"),
                }
            });
            assert_eq!(triangle(&v), want, "case {case}: {v:?}");
            match want {
                Some(true) => kept += 1,
                _ => none += 1,
            }
        }
        assert!(kept > 30_000 && none > 10_000, "kept {kept}, none {none}");
    }

    #[test]
    fn collinear_is_none() {
        let v = [vec3a(0.0, 0.0, 0.0), vec3a(1.0, 1.0, 1.0), vec3a(2.0, 2.0, 2.0)];
        assert!(triangulate(&v).is_none());
    }
}
