//! What a leaf of the wide tree holds, as ranges of the arrays a layout keeps, and how a leaf's
//! shapes are put four to a pack.

/// A packed leaf: `tri_count` triangles in the triangle packs from `tri_packs_start`,
/// `sphere_count` spheres in the sphere packs from `sphere_packs_start`, then `cone_count` cones
/// from `cones_start` (a multiple of four: the bounds of cone `cones_start + k` sit in lane
/// `k % 4` of cone pack `(cones_start + k) / 4`). Kept at 24 bytes: with a field for the cone
/// packs' start the leaf's fetch made balls' render 1.0% more instructions.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Leaf {
    pub tri_packs_start: u32,
    pub tri_count: u32,
    pub sphere_packs_start: u32,
    pub sphere_count: u32,
    pub cones_start: u32,
    pub cone_count: u32,
}

/// An unpacked leaf: `count` entries (shapes, or over instances items) from `start`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Span {
    pub start: u32,
    pub count: u32,
}

impl Span {
    /// The binary leaf ranges `(first, count)` a collapse gives, as spans.
    pub fn of_ranges(ranges: &[(u32, u32)]) -> Vec<Span> {
        ranges.iter().map(|&(start, count)| Span { start, count }).collect()
    }

    #[inline(always)]
    pub fn range(self) -> std::ops::Range<u32> {
        self.start..self.start + self.count
    }
}

/// The lanes of a leaf's pack `p` that hold primitives, of `count` from its first pack `first`.
#[inline(always)]
pub(super) fn lane_mask(p: u32, first: u32, count: u32) -> u32 {
    let left = count - 4 * (p - first);
    if left >= 4 {
        0b1111
    } else {
        (1 << left) - 1
    }
}

/// Packs of four made from `items` (caller id, shape) in order, the last one partly used: each
/// pack onto `packs` and its four lanes' ids onto `ids` (`u32::MAX` for an unused lane).
pub(super) fn push_packs<T: Copy, P>(
    items: &[(u32, T)],
    packs: &mut Vec<P>,
    ids: &mut Vec<u32>,
    pack: fn(&[T]) -> P,
) {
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
