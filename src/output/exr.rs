//! OpenEXR: the film's linear values as 32-bit float channels, a region render's data window
//! inside the full display window, and the merge of region files into one image.

use super::atomic::temp_path;
use crate::film::Film;
use std::fs;
use std::path::{Path, PathBuf};

pub(super) fn write_exr(film: &Film, path: &Path) -> Result<(), String> {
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
}

/// The full image as its parts are added: the first part's display window and channels, a plane
/// a channel, and how many parts cover each pixel.
#[derive(Default)]
struct Merged {
    display: Option<exr::meta::attribute::IntegerBounds>,
    names: Vec<String>,
    planes: Vec<Vec<f32>>,
    cover: Vec<u8>,
}

impl Merged {
    /// Reads region file `part` into the image, refusing a part of another image.
    fn add(&mut self, part: &Path) -> Result<(), String> {
        use exr::prelude::*;
        // A regular file only, by metadata (which opens nothing): a FIFO would block the read.
        match fs::metadata(part) {
            Ok(m) if m.is_file() => {}
            Ok(_) => {
                return Err(format!("{}: not a regular file: merge reads EXR files only", part.display()))
            }
            Err(e) => return Err(format!("{}: cannot read: {e}", part.display())),
        }
        // The header first: a part claiming an absurd size is refused before its pixels are read.
        let meta = exr::meta::MetaData::read_from_file(part, false)
            .map_err(|e| format!("{}: cannot read: {e}", part.display()))?;
        let Some(h) = meta.headers.first() else { return Err(format!("{}: no image in it", part.display())) };
        let full = h.shared_attributes.display_window.size;
        let full_pixels = full.0 as u64 * full.1 as u64;
        if full_pixels > crate::limits::MAX_PIXELS {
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
        match self.display {
            None => {
                self.display = Some(d);
                self.names = these.clone();
                self.planes = vec![vec![0.0; d.size.0 * d.size.1]; self.names.len()];
                self.cover = vec![0; d.size.0 * d.size.1];
            }
            Some(d0) if d0 != d => {
                return Err(format!(
                    "{}: a part of another image: its display window is {}, the first part's {}",
                    part.display(),
                    window_words(d),
                    window_words(d0)
                ))
            }
            Some(_) if these != self.names => {
                return Err(format!(
                    "{}: a part of another image: its channels are {}, the first part's {}",
                    part.display(),
                    these.join(", "),
                    self.names.join(", ")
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
                self.planes[k][dst..dst + size.0].copy_from_slice(&values[y * size.0..(y + 1) * size.0]);
            }
        }
        for y in 0..size.1 {
            for c in &mut self.cover[(y0 + y) * d.size.0 + x0..][..size.0] {
                *c = c.saturating_add(1);
            }
        }
        Ok(())
    }
}

/// Assembles region EXRs (as `--crop` and `--tile` write them) into one full image at `out`.
/// Parts of different images (another display window or other channels) are refused, and so is
/// a set of parts that leaves a pixel uncovered: nothing is written then, as a failed render
/// writes nothing.
pub fn merge_exr(parts: &[PathBuf], out: &Path) -> Result<MergeReport, String> {
    use exr::prelude::*;
    if parts.is_empty() {
        return Err("merge: no parts given".into());
    }
    let mut merged = Merged::default();
    for part in parts {
        merged.add(part)?;
    }
    let Merged { display, names, planes, cover } = merged;
    let d = display.unwrap_or(IntegerBounds::zero());
    let uncovered = cover.iter().filter(|&&c| c == 0).count();
    if uncovered > 0 {
        let first = cover.iter().position(|&c| c == 0).unwrap_or(0);
        return Err(format!(
            "{}: not written: {uncovered} pixel(s) covered by no part (the first at {},{}); give every part",
            out.display(),
            first % d.size.0.max(1),
            first / d.size.0.max(1)
        ));
    }
    let report = MergeReport {
        width: d.size.0,
        height: d.size.1,
        overlapping: cover.iter().filter(|&&c| c > 1).count(),
    };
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

/// A display window in words: "0,0 to 100x120" (its corner, then its size).
fn window_words(w: exr::meta::attribute::IntegerBounds) -> String {
    format!("{},{} to {}x{}", w.position.0, w.position.1, w.size.0, w.size.1)
}
