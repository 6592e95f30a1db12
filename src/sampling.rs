//! Deterministic sampling: hashes that turn coordinates into jitter, equal-area strata of the
//! unit square, and maps from the square onto a disc. No state and no generator: a sample is a
//! function of where it is taken, so that images do not depend on thread count or order.

/// A well-mixed 64-bit hash (SplitMix64's finaliser).
#[inline]
pub fn scramble(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Two numbers in [0, 1) from a hash: its top and middle 24 bits.
#[inline]
pub fn unit_pair(h: u64) -> (f32, f32) {
    let scale = 1.0 / (1u64 << 24) as f32;
    ((h >> 40) as f32 * scale, ((h >> 16) & 0xff_ffff) as f32 * scale)
}

/// A uniform number in [0, 1) that depends only on the pixel, the sample index and the dimension.
#[inline]
pub fn sample_random(x: u32, y: u32, s: u32, dim: u32) -> f32 {
    let h = scramble(scramble(scramble(((x as u64) << 32) | y as u64) ^ s as u64) ^ dim as u64);
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Where stratified sample `s` of `n` falls inside pixel `(x, y)`, as an offset in [0, 1)² from its
/// top-left corner: on a grid of `cols = ceil(√n)` by `rows = ceil(n / cols)` cells, sample `s` in
/// cell `(s mod cols, s div cols)`, jittered inside it.
///
/// Never inlined: inlined into the pixel loop, its `ceil(√n)` was hoisted out of the loop and
/// paid by every centre-sampled pixel too (a libm call, a tenth of `render_pixel`).
#[inline(never)]
pub fn sample_offset(x: u32, y: u32, s: u32, n: u32) -> (f32, f32) {
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols);
    let (cx, cy) = (s % cols, s / cols);
    let jx = sample_random(x, y, s, 0);
    let jy = sample_random(x, y, s, 1);
    ((cx as f32 + jx) / cols as f32, (cy as f32 + jy) / rows as f32)
}

/// A point of the unit disc for `(a, b)` in [0, 1)², by Shirley and Chiu's concentric map (which
/// keeps strata of the square strata of the disc).
pub fn concentric(a: f32, b: f32) -> (f32, f32) {
    let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
    if x == 0.0 && y == 0.0 {
        return (0.0, 0.0);
    }
    let quarter = std::f32::consts::FRAC_PI_4;
    let (r, phi) =
        if x.abs() > y.abs() { (x, quarter * (y / x)) } else { (y, 2.0 * quarter - quarter * (x / y)) };
    (r * phi.cos(), r * phi.sin())
}

/// The point `(a, b)` of [0, 1)² placed in cell `j` of `n` equal-area strata of the unit square.
///
/// `round(√n)` rows; the first `n mod rows` rows hold one cell more than the others, and each
/// row is as tall as its share of the cells, so that every cell has area exactly `1/n` for any
/// `n` (a `⌈√n⌉`-column grid would leave part of the square without a sample).
pub fn stratum(j: u32, n: u32, a: f32, b: f32) -> (f32, f32) {
    let n = n.max(1);
    let j = j.min(n - 1);
    let rows = ((n as f64).sqrt().round() as u32).clamp(1, n);
    let (base, extra) = (n / rows, n % rows);
    // Rows 0..extra hold base + 1 cells, the rest base.
    let (first, cols) = if j < extra * (base + 1) {
        (j / (base + 1) * (base + 1), base + 1)
    } else {
        let r = (j - extra * (base + 1)) / base;
        (extra * (base + 1) + r * base, base)
    };
    let v0 = first as f32 / n as f32;
    let dv = cols as f32 / n as f32;
    let c = j - first;
    let u = (c as f32 + a) / cols as f32;
    let v = v0 + b * dv;
    (u.min(ONE_BELOW), v.min(ONE_BELOW))
}

/// The largest f32 below 1.
pub const ONE_BELOW: f32 = 1.0 - f32::EPSILON / 2.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_cover_the_square_with_equal_cells() {
        for n in [1u32, 2, 3, 5, 7, 10, 16, 17, 31, 64] {
            // Each cell's corners, from its lowest and highest point.
            let mut area = 0.0f64;
            let mut cells = Vec::new();
            for j in 0..n {
                let (u0, v0) = stratum(j, n, 0.0, 0.0);
                let (u1, v1) = stratum(j, n, 1.0, 1.0);
                let a = (u1 as f64 - u0 as f64) * (v1 as f64 - v0 as f64);
                assert!((a - 1.0 / n as f64).abs() < 1e-6, "n {n} cell {j}: area {a}");
                area += a;
                cells.push((u0, v0, u1, v1));
            }
            assert!((area - 1.0).abs() < 1e-5, "n {n}: {area}");
            // No two cells overlap: their interiors' centres lie in one cell each.
            for (k, &(u0, v0, u1, v1)) in cells.iter().enumerate() {
                let (cu, cv) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
                let inside =
                    cells.iter().filter(|&&(a0, b0, a1, b1)| a0 <= cu && cu < a1 && b0 <= cv && cv < b1);
                assert_eq!(inside.count(), 1, "n {n} cell {k}");
            }
        }
    }

    #[test]
    fn concentric_keeps_the_disc() {
        for (a, b) in [(0.0, 0.0), (0.99, 0.5), (0.5, 0.99), (0.25, 0.75), (0.5, 0.5)] {
            let (x, y) = concentric(a, b);
            assert!(x * x + y * y <= 1.0 + 1e-6);
        }
        assert_eq!(concentric(0.5, 0.5), (0.0, 0.0));
    }
}
