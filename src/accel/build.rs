//! The binary BVH obvhs builds over the items' boxes, and what glint does around it: the boxes
//! padded, and for a large scene, neighbouring items clustered before PLOC sees them.
//!
//! PLOC's working set is about 230 bytes an item (its node lists, Morton codes and the BVH2 of
//! twice as many nodes) and its time grows with the items. A scanned mesh or a height field lists
//! its triangles in strips, each next to the last, and two triangles of one quad have the same
//! box: a cluster of such neighbours is one item for PLOC and its reinsertion, and the cluster's
//! triangles are put back, each its own primitive, before the leaves are collapsed by the SAH.

use super::bvh::BinaryNode;
use super::shapes::{map_indices, PAR_MIN};
use glam::Vec3A;
use obvhs::bvh2::{leaf_collapser::collapse, reinsertion::ReinsertionOptimizer, Bvh2};
use obvhs::{aabb::Aabb, ploc::PlocBuilder, Boundable, BvhBuildParams};
use rayon::prelude::*;

/// A shape's box as the BVH sees it: padded by a few units in the last place.
///
/// The slab test computes `(bound - origin) · inv_dir` in plain f32 without the error bound of a
/// robust traversal (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so a ray through a box's
/// face, edge or corner, where a shared mesh vertex lies, could be rejected by a rounding of the
/// entry and exit distances (rays through the vertices of a closed sphere escaped it). Padding
/// each box by 2^-20 of its own magnitude plus 2^-24 of the scene's makes the boxes conservative
/// for rays starting anywhere near the scene.
struct BoundedShape {
    min: Vec3A,
    max: Vec3A,
}

impl BoundedShape {
    fn new(bounds: (Vec3A, Vec3A), scene_magnitude: f32) -> Self {
        let (min, max) = bounds;
        let own = min.abs().max(max.abs()).max_element();
        let pad =
            Vec3A::splat(own * (1.0 / 1048576.0) + scene_magnitude * (1.0 / 16777216.0) + f32::MIN_POSITIVE);
        BoundedShape { min: min - pad, max: max + pad }
    }
}

impl Boundable for BoundedShape {
    fn aabb(&self) -> Aabb {
        Aabb::new(self.min, self.max)
    }
}

/// A pool of one thread for small builds: there obvhs's parallel passes run inline, where on a
/// pool of several each would wake another thread for a few microseconds of work.
pub(super) fn small_build_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().num_threads(1).build().ok()).as_ref()
}

/// Items from which neighbours are clustered. Below it a build takes a fraction of a second and
/// every item goes to PLOC alone, as the trees of small scenes were tuned with.
pub(super) const CLUSTER_MIN: usize = 1 << 18;

/// Items in a cluster at most.
const CLUSTER_MAX: usize = 4;

/// A neighbour joins a cluster while the cluster's box grows to at most this factor of the larger
/// half area of the two: the two triangles of a quad (the same box) join, the next quad of a
/// strip (twice the area) does not.
const CLUSTER_GROWTH: f32 = 1.25;

/// Items clustered together on one thread: the clusters' edges sit at fixed multiples of it, so
/// that the tree is the same at any thread count.
const CLUSTER_CHUNK: usize = 1 << 14;

fn half_area(lo: Vec3A, hi: Vec3A) -> f32 {
    let d = (hi - lo).max(Vec3A::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// The first of the `n` items (item `i`'s box `bounds(i)`) of each cluster of consecutive items, in order, and `bounds.len()` last: item
/// `i` joins the cluster before it while the box grows by at most [`CLUSTER_GROWTH`].
fn cluster_starts(n: usize, bounds: &(impl Fn(usize) -> (Vec3A, Vec3A) + Sync)) -> Vec<u32> {
    let chunks: Vec<Vec<u32>> = (0..n.div_ceil(CLUSTER_CHUNK))
        .into_par_iter()
        .map(|c| {
            let items = c * CLUSTER_CHUNK..n.min((c + 1) * CLUSTER_CHUNK);
            let mut starts = Vec::with_capacity(items.len() / 2 + 1);
            let (mut lo, mut hi, mut len) = (Vec3A::ZERO, Vec3A::ZERO, CLUSTER_MAX);
            for i in items {
                let (blo, bhi) = bounds(i);
                let (ulo, uhi) = (lo.min(blo), hi.max(bhi));
                let grows = half_area(ulo, uhi) > CLUSTER_GROWTH * half_area(lo, hi).max(half_area(blo, bhi));
                if len == CLUSTER_MAX || grows {
                    starts.push(i as u32);
                    (lo, hi, len) = (blo, bhi, 1);
                } else {
                    (lo, hi, len) = (ulo, uhi, len + 1);
                }
            }
            starts
        })
        .collect();
    let mut starts = Vec::with_capacity(chunks.iter().map(Vec::len).sum::<usize>() + 1);
    for c in chunks {
        starts.extend(c);
    }
    starts.push(n as u32);
    starts
}

/// obvhs's BVH2 over the padded boxes `bounds(i)` of `n > 0` items, neighbours clustered from
/// `cluster_min` items on: its nodes, and each BVH position's item.
///
/// obvhs's BVH2 builder rather than its CWBVH: the CWBVH's traversal measured slower here, clamps
/// node entry at 1e-4 and its stack at 32 levels. `fast_build`'s parameters rather than
/// `medium_build`'s: the SPD renders took the same time with either, while a 1M-triangle build took
/// a fifth less. It has no pre-splits, so each primitive sits in exactly one leaf and the any-hit
/// visitor of `occluded_by` sees each blocker once.
pub(super) fn binary_bvh(
    n: usize,
    bounds: &(impl Fn(usize) -> (Vec3A, Vec3A) + Sync),
    cluster_min: usize,
) -> (Vec<BinaryNode>, Vec<u32>) {
    let magnitude = |i: usize| {
        let (lo, hi) = bounds(i);
        lo.abs().max(hi.abs()).max_element()
    };
    let magnitude = if n < PAR_MIN {
        (0..n).map(magnitude).fold(0.0f32, f32::max)
    } else {
        (0..n).into_par_iter().with_min_len(PAR_MIN / 4).map(magnitude).reduce(|| 0.0, f32::max)
    };
    let params = BvhBuildParams::fast_build();
    let clusters = (n >= cluster_min).then(|| cluster_starts(n, bounds));
    let boxes: Vec<BoundedShape> = match &clusters {
        None => map_indices(n, |i| BoundedShape::new(bounds(i), magnitude)),
        // Each cluster's box is made again from its items rather than kept by the clustering
        // pass: the pass's vectors of boxes, a chunk each, stayed with the allocator once freed
        // (27 bytes a triangle more at the peak).
        Some(starts) => map_indices(starts.len() - 1, |c| {
            let members = starts[c] as usize..starts[c + 1] as usize;
            let union = members
                .map(bounds)
                .fold((Vec3A::INFINITY, Vec3A::NEG_INFINITY), |(lo, hi), b| (lo.min(b.0), hi.max(b.1)));
            BoundedShape::new(union, magnitude)
        }),
    };
    // The builder's working set is dropped as soon as its tree is out.
    let mut bvh = PlocBuilder::with_capacity(boxes.len()).build(
        params.ploc_search_distance,
        &boxes,
        (0..boxes.len() as u32).collect(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    drop(boxes);
    ReinsertionOptimizer::default().run(&mut bvh, params.reinsertion_batch_ratio, None);
    if let Some(starts) = &clusters {
        uncluster(&mut bvh, starts);
    }
    collapse(&mut bvh, params.max_prims_per_leaf, params.collapse_traversal_cost);
    let nodes = map_indices(bvh.nodes.len(), |i| {
        let n = &bvh.nodes[i];
        let b = n.aabb();
        BinaryNode { min: b.min, max: b.max, first: n.first_index, count: n.prim_count }
    });
    (nodes, bvh.primitive_indices)
}

/// Each leaf of a tree over clusters made a leaf over the cluster's items, its own primitives, so
/// that the SAH collapse counts and places them one by one.
fn uncluster(bvh: &mut Bvh2, starts: &[u32]) {
    let mut indices = Vec::with_capacity(*starts.last().unwrap_or(&0) as usize);
    for node in bvh.nodes.iter_mut().filter(|n| n.prim_count > 0) {
        let first = indices.len() as u32;
        for k in node.first_index..node.first_index + node.prim_count {
            let c = bvh.primitive_indices[k as usize] as usize;
            indices.extend(starts[c]..starts[c + 1]);
        }
        node.first_index = first;
        node.prim_count = indices.len() as u32 - first;
    }
    bvh.primitive_indices = indices;
    bvh.primitives_to_nodes.clear();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles of a quad share their box and cluster; the next quad of the strip doubles the
    /// box and starts its own cluster; no cluster passes `CLUSTER_MAX` and the chunk edges start
    /// clusters of their own.
    #[test]
    fn neighbours_cluster_while_the_box_stays() {
        let quad = |k: usize| {
            let lo = Vec3A::new(k as f32, 0.0, 0.0);
            (lo, lo + Vec3A::new(1.0, 0.01, 1.0))
        };
        let strip: Vec<(Vec3A, Vec3A)> = (0..10).flat_map(|k| [quad(k), quad(k)]).collect();
        assert_eq!(cluster_starts(strip.len(), &|i| strip[i]), vec![0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20]);
        let same = vec![quad(0); 10];
        assert_eq!(cluster_starts(same.len(), &|i| same[i]), vec![0, 4, 8, 10]);
        let long = vec![quad(0); CLUSTER_CHUNK + 2];
        let starts = cluster_starts(long.len(), &|i| long[i]);
        assert!(starts.contains(&(CLUSTER_CHUNK as u32)));
        assert_eq!(*starts.last().unwrap(), long.len() as u32);
    }
}
