//! The acceleration structure: one BVH over every primitive of the scene, spheres and triangles
//! together, behind two queries: `closest_hit` and `occluded` (with a transparent variant that
//! visits every blocker). obvhs builds it as a BVH2; `bvh4` collapses that to four children a node
//! and traverses it.
//!
//! This is the only module that imports obvhs. obvhs hands out BVH-order primitive ids; they never
//! leave this module: shapes are copied into BVH order once at build time (measured 0-15% faster than
//! indexing through `primitive_indices`, see NOTES-obvhs.md) and hits report the caller's own index.

use crate::bvh4::{BinaryNode, Bvh4, TraversalRay};
use crate::geometry::{box_corners, by_axis_order, intersect_in_order, Ray, Shape, ShapeHit, WatertightRay};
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
    if items.len() < PAR_MIN {
        items.iter().map(f).collect()
    } else {
        items.par_iter().with_min_len(PAR_MIN / 4).map(f).collect()
    }
}

const PAR_MIN: usize = 1 << 16;

/// The BVH and what it holds, in BVH order.
pub struct Accel {
    /// `None` for a scene without primitives: every ray misses. Built by obvhs as a BVH2, then
    /// collapsed to four children a node for traversal.
    bvh: Option<Bvh4>,
    /// The shapes in BVH order, when there is no instance (else empty, and `items` holds all).
    shapes: Vec<Shape>,
    items: Vec<Item>,
    /// `ids[bvh_order_index]` is the caller's index of that item.
    ids: Vec<u32>,
    /// The meshes that instances place, each with its own BVH, and the instances.
    meshes: Vec<Accel>,
    placed: Vec<Placed>,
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
    /// and its stack at 32 levels. The BVH2 is then collapsed to a BVH4 traversed four boxes at a
    /// time (`bvh4`): measured against obvhs's own BVH2 traversal, 1 thread, criterion, primary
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
        for (i, b) in shape_bounds.into_iter().enumerate() {
            if finite(&b) {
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
        if bounds.is_empty() {
            return Accel {
                bvh: None,
                shapes: Vec::new(),
                items: Vec::new(),
                ids: Vec::new(),
                meshes,
                placed,
            };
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
        let bvh = Bvh4::from_binary(&binary);
        drop(binary);
        let n = shapes.len() as u32;
        let (shapes, items) = if placed.is_empty() {
            (map_all(&ids, |&c| shapes[c as usize]), Vec::new())
        } else {
            let item = |c: u32| if c < n { Item::Shape(shapes[c as usize]) } else { Item::Instance(c - n) };
            (Vec::new(), map_all(&ids, |&c| item(c)))
        };
        Accel { bvh: Some(bvh), shapes, items, ids, meshes, placed }
    }

    /// The bounds of everything in the BVH.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        self.bvh.as_ref().map(Bvh4::bounds)
    }

    /// Number of BVH nodes (for statistics).
    pub fn node_count(&self) -> usize {
        self.bvh.as_ref().map_or(0, Bvh4::node_count)
    }

    /// The shape a hit of this BVH is on (`None` for an instance, or a hit not from this BVH).
    /// The scene keeps no copy of its shapes: this one, in BVH order, is the only one.
    #[inline]
    pub fn shape_at(&self, hit: &Hit) -> Option<&Shape> {
        let slot = hit.slot as usize;
        if self.placed.is_empty() {
            self.shapes.get(slot)
        } else {
            match self.items.get(slot) {
                Some(Item::Shape(s)) => Some(s),
                _ => None,
            }
        }
    }

    /// Every shape in the BVH, in BVH order.
    pub fn shape_iter(&self) -> impl Iterator<Item = &Shape> {
        let items = self.items.iter().filter_map(|it| if let Item::Shape(s) = it { Some(s) } else { None });
        self.shapes.iter().chain(items)
    }

    /// Every shape in the BVH with the caller's index of it, in the caller's order. Shapes left
    /// out of the BVH (non-finite bounds) are missing.
    pub fn shapes(&self) -> Vec<(u32, Shape)> {
        let mut out: Vec<(u32, Shape)> = if self.placed.is_empty() {
            self.ids.iter().copied().zip(self.shapes.iter().copied()).collect()
        } else {
            self.ids
                .iter()
                .zip(&self.items)
                .filter_map(|(&id, it)| if let Item::Shape(s) = it { Some((id, *s)) } else { None })
                .collect()
        };
        out.sort_by_key(|&(id, _)| id);
        out
    }

    /// Bytes held: nodes, index arrays, the shapes in BVH order, and the meshes instances place.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let bvh = self.bvh.as_ref().map_or(0, Bvh4::memory_bytes);
        bvh + self.shapes.capacity() * size_of::<Shape>()
            + self.items.capacity() * size_of::<Item>()
            + self.ids.capacity() * size_of::<u32>()
            + self.placed.capacity() * size_of::<Placed>()
            + self.meshes.iter().map(Accel::memory_bytes).sum::<usize>()
    }

    /// The ray for traversal, with its own reciprocal direction: obvhs's `safe_inverse` turns a
    /// component below f32::EPSILON (an axis-aligned ray's exact 0 among them) into ±1/EPSILON,
    /// which shrinks the slab interval of a box the ray runs inside of to
    /// `(bound - origin)·8.4e6`, so that an axis-aligned ray starting a micrometre inside a box's
    /// face would give up on it after a few units. A reciprocal clamped at ±1e30 keeps the slabs
    /// exact and never makes `0·inf = NaN`.
    fn traversal_ray(ray: &Ray) -> TraversalRay {
        // The reciprocals in one vector division (each lane exactly the scalar `1.0 / d`).
        let q = Vec3A::ONE / ray.dir;
        let inv = |d: f32, q: f32| if d.abs() < 1e-30 { 1e30f32.copysign(d) } else { q.clamp(-1e30, 1e30) };
        TraversalRay {
            origin: ray.origin,
            inv_dir: Vec3A::new(inv(ray.dir.x, q.x), inv(ray.dir.y, q.y), inv(ray.dir.z, q.z)),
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

    #[inline(always)]
    fn closest_with(
        &self,
        ray: &Ray,
        w: &WatertightRay,
        intersect: impl Fn(&Ray, &WatertightRay, usize) -> Option<(ShapeHit, u32)>,
    ) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let mut best: Option<(ShapeHit, u32, u32)> = None;
        bvh.closest(&Self::traversal_ray(ray), |first, count, tmax| {
            for slot in first..first + count {
                let local = Ray { origin: ray.origin, dir: ray.dir, tmin: ray.tmin, tmax: *tmax };
                // A hit lies strictly inside (tmin, tmax): each one found is nearer than the last.
                if let Some((h, sub)) = intersect(&local, w, slot as usize) {
                    *tmax = h.t;
                    best = Some((h, sub, slot));
                }
            }
        });
        let (h, sub, slot) = best?;
        Some(Hit { prim: self.ids[slot as usize], sub, t: h.t, b1: h.b1, b2: h.b2, slot })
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
        // `shapes` is empty when there are instances: then nothing is cached and this is false.
        self.shapes
            .get(occ.0 as usize)
            .is_some_and(|s| s.intersect(ray, &WatertightRay::new(ray.dir)).is_some())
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
        bvh.any(&Self::traversal_ray(ray), |first, count| {
            (first..first + count).any(|slot| match &self.items[slot as usize] {
                Item::Shape(s) => {
                    s.intersect(ray, &w).is_some() && visit(self.ids[slot as usize], NO_SUB) == Visit::Stop
                }
                Item::Instance(k) => {
                    let top = self.ids[slot as usize];
                    let p = &self.placed[*k as usize];
                    let inner = Self::to_object(ray, &p.to_object, ray.tmax);
                    self.meshes[p.mesh as usize].occluded_by(&inner, |sub, _| visit(top, sub))
                }
            })
        })
    }
}

/// [`Accel::closest_hit`] over shapes alone, for one axis order of Woop's shear: the order is
/// picked once per ray, around the whole traversal, so that the triangle test inlines into the leaf
/// loop (measured: see the commit that made it).
fn closest_shape_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    ray: &Ray,
    w: &WatertightRay,
) -> Option<Hit> {
    accel.closest_with(ray, w, |local, w, id| {
        intersect_in_order::<KX, KY, KZ>(&accel.shapes[id], local, w).map(|h| (h, NO_SUB))
    })
}

/// [`Accel::occluded_by_at`] over shapes alone, for one axis order (as `closest_shape_in_order`).
#[inline(always)]
fn occluded_shape_in_order<const KX: usize, const KY: usize, const KZ: usize>(
    accel: &Accel,
    ray: &Ray,
    w: &WatertightRay,
    visit: &mut impl FnMut(u32, u32, Occluder) -> Visit,
) -> bool {
    let Some(bvh) = accel.bvh.as_ref() else { return false };
    bvh.any(&Accel::traversal_ray(ray), |first, count| {
        (first..first + count).any(|slot| {
            let s = slot as usize;
            intersect_in_order::<KX, KY, KZ>(&accel.shapes[s], ray, w).is_some()
                && visit(accel.ids[s], NO_SUB, Occluder(slot)) == Visit::Stop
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
