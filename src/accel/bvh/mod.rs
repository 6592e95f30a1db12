//! The wide trees traversal walks: the BVH2 obvhs builds, collapsed to eight children a node where
//! the CPU has AVX ([`eight`]) and to four elsewhere ([`four`], the portable twin). Every platform
//! branch of the acceleration structure is here: the rest of `accel` sees one [`Tree`].

mod four;
mod wide;

#[cfg(target_arch = "x86_64")]
mod eight;

use crate::geometry::Ray;
#[cfg(target_arch = "x86_64")]
use eight::Bvh8;
use four::Bvh4;
use glam::Vec3A;
pub use wide::PACKET;
pub(crate) use wide::{BinaryNode, TraversalRay};

/// The ray for traversal, with its own reciprocal direction: obvhs's `safe_inverse` turns a
/// component below f32::EPSILON (an axis-aligned ray's exact 0 among them) into ±1/EPSILON,
/// which shrinks the slab interval of a box the ray runs inside of to `(bound - origin)·8.4e6`,
/// so that an axis-aligned ray starting a micrometre inside a box's face would give up on it
/// after a few units. A reciprocal clamped at ±1e30 keeps the slabs exact and never makes
/// `0·inf = NaN`.
#[inline(always)]
pub(crate) fn traversal_ray(ray: &Ray) -> TraversalRay {
    // The reciprocals in one vector division (each lane exactly the scalar `1.0 / d`), kept
    // within ±1e30, and ±1e30 (the sign of d, zeros included) where |d| < 1e-30. Lane-wise it is
    // `if d.abs() < 1e-30 { 1e30.copysign(d) } else { q.clamp(-1e30, 1e30) }`; `min` and `max`
    // take a NaN from their argument, so that a NaN stays NaN as in `clamp`.
    let d = ray.dir;
    let q = Vec3A::ONE / d;
    let clamped = Vec3A::splat(-1e30).max(Vec3A::splat(1e30).min(q));
    let tiny = Vec3A::splat(1e30).copysign(d);
    TraversalRay {
        origin: ray.origin,
        inv_dir: Vec3A::select(d.abs().cmplt(Vec3A::splat(1e-30)), tiny, clamped),
        tmax: ray.tmax,
    }
}

/// How many children a node of the wide tree holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    /// Eight where the CPU has AVX (x86-64), else four: what `build` gives.
    Widest,
    /// Four, on any CPU (the portable SSE2 / NEON tree), for tests and benches to compare with.
    Four,
}

/// The wide tree a build made.
#[derive(Clone, Debug)]
pub(crate) enum Tree {
    Four(Bvh4),
    #[cfg(target_arch = "x86_64")]
    Eight(Bvh8),
}

/// `$body` with `$b` bound to the tree, whichever width it has.
macro_rules! on_tree {
    ($tree:expr, $b:ident => $body:expr) => {
        match $tree {
            Tree::Four($b) => $body,
            #[cfg(target_arch = "x86_64")]
            Tree::Eight($b) => $body,
        }
    };
}

impl Tree {
    /// The tree of `width` over the binary BVH `nodes` (the root at 0), and each leaf's
    /// `(first, count)` range of the binary BVH's primitives, by leaf number.
    pub fn from_binary(nodes: &[BinaryNode], width: Width) -> (Tree, Vec<(u32, u32)>) {
        #[cfg(target_arch = "x86_64")]
        if width == Width::Widest {
            if let Some((t, leaves)) = Bvh8::from_binary(nodes) {
                return (Tree::Eight(t), leaves);
            }
        }
        // Elsewhere every width is four.
        #[cfg(not(target_arch = "x86_64"))]
        let _ = width;
        let (t, leaves) = Bvh4::from_binary(nodes);
        (Tree::Four(t), leaves)
    }

    /// Nearest-hit traversal, near to far: `leaf(leaf, tmax)` tests a leaf and lowers `tmax`.
    #[inline(always)]
    pub fn closest(&self, ray: &TraversalRay, leaf: impl FnMut(u32, &mut f32)) {
        on_tree!(self, b => b.closest(ray, leaf))
    }

    /// Any-hit traversal: `leaf(leaf)` answers true to stop; returns whether it did.
    #[inline(always)]
    pub fn any(&self, ray: &TraversalRay, leaf: impl FnMut(u32) -> bool) -> bool {
        on_tree!(self, b => b.any(ray, leaf))
    }

    /// Nearest-hit traversal of up to [`PACKET`] rays at once (ray `r` where bit `r` of `active`
    /// is set), `leaf(r, leaf, tmax)` ray `r`'s leaf visitor; the rays' directions must share
    /// their signs. False, and nothing visited, where the tree is not 8-wide.
    #[inline(always)]
    pub fn closest_packet(
        &self,
        rays: &[TraversalRay; PACKET],
        active: u32,
        leaf: impl FnMut(usize, u32, &mut f32),
    ) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Tree::Eight(b) => {
                b.closest_packet(rays, active, leaf);
                true
            }
            _ => {
                let _ = (rays, active, leaf);
                false
            }
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        on_tree!(self, b => b.bounds())
    }

    /// True when the ray misses the tree's box, so that no walk could find anything.
    pub fn misses_all(&self, ray: &TraversalRay) -> bool {
        on_tree!(self, b => b.misses_all(ray))
    }

    pub fn node_count(&self) -> usize {
        on_tree!(self, b => b.node_count())
    }

    pub fn memory_bytes(&self) -> usize {
        on_tree!(self, b => b.memory_bytes())
    }

    /// Children a node holds: 8 or 4.
    pub fn width(&self) -> usize {
        match self {
            Tree::Four(_) => 4,
            #[cfg(target_arch = "x86_64")]
            Tree::Eight(_) => 8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A binary BVH shaped as a chain: inner node k has leaf k (the unit box at x = k) and the
    /// rest of the chain as children, so that the wide trees are deep (their stacks go to the
    /// heap) and a ray along x enters every leaf.
    fn chain(leaves: u32) -> Vec<BinaryNode> {
        let leaf = |k: u32| BinaryNode {
            min: Vec3A::new(k as f32, 0.0, 0.0),
            max: Vec3A::new(k as f32 + 1.0, 1.0, 1.0),
            first: k,
            count: 1,
        };
        let mut nodes = Vec::new();
        for k in 0..leaves - 1 {
            // Node 2k is inner; its children sit at 2k + 1 (a leaf) and 2k + 2 (the rest).
            let max = Vec3A::new(leaves as f32, 1.0, 1.0);
            nodes.push(BinaryNode { min: Vec3A::new(k as f32, 0.0, 0.0), max, first: 2 * k + 1, count: 0 });
            nodes.push(leaf(k));
        }
        nodes.push(leaf(leaves - 1));
        nodes
    }

    /// A tree over [`chain`]`(n)`, whose leaf ranges are `ranges`, walked along the chain: the
    /// nearest-hit walk (`closest(visit)`) reaches every leaf in the order of x, near to far; the
    /// any-hit walk (`any(visit)`) reaches every leaf when nothing stops it, and stops when leaf 7
    /// answers true.
    fn reaches_every_leaf(
        n: u32,
        ranges: &[(u32, u32)],
        closest: impl Fn(&mut dyn FnMut(u32)),
        any: impl Fn(&mut dyn FnMut(u32) -> bool) -> bool,
    ) {
        let all: Vec<u32> = (0..n).collect();
        let mut order = Vec::new();
        closest(&mut |leaf| order.push(ranges[leaf as usize].0));
        assert_eq!(order, all, "nearest-hit walk");
        let mut seen = Vec::new();
        assert!(!any(&mut |leaf| {
            seen.push(ranges[leaf as usize].0);
            false
        }));
        seen.sort();
        assert_eq!(seen, all, "any-hit walk");
        assert!(any(&mut |leaf| ranges[leaf as usize].0 == 7), "a leaf that stops the walk stops it");
    }

    #[test]
    fn deep_trees_reach_every_leaf_in_order() {
        let n = 400;
        let nodes = chain(n);
        let ray = TraversalRay {
            origin: Vec3A::new(-1.0, 0.5, 0.5),
            inv_dir: Vec3A::new(1.0, 1e30, 1e30),
            tmax: 1e9,
        };
        let (b4, r4) = Bvh4::from_binary(&nodes);
        assert!(b4.heap_stack(), "the chain must take the heap stack");
        reaches_every_leaf(n, &r4, |f| b4.closest(&ray, |l, _| f(l)), |f| b4.any(&ray, f));
        #[cfg(target_arch = "x86_64")]
        if let Some((b8, r8)) = Bvh8::from_binary(&nodes) {
            assert!(b8.heap_stack(), "the chain must take the heap stack");
            reaches_every_leaf(n, &r8, |f| b8.closest(&ray, |l, _| f(l)), |f| b8.any(&ray, f));
        }
    }

    /// A binary BVH over `boxes` by median splits on the longest axis (leaves of one or two
    /// boxes), every parent's box the union of its children's; returns the nodes and the boxes in
    /// the order the leaves' ranges index.
    fn median_tree(mut boxes: Vec<(Vec3A, Vec3A)>) -> (Vec<BinaryNode>, Vec<(Vec3A, Vec3A)>) {
        let union = |b: &[(Vec3A, Vec3A)]| {
            b.iter().fold((Vec3A::INFINITY, Vec3A::NEG_INFINITY), |(lo, hi), x| (lo.min(x.0), hi.max(x.1)))
        };
        let (lo, hi) = union(&boxes);
        let mut nodes = vec![BinaryNode { min: lo, max: hi, first: 0, count: boxes.len() as u32 }];
        let mut todo = vec![0usize];
        while let Some(k) = todo.pop() {
            let (first, count) = (nodes[k].first as usize, nodes[k].count as usize);
            if count <= 2 {
                continue;
            }
            let part = &mut boxes[first..first + count];
            let axis = (nodes[k].max - nodes[k].min).max_position();
            part.sort_by(|a, b| (a.0[axis] + a.1[axis]).total_cmp(&(b.0[axis] + b.1[axis])));
            let half = count / 2;
            let children = nodes.len() as u32;
            for (f, c) in [(first, half), (first + half, count - half)] {
                let (lo, hi) = union(&boxes[f..f + c]);
                todo.push(nodes.len());
                nodes.push(BinaryNode { min: lo, max: hi, first: f as u32, count: c as u32 });
            }
            nodes[k].first = children;
            nodes[k].count = 0;
        }
        (nodes, boxes)
    }

    /// A walk of one tree that shows its visitor every leaf it enters.
    type Walk<'a> = dyn Fn(&mut dyn FnMut(u32)) + 'a;

    /// Whether the ray enters the box before `tmax`, in the walks' own arithmetic, one lane.
    fn enters(ray: &TraversalRay, lo: Vec3A, hi: Vec3A) -> bool {
        let (mut near, mut far) = (f32::NEG_INFINITY, f32::INFINITY);
        for a in 0..3 {
            let (n, f) = if ray.inv_dir[a] < 0.0 { (hi[a], lo[a]) } else { (lo[a], hi[a]) };
            near = near.max((n - ray.origin[a]) * ray.inv_dir[a]);
            far = far.min((f - ray.origin[a]) * ray.inv_dir[a]);
        }
        far >= near && far >= 0.0 && near < ray.tmax
    }

    /// The 8-wide tree (where the CPU has AVX) and its portable twin, the 4-wide one, enter
    /// exactly the leaves whose boxes the ray enters (each parent's box holds its children's, so
    /// no ancestor can turn a ray away from a leaf it enters), in both walks.
    #[test]
    fn both_widths_enter_exactly_the_leaves_a_scalar_slab_test_enters() {
        let mut rng = crate::test_rng::Rng(0x5851_f42d_4c95_7f2d);
        let boxes: Vec<(Vec3A, Vec3A)> = (0..3000)
            .map(|_| {
                let c = rng.v(40.0);
                let e = rng.v(3.0).abs();
                (c - e, c + e)
            })
            .collect();
        let (nodes, _) = median_tree(boxes);
        let leaf_boxes: Vec<(u32, Vec3A, Vec3A)> =
            nodes.iter().filter(|n| n.count > 0).map(|n| (n.first, n.min, n.max)).collect();
        let (b4, r4) = Bvh4::from_binary(&nodes);
        #[cfg(target_arch = "x86_64")]
        let b8 = Bvh8::from_binary(&nodes);
        let mut entered_some = 0;
        for i in 0..4000 {
            let o = rng.v(100.0);
            let d = (rng.v(60.0) - o).normalize_or(Vec3A::X);
            let tmax = if i % 3 == 0 { 10.0 + 60.0 * rng.f() } else { f32::INFINITY };
            let ray = traversal_ray(&Ray { origin: o, dir: d, tmin: 0.0, tmax });
            let mut want: Vec<u32> =
                leaf_boxes.iter().filter(|(_, lo, hi)| enters(&ray, *lo, *hi)).map(|l| l.0).collect();
            want.sort();
            entered_some += !want.is_empty() as usize;
            let walked = |ranges: &[(u32, u32)], walk: &Walk| {
                let mut seen = Vec::new();
                walk(&mut |leaf| seen.push(ranges[leaf as usize].0));
                seen.sort();
                seen
            };
            assert_eq!(
                walked(&r4, &|f| b4.closest(&ray, |l, _| f(l))),
                want,
                "ray {i}: 4-wide nearest-hit walk"
            );
            assert_eq!(
                walked(&r4, &|f| {
                    b4.any(&ray, |l| {
                        f(l);
                        false
                    });
                }),
                want,
                "ray {i}: 4-wide any-hit walk"
            );
            #[cfg(target_arch = "x86_64")]
            if let Some((b8, r8)) = &b8 {
                assert_eq!(
                    walked(r8, &|f| b8.closest(&ray, |l, _| f(l))),
                    want,
                    "ray {i}: 8-wide nearest-hit walk"
                );
                assert_eq!(
                    walked(r8, &|f| {
                        b8.any(&ray, |l| {
                            f(l);
                            false
                        });
                    }),
                    want,
                    "ray {i}: 8-wide any-hit walk"
                );
            }
        }
        assert!(entered_some > 1000, "only {entered_some} rays entered a leaf");
    }
}
