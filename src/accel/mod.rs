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

mod build;
mod bvh;
mod hit;
mod instanced;
mod leaf;
mod packs;
mod shapes;

pub use bvh::{Width, PACKET};
pub use hit::{Hit, Occluder, Visit, NO_SUB};

use build::binary_bvh;
use bvh::Tree;
use instanced::{InstancedBvh, Item, Placed};
use leaf::Span;
use rayon::prelude::*;
use shapes::{map_indices, ShapeBvh, PACKED_MAX, PAR_MIN};

use crate::geometry::{box_corners, Ray, Shape, WatertightRay};
use glam::{Affine3A, Vec3A};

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

/// Which piece of its cone a BVH item is: `piece` of `pieces` (0 of 1 for a whole cone).
#[derive(Clone, Copy, Debug)]
struct Cut {
    piece: u8,
    pieces: u8,
}

const WHOLE: Cut = Cut { piece: 0, pieces: 1 };

/// The items a BVH is built over, in the caller's order: each one's caller index and bounds, and
/// which piece of a cut cone it is (`cuts` empty while no cone is cut). `direct` when item `i` is
/// shape `i` (every shape has finite bounds, no cone is cut, no instance is placed): then
/// `callers` and `bounds` stay empty and the build reads each shape's bounds itself, which spares
/// a large mesh's build 36 bytes a triangle and a pass.
#[derive(Default)]
struct Items {
    direct: bool,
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
        let plain = |s: &Shape| {
            let (lo, hi) = s.bounds();
            lo.is_finite() && hi.is_finite() && !matches!(s, Shape::Cone(c) if c.piece_count() > 1)
        };
        let direct = instances.is_empty()
            && !shapes.is_empty()
            && if shapes.len() < PAR_MIN { shapes.iter().all(plain) } else { shapes.par_iter().all(plain) };
        if direct {
            return Items { direct, ..Items::default() };
        }
        let finite = |b: &(Vec3A, Vec3A)| b.0.is_finite() && b.1.is_finite();
        let mut items = Items {
            direct: false,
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

    fn is_empty(&self) -> bool {
        !self.direct && self.bounds.is_empty()
    }
}

/// How a build lays out its tree: the defaults, or what a test needs on a small scene.
#[derive(Clone, Copy, Debug)]
struct Plan {
    /// Leaves are packed below this many primitives ([`PACKED_MAX`]).
    packed_max: usize,
    width: Width,
    /// Neighbours are clustered for PLOC from this many items ([`build::CLUSTER_MIN`]).
    cluster_min: usize,
}

impl Plan {
    const DEFAULT: Plan =
        Plan { packed_max: PACKED_MAX, width: Width::Widest, cluster_min: build::CLUSTER_MIN };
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
        Self::build_packing(shapes, &[], &[], Plan::DEFAULT)
    }

    /// Builds the BVH over `shapes` and `instances` of `meshes` (the triangles of each mesh, in
    /// its own space; each mesh's BVH is built once). Instance `k` has the index
    /// `shapes.len() + k`.
    pub fn build_with_instances(shapes: &[Shape], meshes: &[&[Shape]], instances: &[Instance]) -> Accel {
        Self::build_packing(shapes, meshes, instances, Plan::DEFAULT)
    }

    /// [`Accel::build`] with nodes of the given width (tests and benches compare the two).
    pub fn build_width(shapes: &[Shape], width: Width) -> Accel {
        Self::build_packing(shapes, &[], &[], Plan { width, ..Plan::DEFAULT })
    }

    /// [`Accel::build_with_instances`] as `plan` says (tests take the unpacked layout or the
    /// clustered build on a small scene).
    ///
    /// The build runs on a thread of rayon's pool: obvhs's parallel passes, called from outside
    /// it, would each hand their work over and wait (some tens of microseconds each, dozens of
    /// them a build: tetra's build took 1.7 ms more), where inside it a small pass runs inline.
    fn build_packing(shapes: &[Shape], meshes: &[&[Shape]], instances: &[Instance], plan: Plan) -> Accel {
        let build = || Self::build_in_pool(shapes, meshes, instances, plan);
        let items = shapes.len() + meshes.iter().map(|m| m.len()).sum::<usize>();
        match build::small_build_pool() {
            Some(pool) if items < PAR_MIN => pool.install(build),
            _ => rayon::scope(|_| build()),
        }
    }

    fn build_in_pool(shapes: &[Shape], meshes: &[&[Shape]], instances: &[Instance], plan: Plan) -> Accel {
        let meshes: Vec<Option<ShapeBvh>> = meshes.iter().map(|m| Self::shape_bvh(m, plan)).collect();
        let placed: Vec<Placed> =
            instances.iter().map(|i| Placed { mesh: i.mesh, to_object: i.to_world.inverse() }).collect();
        if instances.is_empty() {
            return Accel { layout: Self::shape_bvh(shapes, plan).map_or(Layout::Empty, Layout::Shapes) };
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
        if items.is_empty() {
            return Accel::default();
        }
        let order = Ordered::new(items, shapes, plan);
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
    fn shape_bvh(shapes: &[Shape], plan: Plan) -> Option<ShapeBvh> {
        let items = Items::gather(shapes, &[]);
        if items.is_empty() {
            return None;
        }
        let Ordered { tree, ranges, ids, cuts } = Ordered::new(items, shapes, plan);
        let shape_of = |j: usize, id: u32| shape_of(shapes, &cuts, j, id);
        Some(ShapeBvh::new(tree, &ranges, ids, &shape_of, plan.packed_max))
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
    fn new(items: Items, shapes: &[Shape], plan: Plan) -> Ordered {
        let Items { direct, callers, bounds, cuts } = items;
        let (binary, order) = if direct {
            binary_bvh(shapes.len(), &|i| shapes[i].bounds(), plan.cluster_min)
        } else {
            binary_bvh(bounds.len(), &|i| bounds[i], plan.cluster_min)
        };
        drop(bounds);
        let cuts = if cuts.is_empty() { cuts } else { map_indices(order.len(), |j| cuts[order[j] as usize]) };
        let ids = if direct { order } else { map_indices(order.len(), |j| callers[order[j] as usize]) };
        let (tree, ranges) = Tree::from_binary(&binary, plan.width);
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
        let unpacked = Accel::build_packing(&shapes, &[], &[], Plan { packed_max: 0, ..Plan::DEFAULT });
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

    /// Strips of triangles, two to a quad as a height field lists them (so that neighbours
    /// cluster), among scattered triangles, spheres and cones (which mostly do not).
    fn strips_and_scatter(rng: &mut crate::test_rng::Rng, quads: usize) -> Vec<Shape> {
        let mut shapes = Vec::new();
        let h = |x: f32, z: f32| 0.4 * (0.7 * x).sin() * (0.9 * z).cos();
        let row = 64;
        for q in 0..quads {
            let (x, z) = ((q % row) as f32 * 0.5 - 16.0, (q / row) as f32 * 0.5 - 16.0);
            let p = |dx: f32, dz: f32| Vec3A::new(x + dx, h(x + dx, z + dz), z + dz);
            shapes.push(Shape::Triangle(Triangle::new(p(0.0, 0.0), p(0.0, 0.5), p(0.5, 0.0))));
            shapes.push(Shape::Triangle(Triangle::new(p(0.5, 0.0), p(0.0, 0.5), p(0.5, 0.5))));
            if q % 7 == 0 {
                let c = rng.v(20.0);
                shapes.push(match q % 3 {
                    0 => Shape::Sphere(Sphere::new(c, 0.1 + rng.f())),
                    1 => Shape::Triangle(Triangle::new(c, c + rng.v(2.0), c + rng.v(2.0))),
                    _ => Cone::new(c, 0.3, c + rng.v(3.0), 0.1, false)
                        .map_or(Shape::Sphere(Sphere::new(c, 0.2)), Shape::Cone),
                });
            }
        }
        shapes
    }

    /// The nearest crossing of every shape, and whether any lies within the ray's interval: the
    /// answers no tree may change.
    fn brute_force(shapes: &[Shape], ray: &Ray) -> (Option<f32>, bool) {
        let w = WatertightRay::new(ray.dir);
        let t = shapes.iter().filter_map(|s| s.intersect(ray, &w)).map(|h| h.t).reduce(f32::min);
        (t, t.is_some())
    }

    /// A build whose neighbours are clustered before PLOC holds every shape exactly once and
    /// answers nearest-hit and occlusion queries as testing every shape does.
    #[test]
    fn clustered_builds_answer_as_every_shape_tested() {
        let mut rng = crate::test_rng::Rng(0x243f_6a88_85a3_08d3);
        let shapes = strips_and_scatter(&mut rng, 4096);
        let clustered = Accel::build_packing(&shapes, &[], &[], Plan { cluster_min: 0, ..Plan::DEFAULT });
        let plain =
            Accel::build_packing(&shapes, &[], &[], Plan { cluster_min: usize::MAX, ..Plan::DEFAULT });
        let ids: Vec<u32> = clustered.shapes().iter().map(|&(id, _)| id).collect();
        assert_eq!(ids, (0..shapes.len() as u32).collect::<Vec<_>>(), "every shape once");
        assert_eq!(clustered.shapes(), plain.shapes());
        let mut hits = 0;
        for i in 0..3000 {
            let o = rng.v(30.0) + Vec3A::new(0.0, 12.0, 0.0);
            let Some(d) = (rng.v(16.0) - o).try_normalize() else { continue };
            let mut ray = Ray::new(o, d);
            if i % 3 == 0 {
                ray.tmax = 5.0 + 30.0 * rng.f();
            }
            let (t, any) = brute_force(&shapes, &ray);
            let got = clustered.closest_hit(&ray);
            assert_eq!(got.map(|h| h.t.to_bits()), t.map(f32::to_bits), "ray {i}");
            assert_eq!(got.map(|h| h.t.to_bits()), plain.closest_hit(&ray).map(|h| h.t.to_bits()), "ray {i}");
            assert_eq!(clustered.occluded(&ray), any, "ray {i}");
            hits += got.is_some() as usize;
        }
        assert!(hits > 1000, "only {hits} hits");
    }

    /// obvhs builds in parallel (a large scene's PLOC, reinsertion and collapse): the tree, the
    /// shapes' order in it and the answers are the same on pools of one, two and three threads,
    /// clustered or not.
    #[test]
    fn builds_are_the_same_at_any_thread_count() {
        let mut rng = crate::test_rng::Rng(0x1319_8a2e_0370_7344);
        let shapes = strips_and_scatter(&mut rng, PAR_MIN / 2 + 500);
        assert!(shapes.len() >= PAR_MIN, "the parallel passes need {PAR_MIN} items");
        for cluster_min in [0, usize::MAX] {
            let plan = Plan { cluster_min, ..Plan::DEFAULT };
            let build = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| Accel::build_packing(&shapes, &[], &[], plan))
            };
            let one = build(1);
            let order: Vec<(u32, Shape)> = one.shapes_with_ids().collect();
            for threads in [2, 3] {
                let other = build(threads);
                assert_eq!(other.node_count(), one.node_count(), "{threads} threads");
                assert_eq!(other.memory_bytes(), one.memory_bytes(), "{threads} threads");
                assert!(other.shapes_with_ids().eq(order.iter().copied()), "{threads} threads: BVH order");
            }
        }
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
