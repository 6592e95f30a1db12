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
}
