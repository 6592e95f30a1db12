//! What the acceleration structure's queries answer: hits, blockers and the visitor's word, and
//! the rule that picks the nearest of several hits.

use crate::geometry::ShapeHit;

/// The closest hit of a ray: the caller's primitive index, distance and barycentrics. For an
/// instance (`prim` at or past the shapes), `sub` is the triangle within its mesh; else `NO_SUB`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub prim: u32,
    pub sub: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
    /// Where the hit item sits inside the BVH, for `Accel::shape_at`; [`NO_SLOT`] for a hit not
    /// found through a BVH.
    pub(crate) slot: u32,
}

impl Hit {
    /// A hit of primitive `prim` found by the caller's own query, not through a BVH (a reference
    /// intersector, say): `Accel::shape_at` knows no shape for it.
    pub fn new(prim: u32, h: ShapeHit) -> Hit {
        Hit { prim, sub: NO_SUB, t: h.t, b1: h.b1, b2: h.b2, slot: NO_SLOT }
    }
}

/// `Hit::sub` of a hit that is not inside an instance.
pub const NO_SUB: u32 = u32::MAX;

/// The slot of a hit not found through a BVH.
pub(crate) const NO_SLOT: u32 = u32::MAX;

/// A slot (where a primitive sits, kept in hits and occluders) with this bit set is an index into
/// the leaves' other shapes (or, over instances, items); with `SPHERE` set instead, lane
/// `slot % 4` of sphere pack `slot / 4` (the bit aside); with neither, lane `slot % 4` of
/// triangle pack `slot / 4`.
pub(crate) const OTHER: u32 = 1 << 31;
pub(crate) const SPHERE: u32 = 1 << 30;

/// A blocker found by `Accel::occluded_by_at`, kept to be tested again alone with
/// `Accel::blocks` (its place in the BVH, which stays inside `accel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occluder(pub(crate) u32);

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

/// Takes `hit` as the nearest so far if it is nearer than `best`, or as near with a lower caller
/// index (`prim`): an exact tie (two primitives meeting at the same `t`, as a sphere and a
/// cylinder at a joint, or fans through one vertex) goes to the lowest index, as brute force in
/// caller order gives, whatever order the tree visits them in, so that the 8-wide and the 4-wide
/// tree give the same image. The interval's end becomes the float just above `hit.t`: a
/// primitive found later at exactly `hit.t` still passes the tests and is compared; anything
/// farther does not.
#[inline(always)]
pub(crate) fn take_nearest(best: &mut Option<Hit>, tmax: &mut f32, hit: Hit) {
    // Every hit found lies within the interval, so `hit.t <= best.t` here.
    if best.is_none_or(|b| hit.t < b.t || hit.prim < b.prim) {
        *best = Some(hit);
        *tmax = hit.t.next_up();
    }
}

/// A hit of the shape at `slot` (caller index `prim`) of a BVH, outside any instance.
#[inline(always)]
pub(crate) fn shape_hit(h: ShapeHit, slot: u32, prim: u32) -> Hit {
    Hit { prim, sub: NO_SUB, t: h.t, b1: h.b1, b2: h.b2, slot }
}
