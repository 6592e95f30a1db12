//! What the 4-wide and the 8-wide tree share: the binary BVH they are collapsed from, the collapse,
//! the ray as the slab test takes it, the stack and the near-to-far push of the children.
//!
//! Why wide trees: obvhs traverses its BVH2 one box at a time, two per step. Here each node holds
//! its children's boxes as structure of arrays, so one step tests four (or eight) boxes with SIMD,
//! and a ray takes about half as many steps: the layout of Embree's BVH4 and of Wald et al.,
//! "Getting Rid of Packets" (2008), and Dammertz et al., "Shallow Bounding Volume Hierarchies for
//! Fast SIMD Ray Tracing" (2008).
//!
//! The slab test is obvhs's own, `(bound - origin)·inv_dir`, lane for lane, so the padded boxes
//! built for it (see `accel`) stay conservative here. Leaves are numbered; what a leaf holds is the
//! caller's business (`collapsed` gives each one's range of the binary BVH's primitives).

use glam::Vec3A;

/// Rays a packet walk takes at once (a bit each in the traversal's masks; eight fit one AVX
/// register of `u32` masks per node).
pub const PACKET: usize = 8;

/// A node of a binary BVH as this module needs it: inner when `count` is 0 (children at `first`
/// and `first + 1`), else a leaf of `count` primitives from `first`.
#[derive(Clone, Copy, Debug)]
pub struct BinaryNode {
    pub min: Vec3A,
    pub max: Vec3A,
    pub first: u32,
    pub count: u32,
}

/// A child code: a node index, or `LEAF | leaf index`.
pub(crate) const LEAF: u32 = 1 << 31;
/// An empty child slot.
pub(crate) const EMPTY: u32 = u32::MAX;

/// A wide BVH: its inner nodes `N` (each the boxes of four or eight children, by lane) and what
/// traversal needs beside them; leaves by number. `four::Bvh4` and `eight::Bvh8` are this over
/// their own node types, each with its own traversal.
#[derive(Clone, Debug)]
pub(crate) struct WideTree<N> {
    pub(crate) nodes: Vec<N>,
    /// A root that is itself a leaf (leaf 0; a tiny scene): traversal goes straight to it.
    pub(crate) root_leaf: bool,
    min: Vec3A,
    max: Vec3A,
    /// Stack entries the deepest path can need.
    pub(crate) stack_need: usize,
}

impl<N> Default for WideTree<N> {
    fn default() -> Self {
        WideTree { nodes: Vec::new(), root_leaf: false, min: Vec3A::ZERO, max: Vec3A::ZERO, stack_need: 0 }
    }
}

impl<N> WideTree<N> {
    /// Collapses `nodes` (the root at 0) to `W` children a node ([`collapse`]), each node made
    /// from its lanes ([`Wide::lanes`]) by `node`. Returns the tree and, for each leaf by number,
    /// its binary leaf's `(first, count)`.
    pub(crate) fn collapsed<const W: usize>(
        nodes: &[BinaryNode],
        node: impl Fn(([[f32; W]; 6], [u32; W], u32)) -> N,
    ) -> (Self, Vec<(u32, u32)>) {
        let Some(root) = nodes.first() else { return (Self::default(), Vec::new()) };
        let wide = collapse(nodes, W);
        let mut out = WideTree { min: root.min, max: root.max, ..Self::default() };
        if root.count > 0 {
            out.root_leaf = true;
            return (out, wide.leaves);
        }
        out.nodes = wide.lanes::<W>().map(node).collect();
        // Each level leaves at most `W - 1` siblings on the stack, plus the one popped.
        out.stack_need = (W - 1) * wide.depth + 2;
        (out, wide.leaves)
    }

    /// The bounds of everything in the tree.
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        (self.min, self.max)
    }

    /// True when the ray can meet nothing in the tree because it misses the tree's box: its slab
    /// test with the box, in the walks' arithmetic, fails. Every box a walk tests lies inside
    /// that box, and each of its entry and exit distances is, rounding included, no nearer and
    /// no farther than the tree box's, so each of those tests fails too. False for a tree whose
    /// root is a leaf, which the walks test with no box.
    #[inline]
    pub fn misses_all(&self, ray: &TraversalRay) -> bool {
        if self.root_leaf {
            return false;
        }
        if self.nodes.is_empty() {
            return true;
        }
        let t0 = (self.min - ray.origin) * ray.inv_dir;
        let t1 = (self.max - ray.origin) * ray.inv_dir;
        let (near, far) = (t0.min(t1).max_element(), t0.max(t1).min_element());
        !(far >= near && far >= 0.0 && near < ray.tmax)
    }

    /// Wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<N>()
    }
}

/// The ray as traversal uses it: origin, reciprocal direction (as `accel` clamps it) and the
/// interval's far end.
#[derive(Clone, Copy, Debug)]
pub struct TraversalRay {
    pub origin: Vec3A,
    pub inv_dir: Vec3A,
    pub tmax: f32,
}

/// The ray as the slab test takes it: each component in all lanes (`L`: `Vec4` here, eight AVX
/// lanes in `bvh8`), and for each axis the index in a node's planes (`min x, min y, min z, max x,
/// max y, max z`) of the plane the ray meets first (`min` when the direction is positive, `max`
/// when negative), and of the plane it leaves by.
///
/// Why it gives the same distances as sorting by `min`/`max` (bit for bit): `inv_dir` is never 0
/// (accel clamps it to ±1e30 with the direction's sign) and rounding is monotone, so with
/// `min ≤ max`, `(min - o)·inv ≤ (max - o)·inv` exactly when `inv > 0`. Embree's BVH4 traversal
/// selects its planes the same way (Wald et al., "Embree", SIGGRAPH 2014, §4).
pub(crate) struct Planes<L> {
    pub origin: [L; 3],
    pub inv_dir: [L; 3],
    pub near: [usize; 3],
    pub far: [usize; 3],
}

impl<L> Planes<L> {
    /// `splat` puts one value in every lane.
    #[inline(always)]
    pub fn new(ray: &TraversalRay, splat: impl Fn(f32) -> L) -> Self {
        let (o, inv) = (ray.origin, ray.inv_dir);
        // Axis `a`'s min plane is at `a`, its max at `a + 3`.
        let pick = |a: usize| if inv[a] < 0.0 { (a + 3, a) } else { (a, a + 3) };
        let (x, y, z) = (pick(0), pick(1), pick(2));
        Planes {
            origin: [splat(o.x), splat(o.y), splat(o.z)],
            inv_dir: [splat(inv.x), splat(inv.y), splat(inv.z)],
            near: [x.0, y.0, z.0],
            far: [x.1, y.1, z.1],
        }
    }
}

/// The loop of both single-ray walks (`Bvh4::walk`, `Bvh8::walk`): pop a code from `$stack`
/// (`$top` entries); a leaf goes to `$leaf`, whose `true` ends the walk with `true`; a node of
/// `$nodes` is bound to `$node` for `$visit`, which pushes the children the ray enters. A macro
/// rather than a function taking closures: `Bvh8::walk` is compiled for AVX, and a closure
/// defined in it is not (nor inlined into it).
macro_rules! pop_and_visit {
    ($nodes:expr, $stack:expr, $top:ident, $tmax:ident, $leaf:ident, |$node:ident| $visit:expr) => {{
        while $top > 0 {
            $top -= 1;
            // SAFETY: entries below `$top` were all written (`Slot`: pushes write at `$top` and
            // then raise it; this pops the last).
            let code = unsafe { $stack[$top].assume_init() };
            if code & LEAF != 0 {
                if $leaf(code & !LEAF, &mut $tmax) {
                    return true;
                }
                continue;
            }
            let $node = &$nodes[code as usize];
            $visit
        }
        false
    }};
}
pub(crate) use pop_and_visit;

/// A traversal stack entry, left unwritten until pushed: zeroing the whole stack first cost
/// every walk a memset (384 bytes a single-ray walk of the 8-wide tree). Only entries below the
/// stack's top are read, and each was written by its push.
pub(crate) type Slot<T> = std::mem::MaybeUninit<T>;

/// A child of a wide node: its box and its code (a node index, or `LEAF | leaf index`).
#[derive(Clone, Copy, Debug)]
pub struct WideChild {
    pub min: Vec3A,
    pub max: Vec3A,
    pub code: u32,
}

/// A binary BVH collapsed to nodes of up to `width` children (see [`collapse`]).
pub struct Wide {
    /// `width` slots a node, the root's first; node k's children are the first `counts[k]`.
    pub children: Vec<WideChild>,
    pub counts: Vec<u8>,
    /// Each binary leaf's `(first, count)`, by leaf number.
    pub leaves: Vec<(u32, u32)>,
    /// Levels of wide nodes on the deepest path.
    pub depth: usize,
}

impl Wide {
    /// Each node as `W` lanes, lane k for child k: its planes (`min x, min y, min z, max x,
    /// max y, max z`; unused lanes 0), its child codes (`EMPTY` for unused lanes) and the mask of
    /// lanes in use. `W` is the `width` it was collapsed to.
    pub fn lanes<const W: usize>(&self) -> impl Iterator<Item = ([[f32; W]; 6], [u32; W], u32)> + '_ {
        self.children.chunks(W).zip(&self.counts).map(|(slots, &n)| {
            let (mut planes, mut child, mut valid) = ([[0.0f32; W]; 6], [EMPTY; W], 0);
            for (lane, c) in slots[..n as usize].iter().enumerate() {
                for axis in 0..3 {
                    planes[axis][lane] = c.min[axis];
                    planes[3 + axis][lane] = c.max[axis];
                }
                child[lane] = c.code;
                valid |= 1 << lane;
            }
            (planes, child, valid)
        })
    }
}

/// Collapses a binary BVH (the root at 0) into nodes of up to `width` children: each node takes
/// the children of its largest inner children until it has `width`, the classic collapse of a
/// BVH2 into a BVH4 or BVH8. A root that is itself a leaf becomes leaf 0 of no node.
pub fn collapse(nodes: &[BinaryNode], width: usize) -> Wide {
    let mut out = Wide { children: Vec::new(), counts: Vec::new(), leaves: Vec::new(), depth: 0 };
    match nodes.first() {
        None => return out,
        Some(root) if root.count > 0 => {
            out.leaves.push((root.first, root.count));
            return out;
        }
        Some(_) => {}
    }
    let half_area = |n: &BinaryNode| {
        let d = (n.max - n.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    };
    let empty = WideChild { min: Vec3A::ZERO, max: Vec3A::ZERO, code: EMPTY };
    let add_node = |out: &mut Wide| {
        out.children.resize(out.children.len() + width, empty);
        out.counts.push(0);
        out.counts.len() - 1
    };
    add_node(&mut out);
    // (binary node, the wide node it becomes, its depth in the wide tree)
    let mut work = vec![(0usize, 0usize, 1usize)];
    let mut kids: Vec<usize> = Vec::with_capacity(width + 1);
    while let Some((b, at, depth)) = work.pop() {
        out.depth = out.depth.max(depth);
        let n = &nodes[b];
        kids.clear();
        kids.extend([n.first as usize, n.first as usize + 1]);
        while kids.len() < width {
            // The inner child of largest area opens up into its two children.
            let open = kids
                .iter()
                .enumerate()
                .filter(|(_, &k)| nodes[k].count == 0)
                .max_by(|a, b| half_area(&nodes[*a.1]).total_cmp(&half_area(&nodes[*b.1])))
                .map(|(i, _)| i);
            let Some(i) = open else { break };
            let k = kids[i];
            kids[i] = nodes[k].first as usize;
            kids.insert(i + 1, nodes[k].first as usize + 1);
        }
        for (slot, &k) in kids.iter().enumerate() {
            let c = &nodes[k];
            let code = if c.count > 0 {
                out.leaves.push((c.first, c.count));
                LEAF | (out.leaves.len() - 1) as u32
            } else {
                let idx = add_node(&mut out);
                work.push((k, idx, depth + 1));
                idx as u32
            };
            out.children[at * width + slot] = WideChild { min: c.min, max: c.max, code };
        }
        out.counts[at] = kids.len() as u8;
    }
    out
}

/// Pushes the children of `bits` (lane k: `child[k]`, entered at `near[k]`) onto the traversal
/// stack: with `NEAREST` sorted far to near, so that the nearest is popped first (an insertion
/// sort, at most `W` of them); else in lane order. Both wide trees share it.
#[inline(always)]
pub(crate) fn push_children<const NEAREST: bool, const W: usize>(
    mut bits: u32,
    near: &[f32; W],
    child: &[u32; W],
    stack: &mut [Slot<u32>],
    top: &mut usize,
) {
    if !NEAREST {
        while bits != 0 {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            stack[*top] = Slot::new(child[lane]);
            *top += 1;
        }
        return;
    }
    // One or two children (most nodes a ray enters) without the sort's scratch array; the same
    // order as the sort below gives them.
    let entry = |lane: usize| (near[lane], child[lane]);
    let first = bits.trailing_zeros() as usize;
    let rest = bits & bits.wrapping_sub(1);
    if rest == 0 {
        if bits != 0 {
            stack[*top] = Slot::new(child[first]);
            *top += 1;
        }
        return;
    }
    let second = rest.trailing_zeros() as usize;
    let rest2 = rest & (rest - 1);
    if rest2 == 0 {
        // The nearer is pushed last, to be popped first; at equal distances the later lane.
        let (a, b) = if near[first] < near[second] { (second, first) } else { (first, second) };
        stack[*top] = Slot::new(child[a]);
        stack[*top + 1] = Slot::new(child[b]);
        *top += 2;
        return;
    }
    // Three or four (most of the rest): a sorting network of selects, no loop whose length the
    // branch predictor has to guess (the insertion sort's compare mispredicted about once a call).
    let third = rest2.trailing_zeros() as usize;
    let rest3 = rest2 & (rest2 - 1);
    if rest3 == 0 {
        let mut o = [entry(first), entry(second), entry(third)];
        cmp_swap(&mut o, 0, 1);
        cmp_swap(&mut o, 1, 2);
        cmp_swap(&mut o, 0, 1);
        push_ordered(&o, stack, top);
        return;
    }
    if rest3 & (rest3 - 1) == 0 {
        let mut o = [entry(first), entry(second), entry(third), entry(rest3.trailing_zeros() as usize)];
        cmp_swap(&mut o, 0, 1);
        cmp_swap(&mut o, 2, 3);
        cmp_swap(&mut o, 0, 2);
        cmp_swap(&mut o, 1, 3);
        cmp_swap(&mut o, 1, 2);
        push_ordered(&o, stack, top);
        return;
    }
    let mut order = [(0.0f32, 0u32); W];
    let n = far_to_near(bits, entry, &mut order);
    push_ordered(&order[..n], stack, top);
}

/// Pushes the stack entries of `o` (ordered far to near: the nearest last, to be popped first).
#[inline(always)]
pub(crate) fn push_ordered<T: Copy>(o: &[(f32, T)], stack: &mut [Slot<T>], top: &mut usize) {
    for (k, &(_, c)) in o.iter().enumerate() {
        stack[*top + k] = Slot::new(c);
    }
    *top += o.len();
}

/// The lanes set in `bits`, as `entry(lane)` gives them (`(entry distance, what)`), into `order`
/// far to near (larger distance first; equal distances in lane order): an insertion
/// sort. Returns how many there are.
#[inline(always)]
pub(crate) fn far_to_near<T: Copy, const W: usize>(
    mut bits: u32,
    entry: impl Fn(usize) -> (f32, T),
    order: &mut [(f32, T); W],
) -> usize {
    let mut n = 0;
    while bits != 0 {
        let lane = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let e = entry(lane);
        let mut i = n;
        while i > 0 && order[i - 1].0 < e.0 {
            order[i] = order[i - 1];
            i -= 1;
        }
        order[i] = e;
        n += 1;
    }
    n
}

/// Orders entries `a < b` of `o` far to near (larger entry distance first), with selects.
#[inline(always)]
fn cmp_swap<const N: usize>(o: &mut [(f32, u32); N], a: usize, b: usize) {
    let (x, y) = (o[a], o[b]);
    let swap = x.0 < y.0;
    o[a] = if swap { y } else { x };
    o[b] = if swap { x } else { y };
}
