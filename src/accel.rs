//! The acceleration structure: one BVH over every primitive of the scene, spheres and triangles
//! together, behind two queries: `closest_hit` and `occluded` (with a transparent variant that
//! visits every blocker). obvhs builds it as a BVH2; `bvh8` collapses that to eight children a
//! node where the CPU has AVX, `bvh4` to four elsewhere, and each traverses its tree.
//!
//! This is the only module that imports obvhs. obvhs hands out BVH-order primitive ids; they never
//! leave this module: shapes are copied into BVH order once at build time (measured 0-15% faster than
//! indexing through `primitive_indices`, see NOTES-obvhs.md) and hits report the caller's own index.
//! A leaf's triangles are kept four to a pack (`tri4`) and tested four at once, then its spheres
//! likewise (`sphere4`); then its cones and cylinders, their bounds four at once (`cone4`), each
//! that passes solved alone.

use crate::bvh4::{BinaryNode, Bvh4, TraversalRay};
#[cfg(target_arch = "x86_64")]
use crate::bvh8::Bvh8;
use crate::cone4::Cone4;
use crate::geometry::{
    box_corners, by_axis_order, intersect_in_order, Cone, Ray, Shape, ShapeHit, WatertightRay,
};
use crate::sphere4::Sphere4;
use crate::tri4::Tri4;
use glam::{Affine3A, Vec3A};
use obvhs::{aabb::Aabb, Boundable, BvhBuildParams};
use rayon::prelude::*;
use std::time::Duration;

/// The closest hit of a ray: the caller's primitive index, distance and barycentrics. For an
/// instance (`prim` at or past the shapes), `sub` is the triangle within its mesh; else `NO_SUB`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub prim: u32,
    pub sub: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
    /// Where the hit item sits inside the BVH, for [`Accel::shape_at`]; `u32::MAX` for a hit not
    /// found through a BVH.
    pub(crate) slot: u32,
}

/// `Hit::sub` of a hit that is not inside an instance.
pub const NO_SUB: u32 = u32::MAX;

/// A placed copy of a mesh: the mesh's own BVH, built once and shared by every copy, seen through
/// the copy's transform. Rays are taken into the mesh's space (`o' = M⁻¹o`, `d' = M⁻¹d`, the
/// direction not renormalised, so that distances `t` stay those of the world ray).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    pub mesh: u32,
    pub to_world: Affine3A,
}

/// What the top-level BVH holds: a shape, or (the index of) an instance of a mesh. Kept to the
/// size of a shape, the instance's transform aside: with the transform inline the items grew by a
/// quarter and renders without any instance measured 7-8% slower.
#[derive(Clone, Copy, Debug)]
enum Item {
    Shape(Shape),
    Instance(u32),
}

/// An instance as traversal needs it.
#[derive(Clone, Copy, Debug)]
struct Placed {
    mesh: u32,
    to_object: Affine3A,
}

/// A blocker found by [`Accel::occluded_by_at`], kept to be tested again alone with
/// [`Accel::blocks`] (its place in the BVH, which stays inside this module).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occluder(u32);

impl Occluder {
    /// No blocker: `blocks` is always false.
    pub const NONE: Occluder = Occluder(u32::MAX);
}

/// What an `occluded_by` visitor says of one blocker it is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visit {
    Continue,
    Stop,
}

/// A shape's box as the BVH sees it: padded by a few units in the last place.
///
/// The slab test in obvhs computes `(bound - origin) · inv_dir` in plain f32 without the error
/// bound of a robust traversal (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013), so a ray through
/// a box's face, edge or corner, where a shared mesh vertex lies, could be rejected by a rounding
/// of the entry and exit distances: measured as 84 of 24,576 rays through the vertices of a closed
/// 8192-triangle sphere escaping it. Padding each box by 2^-20 of its own magnitude plus 2^-24 of the
/// scene's makes the boxes conservative for rays starting anywhere near the scene.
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

/// `f` of every item, in order: in parallel from [`PAR_MIN`] items on, else on this thread. A
/// parallel pass called from outside the pool hands its work to the pool's threads and waits,
/// some microseconds however small the pass (measured: a 4-primitive build took 21 µs with its
/// passes parallel, 1.7 µs without).
fn map_all<T: Sync, U: Send>(items: &[T], f: impl Fn(&T) -> U + Sync + Send) -> Vec<U> {
    map_indices(items.len(), |i| f(&items[i]))
}

/// `f` of every index below `n`, in order, as [`map_all`].
fn map_indices<U: Send>(n: usize, f: impl Fn(usize) -> U + Sync + Send) -> Vec<U> {
    if n < PAR_MIN {
        (0..n).map(f).collect()
    } else {
        (0..n).into_par_iter().with_min_len(PAR_MIN / 4).map(f).collect()
    }
}

const PAR_MIN: usize = 1 << 16;

/// What a BVH leaf holds: `tris` triangles in the packs from `packs`, `n_spheres` spheres in the
/// sphere packs from `spheres`, then `n_others` shapes (or, over instances, items) from `others`.
/// Where the leaves are packed (`Accel::packed`), the others are cones, four to a pack as the
/// triangles are: a leaf's start at a multiple of four in `others`, the bounds of `others + k` in
/// lane `k % 4` of cone pack `(others + k) / 4` (kept at 24 bytes: with a field for the cone packs'
/// start, the leaf's fetch made balls' render 1.0% more instructions).
#[derive(Clone, Copy, Debug)]
struct Leaf {
    packs: u32,
    tris: u32,
    spheres: u32,
    n_spheres: u32,
    others: u32,
    n_others: u32,
}

/// A slot (where a primitive sits, kept in hits and occluders) with this bit set is an index into
/// `others` or `items`; with `SPHERE` set instead, lane `slot % 4` of sphere pack `slot / 4` (the
/// bit aside); with neither, lane `slot % 4` of triangle pack `slot / 4`.
const OTHER: u32 = 1 << 31;
const SPHERE: u32 = 1 << 30;
/// Primitives up to which the leaves are packed (see `build_with_instances`).
const PACKED_MAX: usize = 1 << 28;

/// The BVH and what it holds, in BVH order. `Default` is the empty one: every ray misses.
#[derive(Default)]
pub struct Accel {
    /// `None` for a scene without primitives: every ray misses. Built by obvhs as a BVH2, then
    /// collapsed to eight or four children a node for traversal.
    bvh: Option<Tree>,
    /// Each leaf of the wide tree, by number.
    leaves: Vec<Leaf>,
    /// When there is no instance: the triangles and the spheres, four to a pack, and the other
    /// shapes, in BVH order. This is the only copy of the scene's shapes (`shape_at` rebuilds a
    /// triangle or a sphere).
    packs: Vec<Tri4>,
    sphere_packs: Vec<Sphere4>,
    others: Vec<Shape>,
    /// Where the leaves are packed (`packed`), the others are cones: their bounds, four to a
    /// pack (lane `k % 4` of pack `k / 4` for `others[k]`), for their first test.
    cone_packs: Vec<Cone4>,
    packed: bool,
    /// With instances: every shape and instance (no packs).
    items: Vec<Item>,
    /// The caller's index of each pack lane (`u32::MAX` for an unused one), and of each of
    /// `others` or `items`.
    pack_ids: Vec<u32>,
    sphere_ids: Vec<u32>,
    other_ids: Vec<u32>,
    /// The meshes that instances place, each with its own BVH, and the instances.
    meshes: Vec<Accel>,
    placed: Vec<Placed>,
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
enum Tree {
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
    fn from_binary(nodes: &[BinaryNode], width: Width) -> (Tree, Vec<(u32, u32)>) {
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

    #[inline(always)]
    fn closest(&self, ray: &TraversalRay, leaf: impl FnMut(u32, &mut f32)) {
        on_tree!(self, b => b.closest(ray, leaf))
    }

    #[inline(always)]
    fn any(&self, ray: &TraversalRay, leaf: impl FnMut(u32) -> bool) -> bool {
        on_tree!(self, b => b.any(ray, leaf))
    }

    fn bounds(&self) -> (Vec3A, Vec3A) {
        on_tree!(self, b => b.bounds())
    }

    fn misses_all(&self, ray: &TraversalRay) -> bool {
        on_tree!(self, b => b.misses_all(ray))
    }

    fn node_count(&self) -> usize {
        on_tree!(self, b => b.node_count())
    }

    fn memory_bytes(&self) -> usize {
        on_tree!(self, b => b.memory_bytes())
    }

    fn width(&self) -> usize {
        match self {
            Tree::Four(_) => 4,
            #[cfg(target_arch = "x86_64")]
            Tree::Eight(_) => 8,
        }
    }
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
    ///
    /// obvhs's BVH2 builder rather than its CWBVH: the CWBVH's traversal measured slower here
    /// (NOTES-obvhs.md: 8.4 vs 10.5 Mrays/s primary at 10k triangles), clamps node entry at 1e-4
    /// and its stack at 32 levels. The BVH2 is then collapsed to a BVH8 traversed eight boxes at a
    /// time with AVX (`bvh8`), or where the CPU lacks AVX a BVH4 four at a time (`bvh4`). The
    /// BVH4 measured against obvhs's own BVH2 traversal, 1 thread, criterion, primary
    /// rays bunny 6.30 → 8.26 Mrays/s, gears 2.23 → 2.79, the 1M grid 2.61 → 2.87; shadow rays
    /// (occlusion) bunny 3.50 → 5.18, grid 1.54 → 2.32, tetra 6.35 → 7.15.
    /// `fast_build` has no pre-splits, so each primitive sits in exactly one leaf and the any-hit
    /// visitor of `occluded_by` sees each blocker once.
    pub fn build(shapes: &[Shape]) -> Accel {
        Self::build_with_instances(shapes, Vec::new(), &[])
    }

    /// Builds the BVH over `shapes` and `instances` of `meshes` (each mesh's own BVH built by the
    /// caller with `build`). Instance `k` has the index `shapes.len() + k`.
    pub fn build_with_instances(shapes: &[Shape], meshes: Vec<Accel>, instances: &[Instance]) -> Accel {
        Self::build_packing(shapes, meshes, instances, PACKED_MAX, Width::Widest)
    }

    /// [`Accel::build`] with nodes of the given width (tests and benches compare the two).
    pub fn build_width(shapes: &[Shape], width: Width) -> Accel {
        Self::build_packing(shapes, Vec::new(), &[], PACKED_MAX, width)
    }

    /// Children a node holds: 8 or 4 (0 for an empty scene).
    pub fn node_width(&self) -> usize {
        self.bvh.as_ref().map_or(0, Tree::width)
    }

    /// [`Accel::build_with_instances`], the leaves packed only below `packed_max` primitives (a
    /// parameter so that a test can take the unpacked layout on a small scene).
    fn build_packing(
        shapes: &[Shape],
        meshes: Vec<Accel>,
        instances: &[Instance],
        packed_max: usize,
        width: Width,
    ) -> Accel {
        let mut placed = Vec::with_capacity(instances.len());
        // The instances that can be hit: (instance, its world bounds).
        let mut inst_bounds = Vec::new();
        for (k, inst) in instances.iter().enumerate() {
            placed.push(Placed { mesh: inst.mesh, to_object: inst.to_world.inverse() });
            // An instance of an empty or unknown mesh keeps its index and is never hit.
            if let Some(b) = meshes.get(inst.mesh as usize).and_then(Accel::bounds) {
                inst_bounds.push((k as u32, transformed_bounds(b, &inst.to_world)));
            }
        }
        // The caller's index of each item, with its bounds: the shapes, then the instances. A
        // primitive whose bounds are not finite (only a program can make one: the readers refuse
        // NaN and infinite numbers) is left out, never hit: NaN bounds would corrupt the build for
        // every other primitive (measured: a NaN sphere hid a valid one).
        let finite = |b: &(Vec3A, Vec3A)| b.0.is_finite() && b.1.is_finite();
        let mut callers: Vec<u32> = Vec::with_capacity(shapes.len() + inst_bounds.len());
        let mut bounds: Vec<(Vec3A, Vec3A)> = Vec::with_capacity(shapes.len() + inst_bounds.len());
        // The per-primitive passes run in parallel (order kept): for a 1M-triangle mesh they took
        // 0.08 s on one thread, beside 0.4 s of BVH build.
        let shape_bounds: Vec<(Vec3A, Vec3A)> = map_all(shapes, Shape::bounds);
        // A long thin cone is cut along its axis into pieces, each its own item with its own
        // tighter box (`Cone::piece_count`). `cuts[j]` is item `j`'s piece and piece count,
        // kept only once some cone is cut (empty: every item whole).
        let mut cuts: Vec<(u8, u8)> = Vec::new();
        for (i, b) in shape_bounds.into_iter().enumerate() {
            if !finite(&b) {
                continue;
            }
            let cone = match shapes[i] {
                Shape::Cone(c) => Some((c, c.piece_count())).filter(|&(_, k)| k > 1),
                _ => None,
            };
            if let Some((c, k)) = cone {
                cuts.resize(callers.len(), (0, 1));
                for p in 0..k {
                    callers.push(i as u32);
                    bounds.push(c.piece(p, k).bounds());
                    cuts.push((p, k));
                }
            } else {
                callers.push(i as u32);
                bounds.push(b);
            }
        }
        for &(k, b) in &inst_bounds {
            if finite(&b) {
                callers.push((shapes.len() + k as usize) as u32);
                bounds.push(b);
            }
        }
        if !cuts.is_empty() {
            cuts.resize(callers.len(), (0, 1));
        }
        if bounds.is_empty() {
            return Accel { meshes, placed, ..Default::default() };
        }
        let magnitude =
            bounds.iter().map(|(lo, hi)| lo.abs().max(hi.abs()).max_element()).fold(0.0f32, f32::max);
        let bounded: Vec<BoundedShape> = map_all(&bounds, |&b| BoundedShape::new(b, magnitude));
        drop(bounds);
        // `fast_build` rather than `medium_build`: measured on this machine (1 thread, median of
        // 3), the SPD renders took the same time with either (tetra 0.046 vs 0.048 s, balls 0.389
        // vs 0.397 s, gears 0.757 vs 0.754 s, teapot 0.188 vs 0.186 s), as did 1024² primary rays
        // on the bunny and a 1M-triangle grid, while a 1M-triangle build took 0.57 s instead of
        // 0.73 s.
        let bvh = obvhs::bvh2::builder::build_bvh2(
            &bounded,
            BvhBuildParams::fast_build(),
            &mut Duration::default(),
        );
        drop(bounded);
        let ids: Vec<u32> = map_all(&bvh.primitive_indices, |&i| callers[i as usize]);
        let cuts: Vec<(u8, u8)> =
            if cuts.is_empty() { cuts } else { map_all(&bvh.primitive_indices, |&i| cuts[i as usize]) };
        // The shape at BVH position `j`: the caller's, or its piece.
        let shape_of = |j: usize| {
            let shape = shapes[ids[j] as usize];
            match (shape, cuts.get(j)) {
                (Shape::Cone(c), Some(&(p, k))) if k > 1 => Shape::Cone(c.piece(p, k)),
                _ => shape,
            }
        };
        let binary: Vec<BinaryNode> = bvh
            .nodes
            .iter()
            .map(|n| BinaryNode {
                min: n.aabb.min,
                max: n.aabb.max,
                first: n.first_index,
                count: n.prim_count,
            })
            .collect();
        drop(bvh);
        let (bvh, ranges) = Tree::from_binary(&binary, width);
        drop(binary);
        let mut out = Accel { bvh: Some(bvh), meshes, placed, ..Default::default() };
        let n = shapes.len() as u32;
        // Each leaf's slots unpacked, in BVH order: over instances, and for a scene too large
        // for the packs' slot numbers (2^30 lanes of each kind; a leaf's last pack may be mostly
        // empty, so up to 2^28 primitives are packed).
        let unpacked = |leaves: &mut Vec<Leaf>| {
            *leaves = ranges
                .iter()
                .map(|&(first, count)| Leaf {
                    packs: 0,
                    tris: 0,
                    spheres: 0,
                    n_spheres: 0,
                    others: first,
                    n_others: count,
                })
                .collect();
        };
        if out.placed.is_empty() && ids.len() < packed_max {
            out.fill_packed(&shape_of, &ids, &ranges);
        } else if out.placed.is_empty() {
            out.others = map_indices(ids.len(), shape_of);
            out.other_ids = ids;
            unpacked(&mut out.leaves);
        } else {
            let item =
                |j: usize| if ids[j] < n { Item::Shape(shape_of(j)) } else { Item::Instance(ids[j] - n) };
            out.items = map_indices(ids.len(), item);
            out.other_ids = ids;
            unpacked(&mut out.leaves);
        }
        out
    }

    /// Lays out the leaves' shapes (`ids` in BVH order, `ranges` each leaf's part of it): a
    /// leaf's triangles four to a pack, in their BVH order, then its other shapes. Runs of leaves
    /// are laid out in parallel for a large mesh and joined in order.
    fn fill_packed(
        &mut self,
        shape_of: &(impl Fn(usize) -> Shape + Sync),
        ids: &[u32],
        ranges: &[(u32, u32)],
    ) {
        #[derive(Default)]
        struct Part {
            leaves: Vec<Leaf>,
            packs: Vec<Tri4>,
            pack_ids: Vec<u32>,
            sphere_packs: Vec<Sphere4>,
            sphere_ids: Vec<u32>,
            others: Vec<Shape>,
            other_ids: Vec<u32>,
            cone_packs: Vec<Cone4>,
        }
        let lay_out = |run: &[(u32, u32)]| {
            let mut part = Part::default();
            // This leaf's triangles and spheres with their caller ids, reused from leaf to leaf.
            let (mut tris, mut spheres, mut cones) = (Vec::new(), Vec::new(), Vec::new());
            for &(first, count) in run {
                tris.clear();
                spheres.clear();
                cones.clear();
                let mut leaf = Leaf {
                    packs: part.packs.len() as u32,
                    tris: 0,
                    spheres: part.sphere_packs.len() as u32,
                    n_spheres: 0,
                    others: part.others.len() as u32,
                    n_others: 0,
                };
                let span = first as usize..(first + count) as usize;
                for (j, &c) in span.clone().zip(&ids[span]) {
                    match shape_of(j) {
                        Shape::Triangle(t) => tris.push((c, t)),
                        Shape::Sphere(sp) => spheres.push((c, sp)),
                        Shape::Cone(cone) => cones.push((c, cone)),
                    }
                }
                (leaf.tris, leaf.n_spheres, leaf.n_others) =
                    (tris.len() as u32, spheres.len() as u32, cones.len() as u32);
                push_packs(&tris, &mut part.packs, &mut part.pack_ids, Tri4::new);
                push_packs(&spheres, &mut part.sphere_packs, &mut part.sphere_ids, Sphere4::new);
                // The cones four to a pack, and each lane's cone (the first one in an unused lane,
                // its id `u32::MAX`, as in a pack), so that `others` stays in step with the packs.
                push_packs(&cones, &mut part.cone_packs, &mut part.other_ids, Cone4::new);
                for chunk in cones.chunks(4) {
                    let lane = |k: usize| Shape::Cone(chunk.get(k).unwrap_or(&chunk[0]).1);
                    part.others.extend((0..4).map(lane));
                }
                part.leaves.push(leaf);
            }
            part
        };
        // Runs of 4,096 leaves (about 19,000 primitives); in parallel from PAR_MIN primitives.
        let runs: Vec<&[(u32, u32)]> = ranges.chunks(4096).collect();
        let parts: Vec<Part> = if ids.len() < PAR_MIN {
            runs.iter().map(|r| lay_out(r)).collect()
        } else {
            runs.par_iter().map(|r| lay_out(r)).collect()
        };
        let total = |f: fn(&Part) -> usize| parts.iter().map(f).sum::<usize>();
        self.leaves.reserve_exact(ranges.len());
        self.packs.reserve_exact(total(|p| p.packs.len()));
        self.pack_ids.reserve_exact(total(|p| p.pack_ids.len()));
        self.sphere_packs.reserve_exact(total(|p| p.sphere_packs.len()));
        self.sphere_ids.reserve_exact(total(|p| p.sphere_ids.len()));
        self.others.reserve_exact(total(|p| p.others.len()));
        self.other_ids.reserve_exact(total(|p| p.other_ids.len()));
        self.cone_packs.reserve_exact(total(|p| p.cone_packs.len()));
        self.packed = true;
        for part in parts {
            let (packs, spheres, others) =
                (self.packs.len() as u32, self.sphere_packs.len() as u32, self.others.len() as u32);
            self.leaves.extend(part.leaves.iter().map(|l| Leaf {
                packs: l.packs + packs,
                spheres: l.spheres + spheres,
                others: l.others + others,
                ..*l
            }));
            self.cone_packs.extend_from_slice(&part.cone_packs);
            self.packs.extend_from_slice(&part.packs);
            self.pack_ids.extend_from_slice(&part.pack_ids);
            self.sphere_packs.extend_from_slice(&part.sphere_packs);
            self.sphere_ids.extend_from_slice(&part.sphere_ids);
            self.others.extend_from_slice(&part.others);
            self.other_ids.extend_from_slice(&part.other_ids);
        }
    }

    /// The bounds of everything in the BVH.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        self.bvh.as_ref().map(Tree::bounds)
    }

    /// Number of BVH nodes (for statistics).
    pub fn node_count(&self) -> usize {
        self.bvh.as_ref().map_or(0, Tree::node_count)
    }

    /// The shape at `slot` (`None` for an instance or no slot of this BVH). The scene keeps no
    /// copy of its shapes: this BVH's, in its order, are the only ones; a triangle is rebuilt from
    /// its pack, exactly as it was given.
    #[inline]
    fn shape_in(&self, slot: u32) -> Option<Shape> {
        if slot & (OTHER | SPHERE) == SPHERE {
            let s = (slot & !SPHERE) as usize;
            let pack = self.sphere_packs.get(s / 4)?;
            (self.sphere_ids.get(s) != Some(&u32::MAX)).then(|| Shape::Sphere(pack.sphere(s % 4)))
        } else if slot & OTHER == 0 {
            let lane = slot as usize % 4;
            let pack = self.packs.get(slot as usize / 4)?;
            (self.pack_ids.get(slot as usize) != Some(&u32::MAX))
                .then(|| Shape::Triangle(pack.triangle(lane)))
        } else {
            let k = (slot & !OTHER) as usize;
            if self.placed.is_empty() {
                // An unused lane of a cone pack holds a copy (its id `u32::MAX`): no shape.
                (self.other_ids.get(k) != Some(&u32::MAX)).then(|| self.others.get(k).copied()).flatten()
            } else {
                match self.items.get(k) {
                    Some(Item::Shape(s)) => Some(*s),
                    _ => None,
                }
            }
        }
    }

    /// Shows `f` each cone of the packed leaf `l` (its index in `others`, the cone) whose bound
    /// the ray passes within (`Cone4::may_meet`), in their order, until it answers true; returns
    /// whether it did. The cone's own solve is `f`'s.
    #[inline(always)]
    fn cones_met(&self, l: &Leaf, ray: &Ray, mut f: impl FnMut(u32, &Cone) -> bool) -> bool {
        let first = l.others / 4;
        for p in first..first + l.n_others.div_ceil(4) {
            let mut todo = self.cone_packs[p as usize].may_meet(ray, lane_mask(p, first, l.n_others));
            while todo != 0 {
                let k = 4 * p + todo.trailing_zeros();
                todo &= todo - 1;
                if let Some(Shape::Cone(cone)) = self.others.get(k as usize) {
                    if f(k, cone) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// The shape a hit of this BVH is on (`None` for an instance, or a hit not from this BVH).
    #[inline]
    pub fn shape_at(&self, hit: &Hit) -> Option<Shape> {
        self.shape_in(hit.slot)
    }

    /// Every shape in the BVH with the caller's index of it, in BVH order: each slot of each kind
    /// (triangle lanes, sphere lanes, the others or items) through `shape_in`, which skips unused
    /// lanes and instances.
    fn shapes_with_ids(&self) -> impl Iterator<Item = (u32, Shape)> + '_ {
        [(&self.pack_ids, 0), (&self.sphere_ids, SPHERE), (&self.other_ids, OTHER)].into_iter().flat_map(
            move |(ids, kind)| {
                ids.iter().enumerate().filter_map(move |(k, &id)| match self.shape_in(kind | k as u32)? {
                    // A cone cut into pieces is the caller's one shape: its first piece stands
                    // for it, whole.
                    Shape::Cone(c) if c.piece > 0 => None,
                    Shape::Cone(c) => Some((id, Shape::Cone(c.whole()))),
                    s => Some((id, s)),
                })
            },
        )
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
        use std::mem::size_of;
        let bvh = self.bvh.as_ref().map_or(0, Tree::memory_bytes);
        bvh + self.leaves.capacity() * size_of::<Leaf>()
            + self.packs.capacity() * size_of::<Tri4>()
            + self.sphere_packs.capacity() * size_of::<Sphere4>()
            + self.others.capacity() * size_of::<Shape>()
            + self.cone_packs.capacity() * size_of::<Cone4>()
            + self.items.capacity() * size_of::<Item>()
            + (self.pack_ids.capacity() + self.sphere_ids.capacity() + self.other_ids.capacity())
                * size_of::<u32>()
            + self.placed.capacity() * size_of::<Placed>()
            + self.meshes.iter().map(Accel::memory_bytes).sum::<usize>()
    }

    /// The ray for traversal, with its own reciprocal direction: obvhs's `safe_inverse` turns a
    /// component below f32::EPSILON (an axis-aligned ray's exact 0 among them) into ±1/EPSILON,
    /// which shrinks the slab interval of a box the ray runs inside of to
    /// `(bound - origin)·8.4e6`, so that an axis-aligned ray starting a micrometre inside a box's
    /// face would give up on it after a few units. A reciprocal clamped at ±1e30 keeps the slabs
    /// exact and never makes `0·inf = NaN`.
    #[inline(always)]
    fn traversal_ray(ray: &Ray) -> TraversalRay {
        // The reciprocals in one vector division (each lane exactly the scalar `1.0 / d`), kept
        // within ±1e30, and ±1e30 (the sign of d, zeros included) where |d| < 1e-30. Lane-wise
        // it is `if d.abs() < 1e-30 { 1e30.copysign(d) } else { q.clamp(-1e30, 1e30) }`; `min`
        // and `max` take a NaN from their argument, so that a NaN stays NaN as in `clamp`.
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

    /// A ray taken into an instance's mesh space; the same `t` along it reaches the same point.
    #[inline]
    fn to_object(ray: &Ray, m: &Affine3A, tmax: f32) -> Ray {
        Ray {
            origin: m.transform_point3a(ray.origin),
            dir: m.transform_vector3a(ray.dir),
            tmin: ray.tmin,
            tmax,
        }
    }

    /// The nearest primitive along the ray within `(tmin, tmax)`.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        // Two instantiations of one traversal: over shapes alone when there is no instance (the
        // common case, kept free of the instance branch: with it, renders without instances
        // measured 4-5% slower), and over shapes and instances otherwise.
        let w = WatertightRay::new(ray.dir);
        if self.placed.is_empty() {
            by_axis_order!(w, closest_shape_in_order, self, ray, &w)
        } else {
            self.closest_with(ray, &w, |local, w, id| match &self.items[id] {
                Item::Shape(s) => s.intersect(local, w).map(|h| (h, NO_SUB)),
                Item::Instance(k) => {
                    let p = &self.placed[*k as usize];
                    let inner = Self::to_object(ray, &p.to_object, local.tmax);
                    self.meshes[p.mesh as usize]
                        .closest_hit(&inner)
                        .map(|h| (ShapeHit { t: h.t, b1: h.b1, b2: h.b2 }, h.prim))
                }
            })
        }
    }

    /// [`Accel::closest_hit`] of each of up to [`PACKET`] rays (ray `r` where bit `r` of `active`
    /// is set; the others get `None`), traced together where they can be
    /// ([`Accel::closest_packet`]), else one at a time. Each answer is the one `closest_hit`
    /// gives the ray alone.
    pub fn closest_hits(&self, rays: &[Ray; PACKET], active: u32) -> [Option<Hit>; PACKET] {
        let mut out = [None; PACKET];
        self.closest_hits_into(rays, active, &mut out);
        out
    }

    /// [`Accel::closest_hits`] written into `out`: the render's way, which keeps the eight
    /// answers where they are used rather than moving them out through return values
    /// (measured: three `memcpy` calls a packet, 2.6% of tetra's instructions).
    #[inline]
    pub fn closest_hits_into(&self, rays: &[Ray; PACKET], active: u32, out: &mut [Option<Hit>; PACKET]) {
        // A lone ray is faster alone: the packet's set-up is for eight.
        if active.count_ones() > 1 && self.closest_packet_into(rays, active, out) {
            return;
        }
        for (r, o) in out.iter_mut().enumerate() {
            *o = if active & (1 << r) != 0 { self.closest_hit(&rays[r]) } else { None };
        }
    }

    /// The rays of [`Accel::closest_hits`] traced as one packet: rays from neighbouring pixels
    /// enter mostly the same nodes, and a packet fetches and orders each node once for all of
    /// them. `None` where they cannot go together: rays whose directions differ in sign or in
    /// the axis order of Woop's shear, an instanced scene, a tree that is not 8-wide.
    pub fn closest_packet(&self, rays: &[Ray; PACKET], active: u32) -> Option<[Option<Hit>; PACKET]> {
        let mut out = [None; PACKET];
        self.closest_packet_into(rays, active, &mut out).then_some(out)
    }

    /// [`Accel::closest_packet`] written into `out`; false (and `out` as it was) where the rays
    /// cannot go together.
    fn closest_packet_into(
        &self,
        rays: &[Ray; PACKET],
        active: u32,
        out: &mut [Option<Hit>; PACKET],
    ) -> bool {
        if !self.placed.is_empty() || active == 0 {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        {
            let tr = rays.map(|r| Self::traversal_ray(&r));
            // A packet that misses the whole scene (the sky, the margins) is answered before the
            // rest of its set-up and its walk: nothing is found, as the walk would find nothing.
            if let Some(bvh) = &self.bvh {
                if (0..PACKET).all(|r| active & (1 << r) == 0 || bvh.misses_all(&tr[r])) {
                    *out = [None; PACKET];
                    return true;
                }
            }
            let ws = rays.map(|r| WatertightRay::new(r.dir));
            // The planes each ray meets first follow its reciprocals' signs (`Planes::new`).
            let key = |r: usize| (tr[r].inv_dir.cmplt(Vec3A::ZERO).bitmask(), ws[r].kx, ws[r].ky);
            let first = active.trailing_zeros() as usize;
            if (0..PACKET).any(|r| active & (1 << r) != 0 && key(r) != key(first)) {
                return false;
            }
            let w = ws[first];
            by_axis_order!(w, closest_packet_in_order, self, rays, &tr, &ws, active, out)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (rays, out);
            false
        }
    }

    /// Over shapes and instances (`items`): `intersect(ray, w, k)` tests item `k`.
    #[inline(always)]
    fn closest_with(
        &self,
        ray: &Ray,
        w: &WatertightRay,
        intersect: impl Fn(&Ray, &WatertightRay, usize) -> Option<(ShapeHit, u32)>,
    ) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let mut best = None;
        bvh.closest(&Self::traversal_ray(ray), |leaf, tmax| {
            let l = self.leaves[leaf as usize];
            for k in l.others..l.others + l.n_others {
                let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: *tmax };
                if let Some((h, sub)) = intersect(&local, w, k as usize) {
                    let (slot, prim) = (OTHER | k, self.other_ids[k as usize]);
                    take_nearest(&mut best, tmax, Hit { prim, sub, t: h.t, b1: h.b1, b2: h.b2, slot });
                }
            }
        });
        best
    }

    /// True when anything lies along the ray within `(tmin, tmax)`. Stops at the first blocker.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_by(ray, |_, _| Visit::Stop)
    }

    /// Shows `visit` every primitive along the ray within `(tmin, tmax)`, each once, in no particular
    /// order, until it answers `Stop`; returns true if it did. It is given the primitive's index
    /// and, inside an instance, the triangle's index in its mesh (`NO_SUB` otherwise). For
    /// transparent shadows: the visitor multiplies up the transmission and stops at an opaque blocker.
    pub fn occluded_by(&self, ray: &Ray, mut visit: impl FnMut(u32, u32) -> Visit) -> bool {
        self.occluded_by_at(ray, |prim, sub, _| visit(prim, sub))
    }

    /// As [`Accel::occluded_by`], the visitor also given where the blocker sits in the BVH, which
    /// [`Accel::blocks`] can test again alone ([`Occluder::NONE`] inside an instance).
    pub fn occluded_by_at(&self, ray: &Ray, mut visit: impl FnMut(u32, u32, Occluder) -> Visit) -> bool {
        if self.placed.is_empty() {
            self.occluded_shapes(ray, &mut visit)
        } else {
            self.occluded_items(ray, &mut |prim, sub| visit(prim, sub, Occluder::NONE))
        }
    }

    /// Whether the one shape `occ` lies along the ray within `(tmin, tmax)`: the test of a shadow
    /// ray against the blocker that stopped the last one, before any traversal.
    #[inline]
    pub fn blocks(&self, occ: Occluder, ray: &Ray) -> bool {
        // Over instances nothing is cached (`Occluder::NONE`, no shape): false.
        self.shape_in(occ.0).is_some_and(|s| s.intersect(ray, &WatertightRay::new(ray.dir)).is_some())
    }

    /// Over shapes alone: generic in the visitor, so that a plain occlusion test stays inlined.
    #[inline(always)]
    fn occluded_shapes(&self, ray: &Ray, visit: &mut impl FnMut(u32, u32, Occluder) -> Visit) -> bool {
        let w = WatertightRay::new(ray.dir);
        by_axis_order!(w, occluded_shape_in_order, self, ray, &w, visit)
    }

    /// Over shapes and instances; each instance asks its mesh (which holds shapes alone).
    fn occluded_items(&self, ray: &Ray, visit: &mut dyn FnMut(u32, u32) -> Visit) -> bool {
        let Some(bvh) = self.bvh.as_ref() else { return false };
        let w = WatertightRay::new(ray.dir);
        bvh.any(&Self::traversal_ray(ray), |leaf| {
            let l = self.leaves[leaf as usize];
            (l.others..l.others + l.n_others).any(|slot| match &self.items[slot as usize] {
                Item::Shape(s) => {
                    s.intersect(ray, &w).is_some()
                        && visit(self.other_ids[slot as usize], NO_SUB) == Visit::Stop
                }
                Item::Instance(k) => {
                    let top = self.other_ids[slot as usize];
                    let p = &self.placed[*k as usize];
                    let inner = Self::to_object(ray, &p.to_object, ray.tmax);
                    self.meshes[p.mesh as usize].occluded_by(&inner, |sub, _| visit(top, sub))
                }
            })
        })
    }
}

/// Packs of four made from `items` (caller id, shape) in order, the last one partly used: each
/// pack onto `packs` and its four lanes' ids onto `ids` (`u32::MAX` for an unused lane).
fn push_packs<T: Copy, P>(items: &[(u32, T)], packs: &mut Vec<P>, ids: &mut Vec<u32>, pack: fn(&[T]) -> P) {
    for chunk in items.chunks(4) {
        let mut shapes = [chunk[0].1; 4];
        let mut lane_ids = [u32::MAX; 4];
        for (lane, &(id, shape)) in chunk.iter().enumerate() {
            (shapes[lane], lane_ids[lane]) = (shape, id);
        }
        packs.push(pack(&shapes[..chunk.len()]));
        ids.extend_from_slice(&lane_ids);
    }
}

/// The lanes of a leaf's pack `p` that hold triangles, of `tris` from its first pack `first`.
#[inline(always)]
fn lane_mask(p: u32, first: u32, tris: u32) -> u32 {
    let left = tris - 4 * (p - first);
    if left >= 4 {
        0b1111
    } else {
        (1 << left) - 1
    }
}

/// Takes `hit` as the nearest so far if it is nearer than `best`, or as near with a lower caller
/// index (`prim`): an exact tie (two primitives meeting at the same `t`, as a sphere and a
/// cylinder at a joint, or fans through one vertex) goes to the lowest index, as brute force in
/// caller order gives, whatever order the tree visits them in, so that the 8-wide and the 4-wide
/// tree give the same image. The interval's end becomes the float just above `hit.t`: a
/// primitive found later at exactly `hit.t` still passes the tests and is compared; anything
/// farther does not.
#[inline(always)]
fn take_nearest(best: &mut Option<Hit>, tmax: &mut f32, hit: Hit) {
    // Every hit found lies within the interval, so `hit.t <= best.t` here.
    if best.is_none_or(|b| hit.t < b.t || hit.prim < b.prim) {
        *best = Some(hit);
        *tmax = hit.t.next_up();
    }
}

/// A hit of the shape at `slot` (caller index `prim`) of this BVH, outside any instance.
#[inline(always)]
fn shape_hit(h: ShapeHit, slot: u32, prim: u32) -> Hit {
    Hit { prim, sub: NO_SUB, t: h.t, b1: h.b1, b2: h.b2, slot }
}

/// Rays [`Accel::closest_hits`] takes at once (a bit each in the traversal's masks; eight fit
/// one AVX register of `u32` masks per node).
pub const PACKET: usize = 8;

/// [`Accel::closest_hit`] over shapes alone, for one axis order of Woop's shear: the order is
/// picked once per ray, around the whole traversal, so that the triangle tests inline into the
/// leaf loop. A leaf's packs are tested four triangles (then four spheres) at once with the interval as it stands;
/// the lanes that hit are then taken in lane order, each checked again against the interval as
/// the nearer ones shrink it, so the nearest hit is the one testing the triangles one by one
/// finds, and at an exact tie the lowest caller index ([`take_nearest`]).
fn closest_shape_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    ray: &Ray,
    w: &WatertightRay,
) -> Option<Hit> {
    let bvh = accel.bvh.as_ref()?;
    let mut best: Option<Hit> = None;
    bvh.closest(&Accel::traversal_ray(ray), |leaf, tmax| {
        closest_in_leaf::<KX, KY, KZ>(accel, ray, w, leaf, tmax, &mut best)
    });
    best
}

/// `closest_shape_in_order` for a packet of rays that share their axis order and their
/// directions' signs, through `Bvh8::closest_packet`: each ray's leaves tested as it alone tests
/// them, the answers in `out`. False (and `out` as it was) where the tree is not 8-wide.
#[cfg(target_arch = "x86_64")]
fn closest_packet_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    rays: &[Ray; PACKET],
    tr: &[TraversalRay; PACKET],
    ws: &[WatertightRay; PACKET],
    active: u32,
    out: &mut [Option<Hit>; PACKET],
) -> bool {
    let Some(Tree::Eight(bvh)) = accel.bvh.as_ref() else { return false };
    *out = [None; PACKET];
    bvh.closest_packet(tr, active, |r, leaf, tmax| {
        closest_in_leaf::<KX, KY, KZ>(accel, &rays[r], &ws[r], leaf, tmax, &mut out[r])
    });
    true
}

/// The leaf visitor of nearest-hit traversal: `leaf`'s shapes tested against `ray` within
/// `(tmin, *tmax)`, the nearest kept in `best` (and `*tmax` narrowed to it).
#[inline(always)]
fn closest_in_leaf<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    ray: &Ray,
    w: &WatertightRay,
    leaf: u32,
    tmax: &mut f32,
    best: &mut Option<Hit>,
) {
    let l = accel.leaves[leaf as usize];
    for p in l.packs..l.packs + l.tris.div_ceil(4) {
        let pack = &accel.packs[p as usize];
        let entry = *tmax;
        let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: entry };
        let lanes = pack.intersect::<KX, KY, KZ>(&local, w, lane_mask(p, l.packs, l.tris));
        let mut todo = lanes.hits | lanes.edge;
        while todo != 0 {
            let k = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            let h = if lanes.edge & (1 << k) != 0 {
                let now = Ray { tmax: *tmax, ..local };
                pack.intersect_lane::<KX, KY, KZ>(k, &now, w)
            } else if *tmax == entry {
                Some(lanes.hit(k))
            } else {
                lanes.accept(k, ray.tmin, *tmax)
            };
            if let Some(h) = h {
                let slot = 4 * p + k as u32;
                take_nearest(best, tmax, shape_hit(h, slot, accel.pack_ids[slot as usize]));
            }
        }
    }
    for p in l.spheres..l.spheres + l.n_spheres.div_ceil(4) {
        let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: *tmax };
        let lanes = accel.sphere_packs[p as usize].intersect(&local, lane_mask(p, l.spheres, l.n_spheres));
        let mut todo = lanes.hits;
        while todo != 0 {
            let k = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            if let Some(h) = lanes.accept(k, ray.tmin, *tmax) {
                let slot = 4 * p + k as u32;
                let prim = accel.sphere_ids[slot as usize];
                take_nearest(best, tmax, shape_hit(h, SPHERE | slot, prim));
            }
        }
    }
    if l.n_others == 0 {
        return;
    }
    if accel.packed {
        accel.cones_met(&l, ray, |k, cone| {
            let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: *tmax };
            if let Some(h) = cone.solve(&local) {
                take_nearest(best, tmax, shape_hit(h, OTHER | k, accel.other_ids[k as usize]));
            }
            false
        });
        return;
    }
    for k in l.others..l.others + l.n_others {
        let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: *tmax };
        if let Some(h) = intersect_in_order::<KX, KY, KZ>(&accel.others[k as usize], &local, w) {
            take_nearest(best, tmax, shape_hit(h, OTHER | k, accel.other_ids[k as usize]));
        }
    }
}

/// [`Accel::occluded_by_at`] over shapes alone, for one axis order (as `closest_shape_in_order`):
/// a pack's blockers are shown in lane order.
#[inline(always)]
fn occluded_shape_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    ray: &Ray,
    w: &WatertightRay,
    visit: &mut impl FnMut(u32, u32, Occluder) -> Visit,
) -> bool {
    let Some(bvh) = accel.bvh.as_ref() else { return false };
    bvh.any(&Accel::traversal_ray(ray), |leaf| {
        let l = accel.leaves[leaf as usize];
        for p in l.packs..l.packs + l.tris.div_ceil(4) {
            let pack = &accel.packs[p as usize];
            let lanes = pack.intersect::<KX, KY, KZ>(ray, w, lane_mask(p, l.packs, l.tris));
            let mut todo = lanes.hits | lanes.edge;
            while todo != 0 {
                let k = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let hit =
                    lanes.edge & (1 << k) == 0 || pack.intersect_lane::<KX, KY, KZ>(k, ray, w).is_some();
                let slot = 4 * p + k as u32;
                if hit && visit(accel.pack_ids[slot as usize], NO_SUB, Occluder(slot)) == Visit::Stop {
                    return true;
                }
            }
        }
        for p in l.spheres..l.spheres + l.n_spheres.div_ceil(4) {
            let mut todo =
                accel.sphere_packs[p as usize].intersect(ray, lane_mask(p, l.spheres, l.n_spheres)).hits;
            while todo != 0 {
                let k = todo.trailing_zeros();
                todo &= todo - 1;
                let slot = 4 * p + k;
                if visit(accel.sphere_ids[slot as usize], NO_SUB, Occluder(SPHERE | slot)) == Visit::Stop {
                    return true;
                }
            }
        }
        if l.n_others == 0 {
            return false;
        }
        if accel.packed {
            return accel.cones_met(&l, ray, |k, cone| {
                cone.solve(ray).is_some()
                    && visit(accel.other_ids[k as usize], NO_SUB, Occluder(OTHER | k)) == Visit::Stop
            });
        }
        (l.others..l.others + l.n_others).any(|k| {
            intersect_in_order::<KX, KY, KZ>(&accel.others[k as usize], ray, w).is_some()
                && visit(accel.other_ids[k as usize], NO_SUB, Occluder(OTHER | k)) == Visit::Stop
        })
    })
}

/// The brute-force twin of `Accel::closest_hit`, for tests: every shape, in order.
pub fn brute_force_closest(shapes: &[Shape], ray: &Ray) -> Option<Hit> {
    let w = WatertightRay::new(ray.dir);
    let mut r = *ray;
    let mut best = None;
    for (i, s) in shapes.iter().enumerate() {
        if let Some(h) = s.intersect(&r, &w) {
            r.tmax = h.t;
            best = Some(Hit { prim: i as u32, sub: NO_SUB, t: h.t, b1: h.b1, b2: h.b2, slot: u32::MAX });
        }
    }
    best
}

/// Scene bounds (for statistics and checks); `None` when empty.
pub fn bounds(shapes: &[Shape]) -> Option<(Vec3A, Vec3A)> {
    shapes.iter().map(Shape::bounds).reduce(|(a0, a1), (b0, b1)| (a0.min(b0), a1.max(b1)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cone, Sphere, Triangle};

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
            assert_eq!(bits(Accel::traversal_ray(&ray).inv_dir), bits(want), "{dir}");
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
        let unpacked = Accel::build_packing(&shapes, Vec::new(), &[], 0, Width::Widest);
        assert!(unpacked.packs.is_empty() && unpacked.sphere_packs.is_empty());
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
}
