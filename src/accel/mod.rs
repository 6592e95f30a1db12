//! The acceleration structure: one BVH over every primitive of the scene, spheres, triangles,
//! cones and instances of meshes together, behind its queries: `closest_hit` (and `closest_hits`
//! for a packet of eye rays) and `occluded` (with a transparent variant that visits every
//! blocker). obvhs builds it as a BVH2; [`bvh`] collapses that to eight children a node where the
//! CPU has AVX, four elsewhere, and traverses it.
//!
//! This is the only module that imports obvhs. obvhs hands out BVH-order primitive ids; they never
//! leave this module: shapes are copied into BVH order once at build time (faster than indexing
//! through `primitive_indices`) and hits report the caller's own index. A leaf's triangles are
//! kept four to a pack and tested four at once, then its spheres likewise; then its cones and
//! cylinders, their bounds four at once, each that passes solved alone ([`packs`]).

mod bvh;
mod hit;
mod instanced;
mod leaf;
mod packs;
mod shapes;

pub use bvh::{Width, PACKET};
pub use hit::{Hit, Occluder, Visit, NO_SUB};

use bvh::{BinaryNode, Tree};
use instanced::{InstancedBvh, Item, Placed};
use leaf::Span;
use shapes::{map_indices, ShapeBvh, PACKED_MAX};

use crate::geometry::{box_corners, Ray, Shape, WatertightRay};
use glam::{Affine3A, Vec3A};
use obvhs::{aabb::Aabb, Boundable, BvhBuildParams};
use std::time::Duration;

/// A placed copy of a mesh: the mesh's own BVH, built once and shared by every copy, seen through
/// the copy's transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    pub mesh: u32,
    pub to_world: Affine3A,
}

/// The BVH and what it holds, in BVH order. `Default` is the empty one: every ray misses.
#[derive(Debug, Default)]
pub struct Accel {
    layout: Layout,
}

/// The three ways a BVH holds its primitives.
#[derive(Debug, Default)]
enum Layout {
    /// No primitive (or none with finite bounds): every ray misses.
    #[default]
    Empty,
    /// Shapes alone, packed or, for a huge scene, not ([`ShapeBvh`]): the common case, kept free
    /// of the instance branch (with it, renders without instances measured 4-5% slower).
    Shapes(ShapeBvh),
    /// Shapes and instances of meshes.
    Instanced(InstancedBvh),
}

/// A shape's box as the BVH sees it: padded by a few units in the last place.
///
/// The slab test in obvhs computes `(bound - origin) · inv_dir` in plain f32 without the error
/// bound of a robust traversal (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so a ray through
/// a box's face, edge or corner, where a shared mesh vertex lies, could be rejected by a rounding
/// of the entry and exit distances (rays through the vertices of a closed sphere escaped it).
/// Padding each box by 2^-20 of its own magnitude plus 2^-24 of the scene's makes the boxes
/// conservative for rays starting anywhere near the scene.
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

/// Which piece of its cone a BVH item is: `piece` of `pieces` (0 of 1 for a whole cone).
#[derive(Clone, Copy, Debug)]
struct Cut {
    piece: u8,
    pieces: u8,
}

const WHOLE: Cut = Cut { piece: 0, pieces: 1 };

/// The items a BVH is built over, in the caller's order: each one's caller index and bounds, and
/// which piece of a cut cone it is (`cuts` empty while no cone is cut).
#[derive(Default)]
struct Items {
    callers: Vec<u32>,
    bounds: Vec<(Vec3A, Vec3A)>,
    cuts: Vec<Cut>,
}

impl Items {
    /// The shapes, then the instances that can be hit (instance `k`, its world bounds). A
    /// primitive whose bounds are not finite (only a program can make one: the readers refuse NaN
    /// and infinite numbers) is left out, never hit: NaN bounds would corrupt the build for every
    /// other primitive. A long thin cone is cut along its axis into pieces, each its own item with
    /// its own tighter box (`Cone::piece_count`).
    fn gather(shapes: &[Shape], instances: &[(u32, (Vec3A, Vec3A))]) -> Items {
        let finite = |b: &(Vec3A, Vec3A)| b.0.is_finite() && b.1.is_finite();
        let mut items = Items {
            callers: Vec::with_capacity(shapes.len() + instances.len()),
            bounds: Vec::with_capacity(shapes.len() + instances.len()),
            cuts: Vec::new(),
        };
        // The per-primitive passes run in parallel (order kept): for a 1M-triangle mesh they
        // took a fifth of the BVH build's time on one thread.
        let shape_bounds: Vec<(Vec3A, Vec3A)> = map_indices(shapes.len(), |i| shapes[i].bounds());
        for (i, b) in shape_bounds.into_iter().enumerate() {
            if !finite(&b) {
                continue;
            }
            let cone = match shapes[i] {
                Shape::Cone(c) => Some((c, c.piece_count())).filter(|&(_, k)| k > 1),
                _ => None,
            };
            if let Some((c, k)) = cone {
                items.cuts.resize(items.callers.len(), WHOLE);
                for p in 0..k {
                    items.callers.push(i as u32);
                    items.bounds.push(c.piece(p, k).bounds());
                    items.cuts.push(Cut { piece: p, pieces: k });
                }
            } else {
                items.callers.push(i as u32);
                items.bounds.push(b);
            }
        }
        for &(k, b) in instances {
            if finite(&b) {
                items.callers.push((shapes.len() + k as usize) as u32);
                items.bounds.push(b);
            }
        }
        if !items.cuts.is_empty() {
            items.cuts.resize(items.callers.len(), WHOLE);
        }
        items
    }
}

/// obvhs's BVH2 over the padded `bounds` (not empty): its nodes, and each BVH position's index
/// into `bounds`.
///
/// obvhs's BVH2 builder rather than its CWBVH: the CWBVH's traversal measured slower here, clamps
/// node entry at 1e-4 and its stack at 32 levels. `fast_build` rather than `medium_build`: the SPD
/// renders took the same time with either, while a 1M-triangle build took a fifth less. It has no
/// pre-splits, so each primitive sits in exactly one leaf and the any-hit visitor of
/// `occluded_by` sees each blocker once.
fn binary_bvh(bounds: &[(Vec3A, Vec3A)]) -> (Vec<BinaryNode>, Vec<u32>) {
    let magnitude = bounds.iter().map(|(lo, hi)| lo.abs().max(hi.abs()).max_element()).fold(0.0f32, f32::max);
    let bounded: Vec<BoundedShape> = map_indices(bounds.len(), |i| BoundedShape::new(bounds[i], magnitude));
    let bvh =
        obvhs::bvh2::builder::build_bvh2(&bounded, BvhBuildParams::fast_build(), &mut Duration::default());
    drop(bounded);
    let nodes = bvh
        .nodes
        .iter()
        .map(|n| BinaryNode { min: n.aabb.min, max: n.aabb.max, first: n.first_index, count: n.prim_count })
        .collect();
    (nodes, bvh.primitive_indices)
}

/// The world bounds of a box seen through a transform: the box of its eight corners.
fn transformed_bounds(b: (Vec3A, Vec3A), m: &Affine3A) -> (Vec3A, Vec3A) {
    let mut lo = Vec3A::splat(f32::INFINITY);
    let mut hi = Vec3A::splat(f32::NEG_INFINITY);
    for c in box_corners(b.0, b.1) {
        let w = m.transform_point3a(c);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

impl Accel {
    /// Builds the BVH over `shapes` (the caller's indices are their positions in the slice).
    pub fn build(shapes: &[Shape]) -> Accel {
        Self::build_packing(shapes, &[], &[], PACKED_MAX, Width::Widest)
    }

    /// Builds the BVH over `shapes` and `instances` of `meshes` (the triangles of each mesh, in
    /// its own space; each mesh's BVH is built once). Instance `k` has the index
    /// `shapes.len() + k`.
    pub fn build_with_instances(shapes: &[Shape], meshes: &[&[Shape]], instances: &[Instance]) -> Accel {
        Self::build_packing(shapes, meshes, instances, PACKED_MAX, Width::Widest)
    }

    /// [`Accel::build`] with nodes of the given width (tests and benches compare the two).
    pub fn build_width(shapes: &[Shape], width: Width) -> Accel {
        Self::build_packing(shapes, &[], &[], PACKED_MAX, width)
    }

    /// [`Accel::build_with_instances`], the leaves packed only below `packed_max` primitives (a
    /// parameter so that a test can take the unpacked layout on a small scene).
    fn build_packing(
        shapes: &[Shape],
        meshes: &[&[Shape]],
        instances: &[Instance],
        packed_max: usize,
        width: Width,
    ) -> Accel {
        let meshes: Vec<Option<ShapeBvh>> =
            meshes.iter().map(|m| Self::shape_bvh(m, packed_max, width)).collect();
        let placed: Vec<Placed> =
            instances.iter().map(|i| Placed { mesh: i.mesh, to_object: i.to_world.inverse() }).collect();
        if instances.is_empty() {
            return Accel {
                layout: Self::shape_bvh(shapes, packed_max, width).map_or(Layout::Empty, Layout::Shapes),
            };
        }
        // An instance of an empty or unknown mesh keeps its index and is never hit.
        let inst_bounds: Vec<(u32, (Vec3A, Vec3A))> = instances
            .iter()
            .enumerate()
            .filter_map(|(k, inst)| {
                let tree = &meshes.get(inst.mesh as usize)?.as_ref()?.tree;
                Some((k as u32, transformed_bounds(tree.bounds(), &inst.to_world)))
            })
            .collect();
        let items = Items::gather(shapes, &inst_bounds);
        if items.bounds.is_empty() {
            return Accel::default();
        }
        let order = Ordered::new(items, width);
        let n = shapes.len() as u32;
        let item = |j: usize| {
            let id = order.ids[j];
            if id < n {
                Item::Shape(order.shape(shapes, j, id))
            } else {
                Item::Instance(id - n)
            }
        };
        let items = map_indices(order.ids.len(), item);
        let leaves = Span::of_ranges(&order.ranges);
        let Ordered { tree, ids, .. } = order;
        Accel { layout: Layout::Instanced(InstancedBvh { tree, leaves, items, ids, meshes, placed }) }
    }

    /// The BVH over shapes alone; `None` when none has finite bounds.
    fn shape_bvh(shapes: &[Shape], packed_max: usize, width: Width) -> Option<ShapeBvh> {
        let items = Items::gather(shapes, &[]);
        if items.bounds.is_empty() {
            return None;
        }
        let Ordered { tree, ranges, ids, cuts } = Ordered::new(items, width);
        let shape_of = |j: usize, id: u32| shape_of(shapes, &cuts, j, id);
        Some(ShapeBvh::new(tree, &ranges, ids, &shape_of, packed_max))
    }

    /// Children a node holds: 8 or 4 (0 for an empty scene).
    pub fn node_width(&self) -> usize {
        self.tree().map_or(0, Tree::width)
    }

    fn tree(&self) -> Option<&Tree> {
        match &self.layout {
            Layout::Empty => None,
            Layout::Shapes(s) => Some(&s.tree),
            Layout::Instanced(i) => Some(&i.tree),
        }
    }

    /// The bounds of everything in the BVH.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        self.tree().map(Tree::bounds)
    }

    /// Number of BVH nodes (for statistics): the scene's tree and every instanced mesh's.
    pub fn node_count(&self) -> usize {
        let meshes = match &self.layout {
            Layout::Instanced(i) => i.meshes.iter().flatten().map(|m| m.tree.node_count()).sum(),
            _ => 0,
        };
        self.tree().map_or(0, Tree::node_count) + meshes
    }

    /// The shape at `slot` (`None` for an instance or no slot of this BVH). The scene keeps no
    /// copy of its shapes: this BVH's, in its order, are the only ones.
    #[inline]
    fn shape_in(&self, slot: u32) -> Option<Shape> {
        match &self.layout {
            Layout::Empty => None,
            Layout::Shapes(s) => s.shape_in(slot),
            Layout::Instanced(i) => i.shape_in(slot),
        }
    }

    /// The shape a hit of this BVH is on (`None` for an instance, or a hit not from this BVH).
    #[inline]
    pub fn shape_at(&self, hit: &Hit) -> Option<Shape> {
        self.shape_in(hit.slot)
    }

    /// Every shape in the BVH with the caller's index of it, in BVH order.
    fn shapes_with_ids(&self) -> Box<dyn Iterator<Item = (u32, Shape)> + '_> {
        match &self.layout {
            Layout::Empty => Box::new(std::iter::empty()),
            Layout::Shapes(s) => s.shapes_with_ids(),
            Layout::Instanced(i) => Box::new(i.shapes_with_ids()),
        }
    }

    /// Every shape in the BVH, in BVH order.
    pub fn shape_iter(&self) -> impl Iterator<Item = Shape> + '_ {
        self.shapes_with_ids().map(|(_, s)| s)
    }

    /// Every shape in the BVH with the caller's index of it, in the caller's order. Shapes left
    /// out of the BVH (non-finite bounds) are missing.
    pub fn shapes(&self) -> Vec<(u32, Shape)> {
        let mut out: Vec<(u32, Shape)> = self.shapes_with_ids().collect();
        out.sort_by_key(|&(id, _)| id);
        out
    }

    /// Bytes held: nodes, leaves, the shapes in BVH order (packs included, with their unused
    /// lanes), index arrays, and the meshes instances place.
    pub fn memory_bytes(&self) -> usize {
        match &self.layout {
            Layout::Empty => 0,
            Layout::Shapes(s) => s.memory_bytes(),
            Layout::Instanced(i) => i.memory_bytes(),
        }
    }

    /// The nearest primitive along the ray within `(tmin, tmax)`.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        match &self.layout {
            Layout::Empty => None,
            Layout::Shapes(s) => s.closest_hit(ray),
            Layout::Instanced(i) => i.closest_hit(ray),
        }
    }

    /// [`Accel::closest_hit`] of each of up to [`PACKET`] rays (ray `r` where bit `r` of `active`
    /// is set; the others get `None`), written into `out`: traced together as one packet where
    /// they can be (rays from neighbouring pixels enter mostly the same nodes, and a packet
    /// fetches and orders each node once for all of them), else one at a time. Each answer is
    /// the one `closest_hit` gives the ray alone. Into `out` rather than returned: moving the
    /// eight answers out cost three `memcpy` calls a packet.
    #[inline]
    pub fn closest_hits(&self, rays: &[Ray; PACKET], active: u32, out: &mut [Option<Hit>; PACKET]) {
        // A lone ray is faster alone: the packet's set-up is for eight.
        if active.count_ones() > 1 && self.closest_packet(rays, active, out) {
            return;
        }
        for (r, o) in out.iter_mut().enumerate() {
            *o = if active & (1 << r) != 0 { self.closest_hit(&rays[r]) } else { None };
        }
    }

    /// The rays of [`Accel::closest_hits`] traced as one packet; false (and `out` as it was)
    /// where they cannot go together: rays whose directions differ in sign or in the axis order
    /// of Woop's shear, an instanced scene, a tree that is not 8-wide.
    pub(crate) fn closest_packet(
        &self,
        rays: &[Ray; PACKET],
        active: u32,
        out: &mut [Option<Hit>; PACKET],
    ) -> bool {
        match &self.layout {
            Layout::Shapes(s) => s.closest_packet(rays, active, out),
            _ => false,
        }
    }

    /// True when anything lies along the ray within `(tmin, tmax)`. Stops at the first blocker.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_by(ray, |_, _| Visit::Stop)
    }

    /// Shows `visit` every primitive along the ray within `(tmin, tmax)`, once for each time the
    /// ray crosses its surface there (a sphere or an open cone up to twice, a triangle once), in
    /// no particular order, until it answers `Stop`; returns true if it did. It is given the
    /// primitive's index and, inside an instance, the triangle's index in its mesh (`NO_SUB`
    /// otherwise). For transparent shadows: the visitor multiplies up the transmission and stops
    /// at an opaque blocker.
    pub fn occluded_by(&self, ray: &Ray, mut visit: impl FnMut(u32, u32) -> Visit) -> bool {
        self.occluded_by_at(ray, |prim, sub, _| visit(prim, sub))
    }

    /// As [`Accel::occluded_by`], the visitor also given where the blocker sits in the BVH, which
    /// [`Accel::blocks`] can test again alone ([`Occluder::NONE`] inside an instance).
    pub fn occluded_by_at(&self, ray: &Ray, mut visit: impl FnMut(u32, u32, Occluder) -> Visit) -> bool {
        match &self.layout {
            Layout::Empty => false,
            Layout::Shapes(s) => s.occluded_by_at(ray, &mut visit),
            Layout::Instanced(i) => i.occluded_by(ray, &mut |prim, sub| visit(prim, sub, Occluder::NONE)),
        }
    }

    /// Whether the one shape `occ` lies along the ray within `(tmin, tmax)`: the test of a shadow
    /// ray against the blocker that stopped the last one, before any traversal.
    #[inline]
    pub fn blocks(&self, occ: Occluder, ray: &Ray) -> bool {
        let Layout::Shapes(s) = &self.layout else { return false };
        s.shape_in(occ.0).is_some_and(|sh| sh.intersect(ray, &WatertightRay::new(ray.dir)).is_some())
    }
}

/// The items in BVH order: the wide tree, each leaf's `(first, count)` range of BVH positions,
/// the caller's index at each position, and which piece of a cut cone it is.
struct Ordered {
    tree: Tree,
    ranges: Vec<(u32, u32)>,
    ids: Vec<u32>,
    cuts: Vec<Cut>,
}

impl Ordered {
    fn new(items: Items, width: Width) -> Ordered {
        let Items { callers, bounds, cuts } = items;
        let (binary, order) = binary_bvh(&bounds);
        drop(bounds);
        let ids: Vec<u32> = map_indices(order.len(), |j| callers[order[j] as usize]);
        let cuts = if cuts.is_empty() { cuts } else { map_indices(order.len(), |j| cuts[order[j] as usize]) };
        let (tree, ranges) = Tree::from_binary(&binary, width);
        Ordered { tree, ranges, ids, cuts }
    }

    /// The shape at BVH position `j`, whose caller index is `id`.
    fn shape(&self, shapes: &[Shape], j: usize, id: u32) -> Shape {
        shape_of(shapes, &self.cuts, j, id)
    }
}

/// The shape at BVH position `j`, whose caller index is `id`: the caller's, or its piece.
#[inline]
fn shape_of(shapes: &[Shape], cuts: &[Cut], j: usize, id: u32) -> Shape {
    let shape = shapes[id as usize];
    match (shape, cuts.get(j)) {
        (Shape::Cone(c), Some(cut)) if cut.pieces > 1 => Shape::Cone(c.piece(cut.piece, cut.pieces)),
        _ => shape,
    }
}

/// Scene bounds (for statistics and checks); `None` when empty.
pub fn bounds(shapes: &[Shape]) -> Option<(Vec3A, Vec3A)> {
    shapes.iter().map(Shape::bounds).reduce(|(a0, a1), (b0, b1)| (a0.min(b0), a1.max(b1)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cone, Sphere, Triangle, WatertightRay};

    /// The reciprocals and the shear of every kind of direction component (zeros of both signs,
    /// the 1e-30 threshold, subnormals, huge values, infinities, NaN) equal the scalar formulas
    /// they were written from, bit for bit.
    #[test]
    fn ray_set_up_equals_the_scalar_formulas() {
        let specials = [
            0.0f32,
            -0.0,
            1e-30,
            -1e-30,
            9.9e-31,
            -9.9e-31,
            1e-40,
            -1e-40,
            1e-20,
            0.5,
            -0.5,
            1.0,
            -3.0,
            1e31,
            -1e31,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut rng = crate::test_rng::Rng(0x2545_f491_4f6c_dd1d);
        let bits = |v: Vec3A| v.to_array().map(f32::to_bits);
        for i in 0..100_000 {
            let mut pick = || {
                if i < specials.len().pow(3) || rng.f() < 0.3 {
                    specials[(rng.f() * specials.len() as f32) as usize % specials.len()]
                } else {
                    2.0 * rng.f() - 1.0
                }
            };
            let dir = Vec3A::new(pick(), pick(), pick());
            let ray = Ray { origin: Vec3A::ZERO, dir, tmin: 0.0, tmax: 1.0 };
            let q = Vec3A::ONE / dir;
            let inv =
                |d: f32, q: f32| if d.abs() < 1e-30 { 1e30f32.copysign(d) } else { q.clamp(-1e30, 1e30) };
            let want = Vec3A::new(inv(dir.x, q.x), inv(dir.y, q.y), inv(dir.z, q.z));
            assert_eq!(bits(bvh::traversal_ray(&ray).inv_dir), bits(want), "{dir}");
            // Woop et al.'s shear, the lanes picked by index.
            let w = WatertightRay::new(dir);
            let kz = WatertightRay::dominant_axis(dir);
            let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
            if dir[kz] < 0.0 {
                std::mem::swap(&mut kx, &mut ky);
            }
            let s = Vec3A::new(dir[kx], dir[ky], 1.0) / Vec3A::splat(dir[kz]);
            assert_eq!((w.kx, w.ky), (kx, ky), "{dir}");
            assert_eq!(bits(Vec3A::new(w.sx, w.sy, w.sz)), bits(s), "{dir}");
        }
    }

    /// The layout for scenes too large for the packs answers every query as the packed one:
    /// the same hits, bit for bit (the same primitive at exact ties too), the same blockers.
    #[test]
    fn unpacked_layout_answers_as_the_packed_one() {
        let mut rng = crate::test_rng::Rng(0x9e37_79b9);
        let mut v = |s: f32| rng.v(s);
        let shapes: Vec<Shape> = (0..3000)
            .filter_map(|i| {
                let c = v(40.0);
                match i % 3 {
                    0 => Some(Shape::Sphere(Sphere::new(c, 0.2 + v(1.0).x.abs()))),
                    1 => Some(Shape::Triangle(Triangle::new(c, c + v(3.0), c + v(3.0)))),
                    _ => Cone::new(c, 0.3, c + v(4.0), 0.1, false).map(Shape::Cone),
                }
            })
            .collect();
        let packed = Accel::build(&shapes);
        let unpacked = Accel::build_packing(&shapes, &[], &[], 0, Width::Widest);
        assert!(matches!(&packed.layout, Layout::Shapes(s) if s.is_packed()));
        assert!(matches!(&unpacked.layout, Layout::Shapes(s) if !s.is_packed()));
        assert_eq!(packed.shapes(), unpacked.shapes());
        let mut hits = 0;
        for i in 0..20_000 {
            let o = v(60.0);
            let Some(d) = (v(30.0) - o).try_normalize() else { continue };
            let mut ray = Ray::new(o, d);
            if i % 4 == 0 {
                ray.tmax = 10.0 + v(60.0).x.abs();
            }
            let (a, b) = (packed.closest_hit(&ray), unpacked.closest_hit(&ray));
            assert_eq!(a.map(|h| h.t.to_bits()), b.map(|h| h.t.to_bits()), "ray {i}");
            if let (Some(a), Some(b)) = (a, b) {
                hits += 1;
                assert_eq!(a.prim, b.prim, "ray {i}");
                assert_eq!((a.b1, a.b2), (b.b1, b.b2), "ray {i}");
                assert_eq!(packed.shape_at(&a), unpacked.shape_at(&b), "ray {i}");
            }
            let blockers = |acc: &Accel| {
                let mut seen = Vec::new();
                acc.occluded_by(&ray, |p, _| {
                    seen.push(p);
                    Visit::Continue
                });
                seen.sort();
                seen
            };
            assert_eq!(blockers(&packed), blockers(&unpacked), "ray {i}");
        }
        assert!(hits > 2000, "hits {hits}");
    }

    /// Coherent packets of eye rays go through the 8-wide tree together, where the CPU has one;
    /// rays of mixed directions go one by one; and either way each answer is `closest_hit`'s,
    /// bit for bit.
    #[test]
    fn packets_go_together_where_they_can() {
        let mut rng = crate::test_rng::Rng(0xd1b5_4a32_d192_ed03);
        let mut v = |s: f32| rng.v(s);
        let shapes: Vec<Shape> = (0..2400)
            .filter_map(|i| {
                let c = v(40.0);
                match i % 8 {
                    0 => Some(Shape::Sphere(Sphere::new(c, 0.2 + v(1.0).x.abs()))),
                    1 => Cone::new(c, 0.3, c + v(4.0), 0.1, false).map(Shape::Cone),
                    _ => Some(Shape::Triangle(Triangle::new(c, c + v(3.0), c + v(3.0)))),
                }
            })
            .collect();
        let accel = Accel::build(&shapes);
        let (mut together, mut alone) = (0, 0);
        for i in 0..4000 {
            let eye = v(70.0);
            let (aim, du, dv) = (v(20.0), v(0.1), v(0.1));
            let rays: [Ray; PACKET] = std::array::from_fn(|k| {
                let d = if i % 4 == 0 { v(2.0) } else { aim + du * k as f32 + dv * (k % 3) as f32 - eye };
                Ray::new(eye, d.normalize_or(Vec3A::X))
            });
            let mut out = [None; PACKET];
            if accel.closest_packet(&rays, (1 << PACKET) - 1, &mut out) {
                together += 1;
            } else {
                alone += 1;
                accel.closest_hits(&rays, (1 << PACKET) - 1, &mut out);
            }
            for (k, r) in rays.iter().enumerate() {
                assert_eq!(
                    format!("{:?}", out[k]),
                    format!("{:?}", accel.closest_hit(r)),
                    "packet {i} lane {k}"
                );
            }
        }
        if accel.node_width() == 8 {
            assert!(together > 2_000, "only {together} packets traced together");
        }
        assert!(alone > 800, "only {alone} packets traced one ray at a time");
    }
}
