//! PNG: the only place where linear HDR values become display values (exposure, a tone map,
//! the exact sRGB curve, 8-bit codes).

use crate::color::Display;
use crate::film::Film;
use rayon::prelude::*;
use std::fs;
use std::io::BufWriter;
use std::path::Path;

/// A linear value to an 8-bit sRGB code: clamp to [0, 1] (NaN to 0), encode, round.
#[inline]
pub fn srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (crate::color::srgb_encode(c) * 255.0).round() as u8
}

/// [`srgb8`] by table: the same code for every input, without a `powf`. `first[k]` is the
/// smallest value `srgb8` gives code `k + 1` or more (the last entry a sentinel above 1). The
/// input's bucket of width 1/4096 gives the code at the bucket's start, and at most one threshold
/// lies inside a bucket (the curve rises by at most 0.8 codes a bucket: `255·12.92/4096` at the
/// steepest), so one or two comparisons finish it: a `powf` per channel took 11 ms of a 512² PNG.
#[inline]
pub fn srgb8_fast(c: f32) -> u8 {
    srgb8_table().code(c)
}

/// Buckets of [0, 1] in [`srgb8_fast`]'s table.
const SRGB_BUCKETS: usize = 4096;

/// [`srgb8_fast`]'s table.
struct Srgb8Table {
    first: [f32; 256],
    /// The code of each bucket's start `b / 4096` (the last, 1.0 itself: 255).
    start: [u8; SRGB_BUCKETS + 1],
}

impl Srgb8Table {
    /// [`srgb8_fast`] with the table in hand.
    #[inline]
    fn code(&self, c: f32) -> u8 {
        // Above 1 (infinity too) is 1, below the sentinel; NaN stays NaN.
        let c = if c > 1.0 { 1.0 } else { c };
        // `c·4096` is exact (a power of two); the cast floors, saturates (negative and NaN to 0).
        let bucket = ((c * SRGB_BUCKETS as f32) as usize).min(SRGB_BUCKETS);
        let mut k = self.start[bucket] as usize;
        // NaN compares false everywhere: code 0, as `srgb8` gives.
        while c >= self.first[k] {
            k += 1;
        }
        k as u8
    }
}

/// The thresholds found once by bisection on `srgb8` itself over the f32 values in [0, 1], so
/// that the two agree exactly (`srgb8` rises monotonically: tested).
fn srgb8_table() -> &'static Srgb8Table {
    static T: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let one = 1.0f32.to_bits();
        let mut first = [f32::INFINITY; 256];
        for (k, slot) in first.iter_mut().enumerate().take(255) {
            let code = k as u8 + 1;
            // Bisect on the bit patterns (non-negative floats order as their bits do) for the
            // smallest value not `below`: first within 256 units in the last place of where the
            // inverse transfer function puts the rounding point, else over all of [0, 1] (30
            // steps a threshold).
            let below = |bits: u32| srgb8(f32::from_bits(bits)) < code;
            let guess = crate::color::srgb_decode((k as f32 + 0.5) / 255.0).to_bits().min(one);
            let near = (guess.saturating_sub(256), (guess + 256).min(one));
            let (mut lo, mut hi) = if below(near.0) && !below(near.1) { near } else { (0, one) };
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if below(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            *slot = f32::from_bits(hi);
        }
        // A bucket's start code is the number of thresholds at or below it (`srgb8` rises
        // monotonically, tested).
        let mut start = [0u8; SRGB_BUCKETS + 1];
        let mut k = 0;
        for (b, s) in start.iter_mut().enumerate() {
            let x = b as f32 / SRGB_BUCKETS as f32;
            while k < 255 && first[k] <= x {
                k += 1;
            }
            *s = k as u8;
        }
        Srgb8Table { first, start }
    })
}

/// What a PNG shows: the display transform (exposure, tone map, sRGB), and which layer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PngOptions {
    pub display: Display,
    /// A layer of the film instead of the beauty (`diffuse`, `Z`, ...). `N` is shown as `0.5·N + 0.5`.
    pub layer: Option<String>,
    /// Write RGBA with straight (un-premultiplied) alpha, the coverage of the primary rays. The
    /// colour is then that of the covered part alone: where a share `a` of a pixel's samples hit,
    /// the film holds `a·C + (1-a)·background`, and the PNG `C = (film - (1-a)·background)/a`.
    /// `None`: RGB, the background part of the picture.
    pub alpha_background: Option<crate::color::Rgb>,
}

/// The 8-bit sRGB RGB bytes a PNG of the film shows.
///
/// Rows are converted in parallel (each row's bytes depend on its pixels alone); the deflate
/// after it is serial.
pub fn png_bytes(film: &Film, png: &PngOptions) -> Result<Vec<u8>, String> {
    let scale = png.display.exposure.exp2();
    let table = srgb8_table();
    let code = |c: f32| table.code(png.display.tonemap.apply(c * scale));
    let spec = match &png.layer {
        None => None,
        Some(name) => Some(
            film.layers
                .iter()
                .find(|l| &l.name == name)
                .ok_or_else(|| format!("no layer \"{name}\" in this render (ask for it with --aov)"))?,
        ),
    };
    // Depth is shown from the nearest finite distance (white) to the farthest (black), linearly
    // in the display's codes; where the eye ray missed, black. Displayed as it is stored, depth
    // is nearly everywhere far beyond 1, and a PNG of it all white.
    let depth_range = spec.filter(|l| l.name == "Z").map(|_| {
        let z = film.channel("Z").unwrap_or_default();
        let finite = z.iter().copied().filter(|v| v.is_finite());
        finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    });
    // The samples a pixel rests on are counts, shown linearly from none (black) to the most in
    // the picture (white): where adaptive sampling refined.
    let most_samples = spec.filter(|l| l.name == "samples").map(|_| {
        let n = film.channel("samples").unwrap_or_default();
        n.iter().copied().fold(0.0f32, f32::max)
    });
    let channels = if png.alpha_background.is_some() { 4 } else { 3 };
    let width = film.width as usize;
    let mut out = vec![0u8; width * film.height as usize * channels];
    if out.is_empty() {
        return Ok(out);
    }
    if spec.is_none() && png.alpha_background.is_none() {
        // The beauty as RGB, the common case, straight through the film's rows. A pixel of the
        // same value as the one before it (the background, most of many images) takes that one's
        // codes, compared bit for bit (a third of a small scene's write phase saved). Kept out of
        // the general loop below, whose per-pixel layer and alpha checks gave half of it back.
        let rows = out.par_chunks_mut(width * 3).zip(film.pixels.par_chunks(width));
        rows.for_each(|(bytes, pixels)| {
            let mut last: Option<([u32; 3], [u8; 3])> = None;
            for (px, p) in bytes.chunks_exact_mut(3).zip(pixels) {
                let bits = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
                let codes = match last {
                    Some((b, k)) if b == bits => k,
                    _ => [code(p[0]), code(p[1]), code(p[2])],
                };
                last = Some((bits, codes));
                px.copy_from_slice(&codes);
            }
        });
        return Ok(out);
    }
    let row = |y: usize, bytes: &mut [u8]| {
        for (x, px) in bytes.chunks_exact_mut(channels).enumerate() {
            let (x, y) = (x as u32, y as u32);
            let p = film.get(x, y);
            let mut c = match spec {
                None => [p[0], p[1], p[2]],
                Some(l) => {
                    let v = film.layer(&l.name, x, y).unwrap_or(&[]);
                    let get = |k: usize| v.get(k.min(v.len().saturating_sub(1))).copied().unwrap_or(0.0);
                    let c = [get(0), get(1), get(2)];
                    if l.name == "N" {
                        c.map(|n| 0.5 * n + 0.5)
                    } else {
                        c
                    }
                }
            };
            if let Some(bg) = png.alpha_background {
                let a = p[3];
                if spec.is_none() {
                    let bg = bg.to_array();
                    c = if a > 0.0 { [0, 1, 2].map(|k| (c[k] - (1.0 - a) * bg[k]) / a) } else { [0.0; 3] };
                }
                px[3] = (a.clamp(0.0, 1.0) * 255.0).round() as u8;
            }
            if let Some(most) = most_samples {
                let v = if most > 0.0 { c[0] / most } else { 0.0 };
                px[..3].fill((v.clamp(0.0, 1.0) * 255.0).round() as u8);
                continue;
            }
            match depth_range {
                Some((near, far)) => {
                    let z = c[0];
                    let v = if !z.is_finite() {
                        0.0
                    } else if far > near {
                        1.0 - (z - near) / (far - near)
                    } else {
                        1.0
                    };
                    px[..3].fill((v.clamp(0.0, 1.0) * 255.0).round() as u8);
                }
                None => px[..3].copy_from_slice(&c.map(code)),
            }
        }
    };
    out.par_chunks_mut(width * channels).enumerate().for_each(|(y, bytes)| row(y, bytes));
    Ok(out)
}

pub(super) fn write_png(film: &Film, path: &Path, png: &PngOptions) -> Result<(), String> {
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    encode_png(film, png, BufWriter::new(file))
}

/// The PNG file of the film, in memory: the bytes [`write_png`] writes (`glint serve`).
pub fn png_file(film: &Film, png: &PngOptions) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    encode_png(film, png, &mut out)?;
    Ok(out)
}

fn encode_png(film: &Film, png: &PngOptions, to: impl std::io::Write) -> Result<(), String> {
    let bytes = png_bytes(film, png)?;
    let encoder = image::codecs::png::PngEncoder::new(to);
    let kind = if png.alpha_background.is_some() {
        image::ExtendedColorType::Rgba8
    } else {
        image::ExtendedColorType::Rgb8
    };
    image::ImageEncoder::write_image(encoder, &bytes, film.width, film.height, kind)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_codes_equal_the_formula_everywhere() {
        // Values worked out by hand from IEC 61966-2-1: 0.5 → 0.7354 → 187.5 → 188; 0.0031308 is
        // the knee (12.92·c = 0.04045 → 10.3 → 10); 0.214 → 0.5 (about) → 127.6 → 128.
        assert_eq!(srgb8_fast(0.5), 188);
        assert_eq!(srgb8_fast(0.0031308), 10);
        assert_eq!(srgb8_fast(1.0), 255);
        for c in [f32::NAN, f32::NEG_INFINITY, -1.0, -0.0, 0.0, f32::MIN_POSITIVE, 2.0, f32::INFINITY] {
            assert_eq!(srgb8_fast(c), srgb8(c), "{c}");
        }
        // Every 61st float in [0, 1], and every float within 4096 units in the last place of each
        // threshold: the table must give the formula's code, and the formula must never fall.
        let one = 1.0f32.to_bits();
        let mut last = 0u8;
        for bits in (0..=one).step_by(61) {
            let c = f32::from_bits(bits);
            let code = srgb8(c);
            assert!(code >= last, "srgb8 falls at {c}");
            last = code;
            assert_eq!(srgb8_fast(c), code, "{c}");
        }
        // Around each threshold and each bucket's start (where the table's two parts meet).
        let buckets = (0..=SRGB_BUCKETS).map(|b| b as f32 / SRGB_BUCKETS as f32);
        for t in srgb8_table().first[..255].iter().copied().chain(buckets) {
            let b = t.to_bits();
            for bits in b.saturating_sub(4096)..(b + 4096).min(one + 1) {
                let c = f32::from_bits(bits);
                assert_eq!(srgb8_fast(c), srgb8(c), "{c}");
            }
        }
    }
}
