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

/// The most vertices a polygon may have: ear clipping costs O(n²) or more, and the SPD's largest
/// polygon has 144, so anything near this is hostile input rather than a scene.
pub const MAX_VERTICES: usize = 16384;

/// How triangulating a polygon went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Triangulation {
    /// Vertex indices, each triangle in the polygon's own winding.
    pub triangles: Vec<[usize; 3]>,
    /// The polygon was not simple (self-intersecting or with overlapping edges): some triangles
    /// were cut where no ear existed, and may cover area outside it.
    pub not_simple: bool,
}

/// Triangulates a planar polygon. `None` when it has no area (fewer than three distinct vertices,
/// all collinear, or non-finite coordinates).
pub fn triangulate(v: &[Vec3A]) -> Option<Triangulation> {
    if v.len() < 3 || v.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let n = newell_normal(v);
    if !n.is_finite() || n.length_squared() <= 0.0 {
        return None;
    }
    // Project onto the plane of the two axes other than the normal's dominant one, in an order
    // that keeps the winding counter-clockwise (positive area) in 2D.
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
    let pts: Vec<DVec2> = v
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            if flip {
                DVec2::new(p[j], p[i])
            } else {
                DVec2::new(p[i], p[j])
            }
        })
        .collect();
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
    let cross = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - b);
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

    #[test]
    fn collinear_is_none() {
        let v = [vec3a(0.0, 0.0, 0.0), vec3a(1.0, 1.0, 1.0), vec3a(2.0, 2.0, 2.0)];
        assert!(triangulate(&v).is_none());
    }
}
