//! A BVH over shapes alone: the scene's own when it places no instance, and each instanced mesh's.
//! Its leaves' shapes are held in one of two layouts: packed (a leaf's triangles four to a pack,
//! then its spheres likewise, then its cones with their bounds four to a pack), or, for scenes
//! too large for the packs' slot numbers, unpacked (each shape tested alone). The shapes in these
//! layouts, in BVH order, are the only copy of the scene's geometry.

use super::bvh::{traversal_ray, TraversalRay, Tree, PACKET};
use super::hit::{shape_hit, take_nearest, Hit, Occluder, Visit, NO_SUB, OTHER, SPHERE};
use super::leaf::{lane_mask, write_packs, Leaf, Span};
use super::packs::{Cone4, Sphere4, Tri4};
use crate::geometry::{by_axis_order, Cone, Ray, Shape, Sphere, Triangle, WatertightRay};
use glam::{Vec3, Vec3A};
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
    ///
    /// Two passes over runs of leaves, in parallel for a large mesh: the first counts what each
    /// run fills, the second writes each run straight into its own part of the arrays. Runs laid
    /// out on their own and joined after held the packs twice, and the allocator kept the runs'
    /// freed memory: a 4M-triangle mesh peaked 190 MB higher.
    fn new(shape_of: &(impl Fn(usize, u32) -> Shape + Sync), ids: &[u32], ranges: &[(u32, u32)]) -> Packed {
        // Runs of 4,096 leaves (about 19,000 primitives).
        let runs: Vec<&[(u32, u32)]> = ranges.chunks(4096).collect();
        let par = ids.len() >= PAR_MIN;
        let sizes: Vec<Sizes> = if par {
            runs.par_iter().map(|r| Sizes::of(r, ids, shape_of)).collect()
        } else {
            runs.iter().map(|r| Sizes::of(r, ids, shape_of)).collect()
        };
        let total = sizes.iter().fold(Sizes::default(), |a, s| a.plus(s));
        let placeholder = Triangle { p: [Vec3::ZERO; 3] };
        let no_sphere = Sphere { center: Vec3A::ZERO, radius: 0.0, inside_only: false };
        let no_cone = Cone {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            height: 0.0,
            base_radius: 0.0,
            apex_radius: 0.0,
            inside_only: false,
            piece: 0,
            pieces: 1,
        };
        let mut out = Packed {
            leaves: vec![Leaf::default(); ranges.len()],
            tris: vec![Tri4::new(&[placeholder]); total.tri_packs],
            tri_ids: vec![u32::MAX; 4 * total.tri_packs],
            spheres: vec![Sphere4::new(&[no_sphere]); total.sphere_packs],
            sphere_ids: vec![u32::MAX; 4 * total.sphere_packs],
            cones: vec![no_cone; total.cones],
            cone_packs: vec![Cone4::new(&[no_cone]); total.cones / 4],
            cone_ids: vec![u32::MAX; total.cones],
        };
        let parts = Part::split(&mut out, &runs, &sizes);
        let lay_out = |(run, part): (&&[(u32, u32)], Part)| part.fill(run, ids, shape_of);
        if par {
            runs.par_iter().zip(parts).for_each(lay_out);
        } else {
            runs.iter().zip(parts).for_each(lay_out);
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

/// What a run of leaves fills of each packed array: triangle packs, sphere packs and cone slots
/// (whole packs of four).
#[derive(Clone, Copy, Debug, Default)]
struct Sizes {
    tri_packs: usize,
    sphere_packs: usize,
    cones: usize,
}

impl Sizes {
    fn of(run: &[(u32, u32)], ids: &[u32], shape_of: &impl Fn(usize, u32) -> Shape) -> Sizes {
        let mut s = Sizes::default();
        for &(first, count) in run {
            let (mut t, mut sp, mut c) = (0usize, 0usize, 0usize);
            let span = first as usize..(first + count) as usize;
            for (j, &id) in span.clone().zip(&ids[span]) {
                match shape_of(j, id) {
                    Shape::Triangle(_) => t += 1,
                    Shape::Sphere(_) => sp += 1,
                    Shape::Cone(_) => c += 1,
                }
            }
            s.tri_packs += t.div_ceil(4);
            s.sphere_packs += sp.div_ceil(4);
            s.cones += 4 * c.div_ceil(4);
        }
        s
    }

    fn plus(self, o: &Sizes) -> Sizes {
        Sizes {
            tri_packs: self.tri_packs + o.tri_packs,
            sphere_packs: self.sphere_packs + o.sphere_packs,
            cones: self.cones + o.cones,
        }
    }
}

/// One run's part of the packed arrays, and where in them it starts.
struct Part<'a> {
    start: Sizes,
    leaves: &'a mut [Leaf],
    tris: &'a mut [Tri4],
    tri_ids: &'a mut [u32],
    spheres: &'a mut [Sphere4],
    sphere_ids: &'a mut [u32],
    cones: &'a mut [Cone],
    cone_packs: &'a mut [Cone4],
    cone_ids: &'a mut [u32],
}

/// `v` cut into consecutive parts of the given lengths.
fn cut<'a, T>(mut v: &'a mut [T], lens: impl Iterator<Item = usize>) -> std::vec::IntoIter<&'a mut [T]> {
    let parts: Vec<&'a mut [T]> = lens
        .map(|n| {
            let (a, b) = std::mem::take(&mut v).split_at_mut(n);
            v = b;
            a
        })
        .collect();
    parts.into_iter()
}

impl<'a> Part<'a> {
    /// Each run's part of `out`, runs of `sizes` in order.
    fn split(out: &'a mut Packed, runs: &[&[(u32, u32)]], sizes: &[Sizes]) -> Vec<Part<'a>> {
        let mut leaves = cut(&mut out.leaves, runs.iter().map(|r| r.len()));
        let mut tris = cut(&mut out.tris, sizes.iter().map(|s| s.tri_packs));
        let mut tri_ids = cut(&mut out.tri_ids, sizes.iter().map(|s| 4 * s.tri_packs));
        let mut spheres = cut(&mut out.spheres, sizes.iter().map(|s| s.sphere_packs));
        let mut sphere_ids = cut(&mut out.sphere_ids, sizes.iter().map(|s| 4 * s.sphere_packs));
        let mut cones = cut(&mut out.cones, sizes.iter().map(|s| s.cones));
        let mut cone_packs = cut(&mut out.cone_packs, sizes.iter().map(|s| s.cones / 4));
        let mut cone_ids = cut(&mut out.cone_ids, sizes.iter().map(|s| s.cones));
        let mut start = Sizes::default();
        let mut parts = Vec::with_capacity(runs.len());
        for s in sizes {
            // Every iterator has one part per run.
            let (Some(leaves), Some(tris), Some(tri_ids), Some(spheres), Some(sphere_ids)) =
                (leaves.next(), tris.next(), tri_ids.next(), spheres.next(), sphere_ids.next())
            else {
                break;
            };
            let (Some(cones), Some(cone_packs), Some(cone_ids)) =
                (cones.next(), cone_packs.next(), cone_ids.next())
            else {
                break;
            };
            parts.push(Part {
                start,
                leaves,
                tris,
                tri_ids,
                spheres,
                sphere_ids,
                cones,
                cone_packs,
                cone_ids,
            });
            start = start.plus(s);
        }
        parts
    }

    /// Writes the run's leaves and their packs.
    fn fill(self, run: &[(u32, u32)], ids: &[u32], shape_of: &impl Fn(usize, u32) -> Shape) {
        // This leaf's shapes with their caller ids, reused from leaf to leaf.
        let (mut tris, mut spheres, mut cones) = (Vec::new(), Vec::new(), Vec::new());
        let mut at = Sizes::default();
        for (leaf, &(first, count)) in self.leaves.iter_mut().zip(run) {
            tris.clear();
            spheres.clear();
            cones.clear();
            let span = first as usize..(first + count) as usize;
            for (j, &id) in span.clone().zip(&ids[span]) {
                match shape_of(j, id) {
                    Shape::Triangle(t) => tris.push((id, t)),
                    Shape::Sphere(sp) => spheres.push((id, sp)),
                    Shape::Cone(cone) => cones.push((id, cone)),
                }
            }
            *leaf = Leaf {
                tri_packs_start: (self.start.tri_packs + at.tri_packs) as u32,
                tri_count: tris.len() as u32,
                sphere_packs_start: (self.start.sphere_packs + at.sphere_packs) as u32,
                sphere_count: spheres.len() as u32,
                cones_start: (self.start.cones + at.cones) as u32,
                cone_count: cones.len() as u32,
            };
            let (tp, sp, cp) = (at.tri_packs, at.sphere_packs, at.cones / 4);
            let t = write_packs(&tris, &mut self.tris[tp..], &mut self.tri_ids[4 * tp..], Tri4::new);
            let s =
                write_packs(&spheres, &mut self.spheres[sp..], &mut self.sphere_ids[4 * sp..], Sphere4::new);
            let c = write_packs(&cones, &mut self.cone_packs[cp..], &mut self.cone_ids[4 * cp..], Cone4::new);
            for (k, chunk) in cones.chunks(4).enumerate() {
                for lane in 0..4 {
                    self.cones[4 * (cp + k) + lane] = chunk.get(lane).unwrap_or(&chunk[0]).1;
                }
            }
            at = at.plus(&Sizes { tri_packs: t, sphere_packs: s, cones: 4 * c });
        }
    }
}
