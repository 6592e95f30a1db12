//! A BVH over shapes alone: the scene's own when it places no instance, and each instanced mesh's.
//! Its leaves' shapes are held in one of two layouts: packed (a leaf's triangles four to a pack,
//! then its spheres likewise, then its cones with their bounds four to a pack), or, for scenes
//! too large for the packs' slot numbers, unpacked (each shape tested alone). The shapes in these
//! layouts, in BVH order, are the only copy of the scene's geometry.

use super::bvh::{traversal_ray, TraversalRay, Tree, PACKET};
use super::hit::{shape_hit, take_nearest, Hit, Occluder, Visit, NO_SUB, OTHER, SPHERE};
use super::leaf::{lane_mask, push_packs, Leaf, Span};
use super::packs::{Cone4, Sphere4, Tri4};
use crate::geometry::{by_axis_order, Cone, Ray, Shape, WatertightRay};
use glam::Vec3A;
use rayon::prelude::*;

/// The tree and the shapes its leaves hold.
#[derive(Debug)]
pub(super) struct ShapeBvh {
    pub tree: Tree,
    store: Store,
}

#[derive(Debug)]
enum Store {
    Packed(Packed),
    /// Every leaf's shapes one by one, for a scene of [`PACKED_MAX`] primitives or more.
    Unpacked {
        leaves: Vec<Span>,
        shapes: Vec<Shape>,
        ids: Vec<u32>,
    },
}

/// Primitives up to which the leaves are packed: the packs' slot numbers have 2^30 lanes of each
/// kind, and a leaf's last pack may be mostly empty.
pub(super) const PACKED_MAX: usize = 1 << 28;

/// The packed layout. `*_ids` hold the caller's index of each pack lane (`u32::MAX` for an unused
/// one); a leaf's cones fill whole packs of four, an unused lane holding a copy of the pack's
/// first cone (its id `u32::MAX`), so that `cones` stays in step with `cone_packs`.
#[derive(Debug, Default)]
struct Packed {
    leaves: Vec<Leaf>,
    tris: Vec<Tri4>,
    tri_ids: Vec<u32>,
    spheres: Vec<Sphere4>,
    sphere_ids: Vec<u32>,
    cones: Vec<Cone>,
    cone_packs: Vec<Cone4>,
    cone_ids: Vec<u32>,
}

/// Below this many primitives a pass over them runs on the calling thread: a parallel pass
/// called from outside the pool hands its work to the pool's threads and waits, some microseconds
/// however small the pass.
pub(super) const PAR_MIN: usize = 1 << 16;

/// `f` of every index below `n`, in order: in parallel from [`PAR_MIN`] on, else on this thread.
pub(super) fn map_indices<U: Send>(n: usize, f: impl Fn(usize) -> U + Sync + Send) -> Vec<U> {
    if n < PAR_MIN {
        (0..n).map(f).collect()
    } else {
        (0..n).into_par_iter().with_min_len(PAR_MIN / 4).map(f).collect()
    }
}

impl ShapeBvh {
    /// The layout of the shapes `shape_of(j, ids[j])` at BVH positions `j` (caller indices `ids`), each
    /// leaf's part of them given by `ranges`: packed below `packed_max` primitives.
    pub fn new(
        tree: Tree,
        ranges: &[(u32, u32)],
        ids: Vec<u32>,
        shape_of: &(impl Fn(usize, u32) -> Shape + Sync),
        packed_max: usize,
    ) -> ShapeBvh {
        let store = if ids.len() < packed_max {
            Store::Packed(Packed::new(shape_of, &ids, ranges))
        } else {
            let shapes = map_indices(ids.len(), |j| shape_of(j, ids[j]));
            Store::Unpacked { leaves: Span::of_ranges(ranges), shapes, ids }
        };
        ShapeBvh { tree, store }
    }

    /// Whether the leaves are packed (tests compare the layouts).
    #[cfg(test)]
    pub fn is_packed(&self) -> bool {
        matches!(self.store, Store::Packed(_))
    }

    /// The nearest shape along the ray within `(tmin, tmax)`. The axis order of Woop's shear is
    /// picked once per ray, around the whole traversal, so that the triangle tests inline into
    /// the leaf loop.
    #[inline]
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let w = WatertightRay::new(ray.dir);
        match &self.store {
            Store::Packed(p) => by_axis_order!(w, closest_packed, &self.tree, p, ray, &w),
            Store::Unpacked { leaves, shapes, ids } => {
                let mut best = None;
                self.tree.closest(&traversal_ray(ray), |leaf, tmax| {
                    for k in leaves[leaf as usize].range() {
                        let local = Ray { tmax: *tmax, ..*ray };
                        if let Some(h) = shapes[k as usize].intersect(&local, &w) {
                            take_nearest(&mut best, tmax, shape_hit(h, OTHER | k, ids[k as usize]));
                        }
                    }
                });
                best
            }
        }
    }

    /// The rays of a packet traced together (see `Accel::closest_hits`): false, and `out` as it
    /// was, where they cannot go together (directions that differ in sign or in the axis order
    /// of the shear, a tree that is not 8-wide, an unpacked layout).
    pub fn closest_packet(&self, rays: &[Ray; PACKET], active: u32, out: &mut [Option<Hit>; PACKET]) -> bool {
        let Store::Packed(p) = &self.store else { return false };
        if active == 0 || self.tree.width() != 8 {
            return false;
        }
        let tr = rays.map(|r| traversal_ray(&r));
        // A packet that misses the whole scene (the sky, the margins) is answered before the
        // rest of its set-up and its walk: nothing is found, as the walk would find nothing.
        if (0..PACKET).all(|r| active & (1 << r) == 0 || self.tree.misses_all(&tr[r])) {
            *out = [None; PACKET];
            return true;
        }
        let ws = rays.map(|r| WatertightRay::new(r.dir));
        // The planes each ray meets first follow its reciprocals' signs (`Planes::new`).
        let key = |r: usize| (tr[r].inv_dir.cmplt(Vec3A::ZERO).bitmask(), ws[r].kx, ws[r].ky);
        let first = active.trailing_zeros() as usize;
        if (0..PACKET).any(|r| active & (1 << r) != 0 && key(r) != key(first)) {
            return false;
        }
        let w = ws[first];
        let packet = Packet { rays, tr: &tr, ws: &ws, active };
        by_axis_order!(w, closest_packet_packed, &self.tree, p, &packet, out)
    }

    /// Shows `visit` every shape along the ray within `(tmin, tmax)`, each once, until it answers
    /// `Stop`; returns whether it did. A pack's blockers are shown in lane order.
    #[inline(always)]
    pub fn occluded_by_at(&self, ray: &Ray, visit: &mut impl FnMut(u32, u32, Occluder) -> Visit) -> bool {
        let w = WatertightRay::new(ray.dir);
        match &self.store {
            Store::Packed(p) => by_axis_order!(w, occluded_packed, &self.tree, p, ray, &w, visit),
            Store::Unpacked { leaves, shapes, ids } => self.tree.any(&traversal_ray(ray), |leaf| {
                leaves[leaf as usize].range().any(|k| {
                    (0..shapes[k as usize].crossings(ray, &w))
                        .any(|_| visit(ids[k as usize], NO_SUB, Occluder(OTHER | k)) == Visit::Stop)
                })
            }),
        }
    }

    /// The shape at `slot` (`None` for no slot of this BVH, or an unused pack lane). A triangle is
    /// rebuilt from its pack, exactly as it was given.
    #[inline]
    pub fn shape_in(&self, slot: u32) -> Option<Shape> {
        match &self.store {
            Store::Packed(p) => p.shape_in(slot),
            Store::Unpacked { shapes, .. } => {
                (slot & OTHER != 0).then(|| shapes.get((slot & !OTHER) as usize).copied()).flatten()
            }
        }
    }

    /// Every shape with the caller's index of it, in BVH order; a cone cut into pieces is the
    /// caller's one shape: its first piece stands for it, whole.
    pub fn shapes_with_ids(&self) -> Box<dyn Iterator<Item = (u32, Shape)> + '_> {
        let whole = |(id, s): (u32, Shape)| match s {
            Shape::Cone(c) if c.piece > 0 => None,
            Shape::Cone(c) => Some((id, Shape::Cone(c.whole()))),
            s => Some((id, s)),
        };
        match &self.store {
            Store::Packed(p) => Box::new(
                [(&p.tri_ids, 0), (&p.sphere_ids, SPHERE), (&p.cone_ids, OTHER)].into_iter().flat_map(
                    move |(ids, kind)| {
                        ids.iter()
                            .enumerate()
                            .filter_map(move |(k, &id)| Some((id, p.shape_in(kind | k as u32)?)))
                            .filter_map(whole)
                    },
                ),
            ),
            Store::Unpacked { shapes, ids, .. } => {
                Box::new(ids.iter().copied().zip(shapes.iter().copied()).filter_map(whole))
            }
        }
    }

    /// Bytes held: nodes, leaves, the shapes (packs included, with their unused lanes) and ids.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let words = |v: &Vec<u32>| v.capacity() * size_of::<u32>();
        self.tree.memory_bytes()
            + match &self.store {
                Store::Packed(p) => {
                    p.leaves.capacity() * size_of::<Leaf>()
                        + p.tris.capacity() * size_of::<Tri4>()
                        + p.spheres.capacity() * size_of::<Sphere4>()
                        + p.cones.capacity() * size_of::<Cone>()
                        + p.cone_packs.capacity() * size_of::<Cone4>()
                        + words(&p.tri_ids)
                        + words(&p.sphere_ids)
                        + words(&p.cone_ids)
                }
                Store::Unpacked { leaves, shapes, ids } => {
                    leaves.capacity() * size_of::<Span>()
                        + shapes.capacity() * size_of::<Shape>()
                        + words(ids)
                }
            }
    }
}

impl Packed {
    /// Lays out the leaves' shapes (`ids` in BVH order, `ranges` each leaf's part of it): a
    /// leaf's triangles four to a pack, in their BVH order, then its spheres, then its cones.
    /// Runs of leaves are laid out in parallel for a large mesh and joined in order.
    fn new(shape_of: &(impl Fn(usize, u32) -> Shape + Sync), ids: &[u32], ranges: &[(u32, u32)]) -> Packed {
        let lay_out = |run: &[(u32, u32)]| {
            let mut part = Packed::default();
            // This leaf's shapes with their caller ids, reused from leaf to leaf.
            let (mut tris, mut spheres, mut cones) = (Vec::new(), Vec::new(), Vec::new());
            for &(first, count) in run {
                tris.clear();
                spheres.clear();
                cones.clear();
                let span = first as usize..(first + count) as usize;
                for (j, &c) in span.clone().zip(&ids[span]) {
                    match shape_of(j, c) {
                        Shape::Triangle(t) => tris.push((c, t)),
                        Shape::Sphere(sp) => spheres.push((c, sp)),
                        Shape::Cone(cone) => cones.push((c, cone)),
                    }
                }
                part.leaves.push(Leaf {
                    tri_packs_start: part.tris.len() as u32,
                    tri_count: tris.len() as u32,
                    sphere_packs_start: part.spheres.len() as u32,
                    sphere_count: spheres.len() as u32,
                    cones_start: part.cones.len() as u32,
                    cone_count: cones.len() as u32,
                });
                push_packs(&tris, &mut part.tris, &mut part.tri_ids, Tri4::new);
                push_packs(&spheres, &mut part.spheres, &mut part.sphere_ids, Sphere4::new);
                push_packs(&cones, &mut part.cone_packs, &mut part.cone_ids, Cone4::new);
                for chunk in cones.chunks(4) {
                    part.cones.extend((0..4).map(|k| chunk.get(k).unwrap_or(&chunk[0]).1));
                }
            }
            part
        };
        // Runs of 4,096 leaves (about 19,000 primitives); in parallel from PAR_MIN primitives.
        let runs: Vec<&[(u32, u32)]> = ranges.chunks(4096).collect();
        let parts: Vec<Packed> = if ids.len() < PAR_MIN {
            runs.iter().map(|r| lay_out(r)).collect()
        } else {
            runs.par_iter().map(|r| lay_out(r)).collect()
        };
        Packed::join(parts, ranges.len())
    }

    /// The parts laid out run by run, one after the other, their leaves' starts moved along.
    fn join(parts: Vec<Packed>, leaf_count: usize) -> Packed {
        let total = |f: fn(&Packed) -> usize| parts.iter().map(f).sum::<usize>();
        let mut out = Packed {
            leaves: Vec::with_capacity(leaf_count),
            tris: Vec::with_capacity(total(|p| p.tris.len())),
            tri_ids: Vec::with_capacity(total(|p| p.tri_ids.len())),
            spheres: Vec::with_capacity(total(|p| p.spheres.len())),
            sphere_ids: Vec::with_capacity(total(|p| p.sphere_ids.len())),
            cones: Vec::with_capacity(total(|p| p.cones.len())),
            cone_packs: Vec::with_capacity(total(|p| p.cone_packs.len())),
            cone_ids: Vec::with_capacity(total(|p| p.cone_ids.len())),
        };
        for part in parts {
            let (tris, spheres, cones) =
                (out.tris.len() as u32, out.spheres.len() as u32, out.cones.len() as u32);
            out.leaves.extend(part.leaves.iter().map(|l| Leaf {
                tri_packs_start: l.tri_packs_start + tris,
                sphere_packs_start: l.sphere_packs_start + spheres,
                cones_start: l.cones_start + cones,
                ..*l
            }));
            out.tris.extend_from_slice(&part.tris);
            out.tri_ids.extend_from_slice(&part.tri_ids);
            out.spheres.extend_from_slice(&part.spheres);
            out.sphere_ids.extend_from_slice(&part.sphere_ids);
            out.cones.extend_from_slice(&part.cones);
            out.cone_packs.extend_from_slice(&part.cone_packs);
            out.cone_ids.extend_from_slice(&part.cone_ids);
        }
        out
    }

    #[inline]
    fn shape_in(&self, slot: u32) -> Option<Shape> {
        if slot & (OTHER | SPHERE) == SPHERE {
            let s = (slot & !SPHERE) as usize;
            let pack = self.spheres.get(s / 4)?;
            (self.sphere_ids.get(s) != Some(&u32::MAX)).then(|| Shape::Sphere(pack.sphere(s % 4)))
        } else if slot & OTHER == 0 {
            let pack = self.tris.get(slot as usize / 4)?;
            (self.tri_ids.get(slot as usize) != Some(&u32::MAX))
                .then(|| Shape::Triangle(pack.triangle(slot as usize % 4)))
        } else {
            let k = (slot & !OTHER) as usize;
            // An unused lane of a cone pack holds a copy (its id `u32::MAX`): no shape.
            (self.cone_ids.get(k) != Some(&u32::MAX))
                .then(|| self.cones.get(k).copied().map(Shape::Cone))
                .flatten()
        }
    }

    /// Shows `f` each cone of leaf `l` (its index in `cones`, the cone) whose bound the ray
    /// passes within (`Cone4::may_meet`), in their order, until it answers true; returns whether
    /// it did. The cone's own solve is `f`'s.
    #[inline(always)]
    fn cones_met(&self, l: &Leaf, ray: &Ray, mut f: impl FnMut(u32, &Cone) -> bool) -> bool {
        let first = l.cones_start / 4;
        for p in first..first + l.cone_count.div_ceil(4) {
            let mut todo = self.cone_packs[p as usize].may_meet(ray, lane_mask(p, first, l.cone_count));
            while todo != 0 {
                let k = 4 * p + todo.trailing_zeros();
                todo &= todo - 1;
                if f(k, &self.cones[k as usize]) {
                    return true;
                }
            }
        }
        false
    }
}

/// The rays of a packet as its walk needs them.
struct Packet<'a> {
    rays: &'a [Ray; PACKET],
    tr: &'a [TraversalRay; PACKET],
    ws: &'a [WatertightRay; PACKET],
    active: u32,
}

/// Nearest-hit traversal of the packed layout for one axis order `(KX, KY, KZ)` of the shear.
fn closest_packed<const KX: usize, const KY: usize, const KZ: usize>(
    tree: &Tree,
    p: &Packed,
    ray: &Ray,
    w: &WatertightRay,
) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    tree.closest(&traversal_ray(ray), |leaf, tmax| {
        closest_in_leaf::<KX, KY, KZ>(p, ray, w, leaf, tmax, &mut best)
    });
    best
}

/// `closest_packed` for a packet of rays that share their axis order and their directions'
/// signs: each ray's leaves tested as it alone tests them, the answers in `out`.
fn closest_packet_packed<const KX: usize, const KY: usize, const KZ: usize>(
    tree: &Tree,
    p: &Packed,
    packet: &Packet,
    out: &mut [Option<Hit>; PACKET],
) -> bool {
    *out = [None; PACKET];
    tree.closest_packet(packet.tr, packet.active, |r, leaf, tmax| {
        closest_in_leaf::<KX, KY, KZ>(p, &packet.rays[r], &packet.ws[r], leaf, tmax, &mut out[r])
    })
}

/// The leaf visitor of nearest-hit traversal: `leaf`'s shapes tested against `ray` within
/// `(tmin, *tmax)`, the nearest kept in `best` (and `*tmax` narrowed to it). A pack's four lanes
/// are tested with the interval as it stands; the lanes that hit are then taken in lane order,
/// each checked again against the interval as the nearer ones shrink it, so the nearest hit is
/// the one testing the shapes one by one finds, and at an exact tie the lowest caller index.
#[inline(always)]
fn closest_in_leaf<const KX: usize, const KY: usize, const KZ: usize>(
    p: &Packed,
    ray: &Ray,
    w: &WatertightRay,
    leaf: u32,
    tmax: &mut f32,
    best: &mut Option<Hit>,
) {
    let l = p.leaves[leaf as usize];
    let (first, n) = (l.tri_packs_start, l.tri_count);
    for k4 in first..first + n.div_ceil(4) {
        let pack = &p.tris[k4 as usize];
        let entry = *tmax;
        let local = Ray { tmax: entry, ..*ray };
        let lanes = pack.intersect::<KX, KY, KZ>(&local, w, lane_mask(k4, first, n));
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
                let slot = 4 * k4 + k as u32;
                take_nearest(best, tmax, shape_hit(h, slot, p.tri_ids[slot as usize]));
            }
        }
    }
    let (first, n) = (l.sphere_packs_start, l.sphere_count);
    for k4 in first..first + n.div_ceil(4) {
        let local = Ray { tmax: *tmax, ..*ray };
        let lanes = p.spheres[k4 as usize].intersect(&local, lane_mask(k4, first, n));
        let mut todo = lanes.hits;
        while todo != 0 {
            let k = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            if let Some(h) = lanes.accept(k, ray.tmin, *tmax) {
                let slot = 4 * k4 + k as u32;
                take_nearest(best, tmax, shape_hit(h, SPHERE | slot, p.sphere_ids[slot as usize]));
            }
        }
    }
    if l.cone_count == 0 {
        return;
    }
    p.cones_met(&l, ray, |k, cone| {
        let local = Ray { tmax: *tmax, ..*ray };
        if let Some(h) = cone.solve(&local) {
            take_nearest(best, tmax, shape_hit(h, OTHER | k, p.cone_ids[k as usize]));
        }
        false
    });
}

/// Any-hit traversal of the packed layout for one axis order, as `closest_packed`.
#[inline(always)]
fn occluded_packed<const KX: usize, const KY: usize, const KZ: usize>(
    tree: &Tree,
    p: &Packed,
    ray: &Ray,
    w: &WatertightRay,
    visit: &mut impl FnMut(u32, u32, Occluder) -> Visit,
) -> bool {
    tree.any(&traversal_ray(ray), |leaf| {
        let l = p.leaves[leaf as usize];
        let (first, n) = (l.tri_packs_start, l.tri_count);
        for k4 in first..first + n.div_ceil(4) {
            let pack = &p.tris[k4 as usize];
            let lanes = pack.intersect::<KX, KY, KZ>(ray, w, lane_mask(k4, first, n));
            let mut todo = lanes.hits | lanes.edge;
            while todo != 0 {
                let k = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let hit =
                    lanes.edge & (1 << k) == 0 || pack.intersect_lane::<KX, KY, KZ>(k, ray, w).is_some();
                let slot = 4 * k4 + k as u32;
                if hit && visit(p.tri_ids[slot as usize], NO_SUB, Occluder(slot)) == Visit::Stop {
                    return true;
                }
            }
        }
        let (first, n) = (l.sphere_packs_start, l.sphere_count);
        for k4 in first..first + n.div_ceil(4) {
            let mut todo = p.spheres[k4 as usize].intersect(ray, lane_mask(k4, first, n)).hits;
            while todo != 0 {
                let k = todo.trailing_zeros();
                todo &= todo - 1;
                let slot = 4 * k4 + k;
                let (id, at) = (p.sphere_ids[slot as usize], Occluder(SPHERE | slot));
                if visit(id, NO_SUB, at) == Visit::Stop {
                    return true;
                }
                // A blocker seen through (glass) is crossed again where the ray leaves it inside
                // the segment: every crossing multiplies the shadow by its kt.
                if p.spheres[k4 as usize].sphere(k as usize).crossings(ray) == 2
                    && visit(id, NO_SUB, at) == Visit::Stop
                {
                    return true;
                }
            }
        }
        l.cone_count != 0
            && p.cones_met(&l, ray, |k, cone| {
                (0..cone.crossings(ray))
                    .any(|_| visit(p.cone_ids[k as usize], NO_SUB, Occluder(OTHER | k)) == Visit::Stop)
            })
    })
}
