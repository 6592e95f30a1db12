//! Writing images: the only module that imports exr and image, and the only place where linear
//! HDR values become display values (PNG). Files are written to temporary files beside them and
//! renamed into place, so that a failed write never leaves a half-written or damaged file.

use crate::film::Film;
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

/// Writes the film to `path` in `format`.
pub fn write(film: &Film, path: &Path, format: Format) -> Result<(), String> {
    write_all(film, &[(path.to_path_buf(), format)])
}

/// Writes the film to every `(path, format)`: all of them or none. Each is written to a temporary
/// file beside it first; only when every one has been written are they renamed into place, so a
/// failure (a full disk, a missing folder) leaves every existing file as it was.
pub fn write_all(film: &Film, outputs: &[(PathBuf, Format)]) -> Result<(), String> {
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
            Format::Png => write_png(film, &tmp),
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
fn temp_path(path: &Path, index: usize) -> Result<PathBuf, String> {
    let name = path.file_name().ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".glint-{}-{index}.tmp", std::process::id()));
    Ok(dir.join(tmp_name))
}

fn write_exr(film: &Film, path: &Path) -> Result<(), String> {
    use exr::prelude::*;
    let w = film.width as usize;
    let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
        let p = film.pixels[y * w + x];
        (p[0], p[1], p[2], p[3])
    });
    // Compressed on one thread: exr's parallel writer stores blocks in the order they finish, so
    // the bytes of the file would depend on the thread schedule (seen: files differing at byte 417
    // between --threads 1 and 2 with identical pixels). One thread keeps files bit-for-bit equal.
    Image::from_channels((w, film.height as usize), channels)
        .write()
        .non_parallel()
        .to_file(path)
        .map_err(|e| e.to_string())
}

fn write_png(film: &Film, path: &Path) -> Result<(), String> {
    let bytes: Vec<u8> = film.pixels.iter().flat_map(|p| [srgb8(p[0]), srgb8(p[1]), srgb8(p[2])]).collect();
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let encoder = image::codecs::png::PngEncoder::new(BufWriter::new(file));
    image::ImageEncoder::write_image(encoder, &bytes, film.width, film.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())
}
