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

/// Packs of four made from `items` (caller id, shape) in order, the last one partly used:
/// written to the start of `packs`, their four lanes' ids to the start of `ids` (`u32::MAX` for
/// an unused lane). Returns the packs written.
pub(super) fn write_packs<T: Copy, P>(
    items: &[(u32, T)],
    packs: &mut [P],
    ids: &mut [u32],
    pack: fn(&[T]) -> P,
) -> usize {
    for (k, chunk) in items.chunks(4).enumerate() {
        let mut shapes = [chunk[0].1; 4];
        let mut lane_ids = [u32::MAX; 4];
        for (lane, &(id, shape)) in chunk.iter().enumerate() {
            (shapes[lane], lane_ids[lane]) = (shape, id);
        }
        packs[k] = pack(&shapes[..chunk.len()]);
        ids[4 * k..4 * k + 4].copy_from_slice(&lane_ids);
    }
    items.len().div_ceil(4)
}
