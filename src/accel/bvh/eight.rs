//! The 8-wide tree for CPUs with AVX: the 4-wide tree's layout with eight children a node, tested
//! in the eight lanes of one AVX register.
//!
//! Why: a step through an 8-wide node costs about what a 4-wide one does in SSE, and a ray takes
//! fewer of them (Embree picks its BVH8 on such CPUs for the same reason); `benches/embree.sh`
//! measures both trees on the same rays. The build stays portable: the AVX code is compiled for AVX
//! alone (`#[target_feature]`), and a [`Bvh8`] can only be made by [`Bvh8::from_binary`], which
//! checks that the CPU has AVX: holding one is the proof that its walks may run.
//!
//! The arithmetic is the BVH4's lane for lane (the same slab test, the same near and far planes,
//! no fused multiply-add), so both trees find the same children with the same entry distances.
//! Their nodes group the children differently, so near-to-far order can differ between them;
//! `accel` gives an exact tie (two primitives at the same distance) to the lower index whatever
//! the order, so both trees find the same hits.

use super::wide::{
    far_to_near, pop_and_visit, push_children, push_ordered, BinaryNode, Planes, Slot, TraversalRay,
    WideTree, LEAF, PACKET,
};
use glam::Vec3A;
use std::arch::x86_64::*;

/// Children a node holds.
const WIDTH: usize = 8;

/// Eight children: their boxes by plane (`min x, min y, min z, max x, max y, max z`), lane k for
/// child k, and what each is.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node {
    planes: [__m256; 6],
    child: [u32; WIDTH],
    /// Bit k set when child k exists.
    valid: u32,
}

/// The 8-wide BVH; leaves by number, as `Bvh4` numbers them. Its tree is private: the only way to
/// one is [`Bvh8::from_binary`], after the CPU check, so every walk below may use AVX.
#[derive(Clone, Debug)]
pub(crate) struct Bvh8 {
    tree: WideTree<Node>,
}

/// Stack entries kept on the call stack; deeper trees use a heap stack.
const INLINE: usize = 96;

/// The slab test of one ray against a node's eight boxes (`$p`, by plane; `$ray` the ray's
/// `Planes`, `$planes` its near and far plane indices): each child's entry distance, and the
/// lanes whose box the ray enters before `$tmax` (all bits set). The arithmetic of
/// `Bvh4::hit_children` lane for lane: the near and far plane of each axis picked by the ray's
/// direction, no fused multiply-add. A macro, so that it is written in the AVX traversal loops
/// themselves: as a function (with `#[target_feature]` and `#[inline]`) it stayed a call per
/// node, 8% more instructions in a render.
macro_rules! slab {
    ($p:expr, $ray:expr, $planes:expr, $tmax:expr) => {{
        let (p, ray) = ($p, $ray);
        let (o, inv) = (&ray.origin, &ray.inv_dir);
        let ([nx, ny, nz], [fx, fy, fz]) = $planes;
        let tnx = _mm256_mul_ps(_mm256_sub_ps(p[nx], o[0]), inv[0]);
        let tfx = _mm256_mul_ps(_mm256_sub_ps(p[fx], o[0]), inv[0]);
        let tny = _mm256_mul_ps(_mm256_sub_ps(p[ny], o[1]), inv[1]);
        let tfy = _mm256_mul_ps(_mm256_sub_ps(p[fy], o[1]), inv[1]);
        let tnz = _mm256_mul_ps(_mm256_sub_ps(p[nz], o[2]), inv[2]);
        let tfz = _mm256_mul_ps(_mm256_sub_ps(p[fz], o[2]), inv[2]);
        let near = _mm256_max_ps(_mm256_max_ps(tnx, tny), tnz);
        let far = _mm256_min_ps(_mm256_min_ps(tfx, tfy), tfz);
        let enter = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(far, near),
            _mm256_cmp_ps::<_CMP_GE_OQ>(far, _mm256_setzero_ps()),
        );
        (near, _mm256_and_ps(enter, _mm256_cmp_ps::<_CMP_LT_OQ>(near, _mm256_set1_ps($tmax))))
    }};
}

/// Eight lanes from an array. SAFETY of the transmute: `__m256` is 32 bytes of plain data, as is
/// `[f32; 8]`, and every bit pattern is valid for both.
fn lanes(v: [f32; WIDTH]) -> __m256 {
    unsafe { std::mem::transmute::<[f32; WIDTH], __m256>(v) }
}

/// The array of eight lanes (as [`lanes`]).
#[inline(always)]
fn to_array(v: __m256) -> [f32; WIDTH] {
    unsafe { std::mem::transmute::<__m256, [f32; WIDTH]>(v) }
}

impl Bvh8 {
    /// Collapses `nodes` (the root at 0) into eight children a node, as `Bvh4::from_binary` does
    /// into four; `None` where the CPU has no AVX.
    pub fn from_binary(nodes: &[BinaryNode]) -> Option<(Bvh8, Vec<(u32, u32)>)> {
        if !is_x86_feature_detected!("avx") {
            return None;
        }
        let (tree, leaves) = WideTree::collapsed::<WIDTH>(nodes, |(planes, child, valid)| Node {
            planes: planes.map(lanes),
            child,
            valid,
        });
        Some((Bvh8 { tree }, leaves))
    }

    /// Whether traversal takes its stack from the heap (a test hook).
    #[cfg(test)]
    pub(crate) fn heap_stack(&self) -> bool {
        self.tree.stack_need > INLINE
    }

    /// Nearest-hit traversal, as `Bvh4::closest`.
    #[inline(always)]
    pub fn closest(&self, ray: &TraversalRay, mut leaf: impl FnMut(u32, &mut f32)) {
        // SAFETY: a `Bvh8` exists only where the CPU has AVX (`from_binary`).
        unsafe {
            self.tree.walk::<true>(ray, |l, tmax| {
                leaf(l, tmax);
                false
            })
        };
    }

    /// Any-hit traversal, as `Bvh4::any`.
    #[inline(always)]
    pub fn any(&self, ray: &TraversalRay, mut leaf: impl FnMut(u32) -> bool) -> bool {
        // SAFETY: as in `closest`.
        unsafe { self.tree.walk::<false>(ray, |l, _| leaf(l)) }
    }

    /// Nearest-hit traversal of up to [`PACKET`] rays together (bit `r` of `active` for ray `r`):
    /// each node is fetched, and its children ordered, once for all the rays that entered it,
    /// and a child is taken by exactly the rays whose own slab test enters it before their own
    /// `tmax`, with `walk`'s arithmetic lane for lane. `leaf(r, leaf, tmax)` is ray `r`'s leaf
    /// visitor, as in `closest`. The rays must meet the same planes first (their directions'
    /// signs alike): the caller checks.
    ///
    /// Each ray visits a subset of what it would alone, in another order; `accel`'s nearest hit
    /// does not depend on the order (an exact tie goes to the lower index), so each ray finds the
    /// hit it finds alone.
    #[inline(always)]
    pub fn closest_packet(
        &self,
        rays: &[TraversalRay; PACKET],
        active: u32,
        leaf: impl FnMut(usize, u32, &mut f32),
    ) {
        // SAFETY: as in `closest`.
        unsafe { self.tree.walk_packet(rays, active, leaf) }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        self.tree.bounds()
    }

    pub fn misses_all(&self, ray: &TraversalRay) -> bool {
        self.tree.misses_all(ray)
    }

    pub fn node_count(&self) -> usize {
        self.tree.node_count()
    }

    pub fn memory_bytes(&self) -> usize {
        self.tree.memory_bytes()
    }
}

impl WideTree<Node> {
    /// `Bvh4::walk` over eight children a node.
    #[target_feature(enable = "avx")]
    fn walk<const NEAREST: bool>(
        &self,
        ray: &TraversalRay,
        mut leaf: impl FnMut(u32, &mut f32) -> bool,
    ) -> bool {
        let mut tmax = ray.tmax;
        if self.nodes.is_empty() && !self.root_leaf {
            return false;
        }
        let planes = Planes::new(ray, |v| _mm256_set1_ps(v));
        let mut inline = [Slot::uninit(); INLINE];
        let mut heap = Vec::new();
        let stack: &mut [Slot<u32>] = if self.stack_need <= INLINE {
            &mut inline
        } else {
            heap.resize(self.stack_need, Slot::uninit());
            &mut heap
        };
        // A root that is a leaf is the first thing popped: `leaf` is called from one place only,
        // which lets it inline here (called from two, it stayed a call per leaf).
        let mut top = 1;
        stack[0] = Slot::new(if self.root_leaf { LEAF } else { 0 });
        pop_and_visit!(self.nodes, stack, top, tmax, leaf, |node| {
            // The children the ray enters before `tmax`: `Bvh4::hit_children` in eight lanes.
            let (near, hit) = slab!(&node.planes, &planes, (planes.near, planes.far), tmax);
            let bits = _mm256_movemask_ps(hit) as u32 & node.valid;
            push_children::<NEAREST, WIDTH>(bits, &to_array(near), &node.child, stack, &mut top);
        })
    }

    /// `closest_packet`'s traversal.
    #[target_feature(enable = "avx")]
    fn walk_packet(
        &self,
        rays: &[TraversalRay; PACKET],
        active: u32,
        mut leaf: impl FnMut(usize, u32, &mut f32),
    ) {
        if (self.nodes.is_empty() && !self.root_leaf) || active == 0 {
            return;
        }
        let mut tmax = rays.map(|r| r.tmax);
        let planes = rays.map(|r| Planes::new(&r, |v| _mm256_set1_ps(v)));
        // The planes the rays meet first, alike for all the active ones (the caller's check);
        // the lanes left out may hold anything.
        let first = &planes[active.trailing_zeros() as usize];
        let near_far = (first.near, first.far);
        // Entries: a node or leaf code and the rays that entered it.
        let mut inline = [Slot::uninit(); INLINE];
        let mut heap = Vec::new();
        let stack: &mut [Slot<(u32, u32)>] = if self.stack_need <= INLINE {
            &mut inline
        } else {
            heap.resize(self.stack_need, Slot::uninit());
            &mut heap
        };
        let mut top = 1;
        stack[0] = Slot::new((if self.root_leaf { LEAF } else { 0 }, active));
        let inf = _mm256_set1_ps(f32::INFINITY);
        while top > 0 {
            top -= 1;
            // SAFETY: as in `pop_and_visit!`, every entry below `top` was pushed.
            let (code, mask) = unsafe { stack[top].assume_init() };
            if code & LEAF != 0 {
                let mut m = mask;
                while m != 0 {
                    let r = m.trailing_zeros() as usize;
                    m &= m - 1;
                    leaf(r, code & !LEAF, &mut tmax[r]);
                }
                continue;
            }
            let node = &self.nodes[code as usize];
            let p = &node.planes;
            // Lane c: the rays that enter child c (bit r for ray r), any ray's entry, and the
            // nearest entry among them (the order key).
            let mut rays_in = _mm256_setzero_ps();
            let mut any = _mm256_setzero_ps();
            let mut key = inf;
            let mut m = mask;
            while m != 0 {
                let r = m.trailing_zeros() as usize;
                m &= m - 1;
                let (near, hit) = slab!(p, &planes[r], near_far, tmax[r]);
                let bit = _mm256_castsi256_ps(_mm256_set1_epi32(1 << r));
                rays_in = _mm256_or_ps(rays_in, _mm256_and_ps(hit, bit));
                any = _mm256_or_ps(any, hit);
                key = _mm256_min_ps(key, _mm256_blendv_ps(inf, near, hit));
            }
            let bits = _mm256_movemask_ps(any) as u32 & node.valid;
            if bits == 0 {
                continue;
            }
            // SAFETY: 32 bytes of plain data either way, as in `lanes`.
            let masks = unsafe { std::mem::transmute::<__m256, [u32; WIDTH]>(rays_in) };
            let keys = to_array(key);
            // Far to near onto the stack (the nearest popped first): an insertion sort of at most
            // eight, its cost shared by the packet's rays.
            let mut order = [(0.0f32, (0u32, 0u32)); WIDTH];
            let n = far_to_near(bits, |lane| (keys[lane], (node.child[lane], masks[lane])), &mut order);
            push_ordered(&order[..n], stack, &mut top);
        }
    }
}
