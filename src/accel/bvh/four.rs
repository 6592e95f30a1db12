//! The 4-wide tree: four children's boxes a node, tested with four-lane SIMD (glam's `Vec4`:
//! SSE2 on x86-64, NEON on AArch64, the portable baseline). The tree every CPU can run.

use super::wide::{pop_and_visit, push_children, BinaryNode, Planes, Slot, TraversalRay, WideTree, LEAF};
use glam::Vec4;

/// Four children: their boxes by axis, lane k for child k, and what each is.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node {
    /// The planes `min x, min y, min z, max x, max y, max z`, in that order, so that a ray picks
    /// its near and far plane on each axis by index (see [`Planes`]).
    planes: [Vec4; 6],
    child: [u32; 4],
    /// Bit k set when child k exists.
    valid: u32,
}

/// The 4-wide BVH.
pub(crate) type Bvh4 = WideTree<Node>;

/// Stack entries kept on the call stack; deeper trees use a heap stack.
const INLINE: usize = 48;

impl Bvh4 {
    /// Collapses `nodes` (the root at 0) to four children a node, the classic collapse of a BVH2
    /// into a BVH4 ([`WideTree::collapsed`]).
    pub fn from_binary(nodes: &[BinaryNode]) -> (Bvh4, Vec<(u32, u32)>) {
        Self::collapsed::<4>(nodes, |(planes, child, valid)| Node {
            planes: planes.map(Vec4::from_array),
            child,
            valid,
        })
    }

    /// The children of `node` the ray enters before `tmax`, as a bit mask, with their entry
    /// distances: obvhs's slab test (`Aabb::intersect_ray`) in four lanes, each axis's near and
    /// far plane taken by the sign of the ray's direction instead of sorted by `min`/`max`.
    #[inline(always)]
    fn hit_children(node: &Node, ray: &Planes<Vec4>, tmax: f32) -> (u32, Vec4) {
        let (o, inv, p) = (&ray.origin, &ray.inv_dir, &node.planes);
        let ([nx, ny, nz], [fx, fy, fz]) = (ray.near, ray.far);
        let tnx = (p[nx] - o[0]) * inv[0];
        let tfx = (p[fx] - o[0]) * inv[0];
        let tny = (p[ny] - o[1]) * inv[1];
        let tfy = (p[fy] - o[1]) * inv[1];
        let tnz = (p[nz] - o[2]) * inv[2];
        let tfz = (p[fz] - o[2]) * inv[2];
        let near = tnx.max(tny).max(tnz);
        let far = tfx.min(tfy).min(tfz);
        let hit = far.cmpge(near) & far.cmpge(Vec4::ZERO) & near.cmplt(Vec4::splat(tmax));
        (hit.bitmask() & node.valid, near)
    }

    /// Nearest-hit traversal: children visited near to far. `leaf(leaf, tmax)` tests a leaf's
    /// primitives and lowers `tmax` to a nearer hit.
    #[inline(always)]
    pub fn closest(&self, ray: &TraversalRay, mut leaf: impl FnMut(u32, &mut f32)) {
        self.walk::<true>(ray, |l, tmax| {
            leaf(l, tmax);
            false
        });
    }

    /// Any-hit traversal, in no particular order: `leaf(leaf)` returns true to stop. Returns
    /// whether it stopped.
    #[inline(always)]
    pub fn any(&self, ray: &TraversalRay, mut leaf: impl FnMut(u32) -> bool) -> bool {
        self.walk::<false>(ray, |l, _| leaf(l))
    }

    /// The traversal both queries share: `leaf(leaf, tmax)` may lower `tmax` and returns
    /// true to stop; with `NEAREST` the hit children are visited near to far (else in lane order).
    /// Returns whether a leaf stopped it.
    #[inline(always)]
    fn walk<const NEAREST: bool>(
        &self,
        ray: &TraversalRay,
        mut leaf: impl FnMut(u32, &mut f32) -> bool,
    ) -> bool {
        let mut tmax = ray.tmax;
        if self.root_leaf {
            return leaf(0, &mut tmax);
        }
        if self.nodes.is_empty() {
            return false;
        }
        let planes = Planes::new(ray, Vec4::splat);
        self.with_stack(|stack| {
            let mut top = 1;
            stack[0] = Slot::new(0);
            pop_and_visit!(self.nodes, stack, top, tmax, leaf, |node| {
                let (bits, near) = Self::hit_children(node, &planes, tmax);
                // The distances are read from an array: a `Vec4` indexed by lane is a jump table.
                push_children::<NEAREST, 4>(bits, &near.to_array(), &node.child, stack, &mut top);
            })
        })
    }

    /// Whether traversal takes its stack from the heap (a test hook).
    #[cfg(test)]
    pub(crate) fn heap_stack(&self) -> bool {
        self.stack_need > INLINE
    }

    /// Runs `f` with a traversal stack deep enough for this tree: on the call stack when it fits.
    #[inline(always)]
    fn with_stack<R>(&self, f: impl FnOnce(&mut [Slot<u32>]) -> R) -> R {
        if self.stack_need <= INLINE {
            f(&mut [Slot::uninit(); INLINE])
        } else {
            f(&mut vec![Slot::uninit(); self.stack_need])
        }
    }
}
