//! Wavefront OBJ meshes through tobj: triangulated, one index per vertex, transformed into the
//! scene, degenerate triangles dropped and counted.

use super::SceneBuilder;
use crate::geometry::Triangle;
use glam::{Affine3A, Vec3A};
use std::io::BufReader;
use std::path::Path;

/// What loading a mesh did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshStats {
    pub triangles: usize,
    /// Triangles with zero area or a non-finite vertex, after the transform.
    pub dropped: usize,
}

/// Loads the OBJ at `path`, transforms it by `transform` and adds its triangles with `material`.
/// Vertex normals, when the file has them, give smooth shading; texture coordinates are kept.
/// MTL files are not read here (the scene gives the material).
pub fn load_obj(
    path: &Path,
    transform: &Affine3A,
    material: u32,
    b: &mut SceneBuilder,
) -> Result<MeshStats, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    // Keep `..Default::default()`: some fields exist only with some tobj features (NOTES-obvhs.md).
    #[allow(clippy::needless_update)]
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // The material loader refuses: tobj's own MTL reader panics on some valid files (NOTES-obvhs.md).
    let (models, _) =
        tobj::load_obj_buf(&mut BufReader::new(file), &opts, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| format!("{e}"))?;

    let linear = transform.matrix3;
    // Normals transform by the inverse transpose; a mirroring transform flips the winding, which
    // is undone so that the geometric normal stays outward.
    let normal_m = linear.inverse().transpose();
    let mirrored = linear.determinant() < 0.0;
    let mut stats = MeshStats::default();
    for model in &models {
        let m = &model.mesh;
        let vertex = |i: u32| -> Option<Vec3A> {
            let i = i as usize * 3;
            m.positions.get(i..i + 3).map(|p| transform.transform_point3a(Vec3A::new(p[0], p[1], p[2])))
        };
        let has_normals = m.normals.len() == m.positions.len();
        let has_uvs = m.texcoords.len() * 3 == m.positions.len() * 2;
        for tri in m.indices.chunks_exact(3) {
            stats.triangles += 1;
            let mut idx = [tri[0], tri[1], tri[2]];
            if mirrored {
                idx.swap(1, 2);
            }
            let (Some(p0), Some(p1), Some(p2)) = (vertex(idx[0]), vertex(idx[1]), vertex(idx[2])) else {
                stats.dropped += 1;
                continue;
            };
            let normals = has_normals.then(|| {
                idx.map(|i| {
                    let i = i as usize * 3;
                    let n = Vec3A::new(m.normals[i], m.normals[i + 1], m.normals[i + 2]);
                    (normal_m * n).normalize_or_zero()
                })
            });
            // A normal that is zero or non-finite after the transform makes the face flat instead.
            let normals = normals.filter(|ns| ns.iter().all(|n| n.is_finite() && *n != Vec3A::ZERO));
            let uvs = has_uvs.then(|| {
                idx.map(|i| {
                    let i = i as usize * 2;
                    [m.texcoords[i], m.texcoords[i + 1]]
                })
            });
            if !b.add_triangle(Triangle::new(p0, p1, p2), normals, uvs, material) {
                stats.dropped += 1;
            }
        }
    }
    Ok(stats)
}
