//! Writing images: the only module that imports exr and image, and the only place where linear
//! HDR values become display values (PNG). Files are written to temporary files beside them and
//! renamed into place, so that a failed write never leaves a half-written or damaged file.

use crate::film::Film;
use rayon::prelude::*;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// An output format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// OpenEXR, linear HDR, 32-bit float channels R, G, B, A.
    Exr,
    /// PNG, 8-bit sRGB RGB: values clamped to [0, 1], then the exact sRGB transfer function.
    Png,
}

impl Format {
    pub fn from_path(path: &Path) -> Result<Format, String> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Ok(Format::Exr),
            Some("png") => Ok(Format::Png),
            _ => Err(format!("{}: unknown output format (use a .exr or .png file name)", path.display())),
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1), linear [0, 1] to encoded [0, 1]:
/// `12.92·c` below 0.0031308, else `1.055·c^(1/2.4) - 0.055`.
#[inline]
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value to an 8-bit sRGB code: clamp to [0, 1] (NaN to 0), encode, round.
#[inline]
pub fn srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (srgb_encode(c) * 255.0).round() as u8
}

/// [`srgb8`] by table: the same code for every input, without a `powf`. `first[k]` is the
/// smallest value `srgb8` gives code `k + 1` or more (the last entry a sentinel above 1). The
/// input's bucket of width 1/4096 gives the code at the bucket's start, and at most one threshold
/// lies inside a bucket (the curve rises by at most 0.8 codes a bucket: `255·12.92/4096` at the
/// steepest), so one or two comparisons finish it. Measured: a 512² PNG's codes took 11 ms with
/// `srgb8`; a branch-free binary search over the thresholds still took 5.6% of the tetra
/// scene's whole process.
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
            // inverse transfer function puts the rounding point, else over all of [0, 1]. Over
            // all of it every threshold took 30 steps, and the table 0.23 ms of every PNG write.
            let below = |bits: u32| srgb8(f32::from_bits(bits)) < code;
            let guess = crate::texture::srgb_decode((k as f32 + 0.5) / 255.0).to_bits().min(one);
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

/// How linear values are mapped for display (PNG only; EXR stays linear and unscaled).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemap {
    /// Clamp to [0, 1].
    #[default]
    Clamp,
    /// Reinhard's `c / (1 + c)` per channel (Reinhard et al., "Photographic Tone Reproduction", 2002).
    Reinhard,
    /// The ACES filmic curve as fitted by Narkowicz (2015):
    /// `c (2.51 c + 0.03) / (c (2.43 c + 0.59) + 0.14)`.
    Aces,
}

impl Tonemap {
    pub fn parse(s: &str) -> Result<Tonemap, String> {
        match s {
            "clamp" => Ok(Tonemap::Clamp),
            "reinhard" => Ok(Tonemap::Reinhard),
            "aces" => Ok(Tonemap::Aces),
            _ => Err(format!("unknown tone map \"{s}\" (use clamp, reinhard or aces)")),
        }
    }

    /// The display value of a linear value (then clamped to [0, 1] and sRGB encoded).
    #[inline]
    pub fn apply(self, c: f32) -> f32 {
        let c = c.max(0.0);
        match self {
            Tonemap::Clamp => c,
            Tonemap::Reinhard => c / (1.0 + c),
            Tonemap::Aces => c * (2.51 * c + 0.03) / (c * (2.43 * c + 0.59) + 0.14),
        }
    }
}

/// What a PNG shows: exposure (the value times `2^exposure`), tone map, and which layer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PngOptions {
    pub exposure: f32,
    pub tonemap: Tonemap,
    /// A layer of the film instead of the beauty (`diffuse`, `Z`, ...). `N` is shown as `0.5·N + 0.5`.
    pub layer: Option<String>,
    /// Write RGBA with straight (un-premultiplied) alpha, the coverage of the primary rays. The
    /// colour is then that of the covered part alone: where a share `a` of a pixel's samples hit,
    /// the film holds `a·C + (1-a)·background`, and the PNG `C = (film - (1-a)·background)/a`.
    /// `None`: RGB, the background part of the picture.
    pub alpha_background: Option<crate::color::Rgb>,
}

/// Writes the film to `path` in `format`, PNG with default display options.
pub fn write(film: &Film, path: &Path, format: Format) -> Result<(), String> {
    write_all(film, &[(path.to_path_buf(), format)], &PngOptions::default())
}

/// Writes the film to every `(path, format)`: all of them or none. Each is written to a temporary
/// file beside it first; only when every one has been written are they renamed into place, so a
/// failure (a full disk, a missing folder) leaves every existing file as it was.
pub fn write_all(film: &Film, outputs: &[(PathBuf, Format)], png: &PngOptions) -> Result<(), String> {
    for (path, _) in outputs {
        clean_stale_temps(path);
    }
    let mut written: Vec<(PathBuf, &Path)> = Vec::new();
    let mut result = Ok(());
    for (i, (path, format)) in outputs.iter().enumerate() {
        let tmp = match temp_path(path, i) {
            Ok(t) => t,
            Err(e) => {
                result = Err(e);
                break;
            }
        };
        let r = match format {
            Format::Exr => write_exr(film, &tmp),
            Format::Png => write_png(film, &tmp, png),
        };
        if let Err(e) = r {
            let _ = fs::remove_file(&tmp);
            result = Err(format!("{}: cannot write: {e}", path.display()));
            break;
        }
        written.push((tmp, path));
    }
    if result.is_ok() {
        for (tmp, path) in &written {
            if let Err(e) = fs::rename(tmp, path) {
                result = Err(format!("{}: cannot write: {e}", path.display()));
                break;
            }
        }
    }
    // Whatever was not renamed is left over: remove it.
    for (tmp, _) in &written {
        let _ = fs::remove_file(tmp);
    }
    result
}

/// Writes `bytes` to `path` through a temporary file beside it (for statistics and the like).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = temp_path(path, 0)?;
    let result = fs::write(&tmp, bytes).and_then(|()| fs::rename(&tmp, path));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// A hidden temporary name beside `path`, unique to this process and output index.
/// Removes the temporary files that earlier glint processes, killed while writing `path` (by
/// SIGKILL, or the machine going down), left beside it. A file belongs to a dead writer when no
/// process has its pid (Linux: `/proc/<pid>`); without /proc, when it is a day old.
pub fn clean_stale_temps(path: &Path) {
    let Some(name) = path.file_name() else { return };
    let dir = temp_dir_of(path);
    let prefix = format!(".{}.glint-", name.to_string_lossy());
    let Ok(entries) = fs::read_dir(dir) else { return };
    let proc_fs = Path::new("/proc/self").exists();
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".tmp")) else { continue };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else { continue };
        let dead = if proc_fs {
            pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists()
        } else {
            e.metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age.as_secs() > 86_400)
        };
        if dead {
            let _ = fs::remove_file(e.path());
        }
    }
}

fn temp_dir_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

fn temp_path(path: &Path, index: usize) -> Result<PathBuf, String> {
    let name = path.file_name().ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let dir = temp_dir_of(path);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".glint-{}-{index}.tmp", std::process::id()));
    Ok(dir.join(tmp_name))
}

fn write_exr(film: &Film, path: &Path) -> Result<(), String> {
    use exr::prelude::*;
    let (w, h) = (film.width as usize, film.height as usize);
    // Beauty and layers in one part, channels looked up by name and sorted as EXR requires.
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = film
        .channel_names()
        .into_iter()
        .map(|name| {
            let plane = film.channel(&name).unwrap_or_default();
            AnyChannel::new(name.as_str(), FlatSamples::F32(plane))
        })
        .collect();
    // A region render's data window sits inside the full image's display window.
    let attrs = LayerAttributes {
        layer_position: Vec2(film.origin.0 as i32, film.origin.1 as i32),
        ..Default::default()
    };
    let layer = Layer::new((w, h), attrs, Encoding::FAST_LOSSLESS, AnyChannels::sort(channels));
    let display = IntegerBounds::new((0, 0), (film.display.0 as usize, film.display.1 as usize));
    // Compressed on one thread: exr's parallel writer stores blocks in the order they finish, so
    // the bytes of the file would depend on the thread schedule (seen: files differing at byte 417
    // between --threads 1 and 2 with identical pixels). One thread keeps files bit-for-bit equal.
    Image::new(ImageAttributes::new(display), layer)
        .write()
        .non_parallel()
        .to_file(path)
        .map_err(|e| e.to_string())
}

/// What `merge` found.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MergeReport {
    pub width: usize,
    pub height: usize,
    /// Pixels that two or more parts cover (the later part wins).
    pub overlapping: usize,
    /// Pixels no part covers (written with every channel 0, alpha 0).
    pub uncovered: usize,
}

/// Assembles region EXRs (as `--crop` and `--tile` write them) into one full image at `out`.
/// Parts of different images (another display window or other channels) are refused.
pub fn merge_exr(parts: &[PathBuf], out: &Path) -> Result<MergeReport, String> {
    use exr::prelude::*;
    if parts.is_empty() {
        return Err("merge: no parts given".into());
    }
    let mut display: Option<IntegerBounds> = None;
    let mut names: Vec<String> = Vec::new();
    let mut planes: Vec<Vec<f32>> = Vec::new();
    let mut cover: Vec<u8> = Vec::new();
    let mut report = MergeReport::default();
    for part in parts {
        // The header first: a part claiming an absurd size is refused before its pixels are read.
        let meta = exr::meta::MetaData::read_from_file(part, false)
            .map_err(|e| format!("{}: cannot read: {e}", part.display()))?;
        let Some(h) = meta.headers.first() else { return Err(format!("{}: no image in it", part.display())) };
        let full = h.shared_attributes.display_window.size;
        let full_pixels = full.0 as u64 * full.1 as u64;
        if full_pixels > crate::scene::MAX_PIXELS {
            return Err(format!(
                "{}: a {}x{} image is larger than glint renders",
                part.display(),
                full.0,
                full.1
            ));
        }
        let channels = h.channels.list.len() as u64;
        let part_bytes = (h.layer_size.0 as u64 * h.layer_size.1 as u64).saturating_mul(channels * 4);
        crate::limits::check_memory(
            &format!("merging {}", part.display()),
            part_bytes.saturating_add(full_pixels.saturating_mul(channels * 4 + 1)),
        )?;
        let img = read_first_flat_layer_from_file(part)
            .map_err(|e| format!("{}: cannot read: {e}", part.display()))?;
        let d = img.attributes.display_window;
        let layer = &img.layer_data;
        let these: Vec<String> = layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        match display {
            None => {
                display = Some(d);
                names = these.clone();
                report.width = d.size.0;
                report.height = d.size.1;
                planes = vec![vec![0.0; d.size.0 * d.size.1]; names.len()];
                cover = vec![0; d.size.0 * d.size.1];
            }
            Some(d0) if d0 != d => {
                return Err(format!(
                    "{}: a part of another image (display window {:?}, not {:?})",
                    part.display(),
                    d,
                    d0
                ))
            }
            Some(_) if these != names => {
                return Err(format!(
                    "{}: a part of another image (channels {these:?}, not {names:?})",
                    part.display()
                ))
            }
            Some(_) => {}
        }
        let (pos, size) = (layer.attributes.layer_position, layer.size);
        let (x0, y0) = (pos.0 - d.position.0, pos.1 - d.position.1);
        if x0 < 0 || y0 < 0 || x0 as usize + size.0 > d.size.0 || y0 as usize + size.1 > d.size.1 {
            return Err(format!("{}: its data window lies outside the display window", part.display()));
        }
        let (x0, y0) = (x0 as usize, y0 as usize);
        for (k, ch) in layer.channel_data.list.iter().enumerate() {
            let values: Vec<f32> = match &ch.sample_data {
                FlatSamples::F32(v) => v.clone(),
                FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
                FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
            };
            for y in 0..size.1 {
                let dst = (y0 + y) * d.size.0 + x0;
                planes[k][dst..dst + size.0].copy_from_slice(&values[y * size.0..(y + 1) * size.0]);
            }
        }
        for y in 0..size.1 {
            for c in &mut cover[(y0 + y) * d.size.0 + x0..][..size.0] {
                *c = c.saturating_add(1);
            }
        }
    }
    report.overlapping = cover.iter().filter(|&&c| c > 1).count();
    report.uncovered = cover.iter().filter(|&&c| c == 0).count();
    let d = display.unwrap_or(IntegerBounds::zero());
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        names.iter().zip(planes).map(|(n, p)| AnyChannel::new(n.as_str(), FlatSamples::F32(p))).collect();
    let layer =
        Layer::new(d.size, LayerAttributes::default(), Encoding::FAST_LOSSLESS, AnyChannels::sort(channels));
    let image = Image::new(ImageAttributes::new(d), layer);
    let tmp = temp_path(out, 0)?;
    let result = image
        .write()
        .non_parallel()
        .to_file(&tmp)
        .map_err(|e| e.to_string())
        .and_then(|()| fs::rename(&tmp, out).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| format!("{}: cannot write: {e}", out.display()))?;
    Ok(report)
}

/// The 8-bit sRGB RGB bytes a PNG of the film shows.
///
/// Rows are converted in parallel (each row's bytes depend on its pixels alone): measured,
/// tetra's write phase 5.3 → 5.1 ms at 2 threads (median of 7); the deflate after it is serial.
pub fn png_bytes(film: &Film, png: &PngOptions) -> Result<Vec<u8>, String> {
    let scale = png.exposure.exp2();
    let table = srgb8_table();
    let code = |c: f32| table.code(png.tonemap.apply(c * scale));
    let spec = match &png.layer {
        None => None,
        Some(name) => Some(
            film.layers
                .iter()
                .find(|l| &l.name == name)
                .ok_or_else(|| format!("no layer \"{name}\" in this render (ask for it with --aov)"))?,
        ),
    };
    let channels = if png.alpha_background.is_some() { 4 } else { 3 };
    let width = film.width as usize;
    let mut out = vec![0u8; width * film.height as usize * channels];
    if out.is_empty() {
        return Ok(out);
    }
    if spec.is_none() && png.alpha_background.is_none() {
        // The beauty as RGB, the common case, straight through the film's rows. A pixel of the
        // same value as the one before it (the background, most of many images) takes that one's
        // codes, compared bit for bit. Measured, the write phase at 2 threads (interleaved
        // medians of 15): tetra 5.0 → 3.2 ms, teapot_12 4.7 → 3.9, mount 4.6 → 4.0, balls (no
        // background) 5.0 → 4.5, the default scene 6.0 → 4.5 (of 11); the same copy of codes in
        // the general loop below instead, with its per-pixel layer and alpha checks, gave back
        // half of it (tetra 3.0 → 3.5 ms).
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
            px[..3].copy_from_slice(&c.map(code));
        }
    };
    out.par_chunks_mut(width * channels).enumerate().for_each(|(y, bytes)| row(y, bytes));
    Ok(out)
}

fn write_png(film: &Film, path: &Path, png: &PngOptions) -> Result<(), String> {
    let bytes = png_bytes(film, png)?;
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let encoder = image::codecs::png::PngEncoder::new(BufWriter::new(file));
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
