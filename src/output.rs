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
}

/// Writes the film to `path` in `format`, PNG with default display options.
pub fn write(film: &Film, path: &Path, format: Format) -> Result<(), String> {
    write_all(film, &[(path.to_path_buf(), format)], &PngOptions::default())
}

/// Writes the film to every `(path, format)`: all of them or none. Each is written to a temporary
/// file beside it first; only when every one has been written are they renamed into place, so a
/// failure (a full disk, a missing folder) leaves every existing file as it was.
pub fn write_all(film: &Film, outputs: &[(PathBuf, Format)], png: &PngOptions) -> Result<(), String> {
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
    let (w, h) = (film.width as usize, film.height as usize);
    // Compressed on one thread: exr's parallel writer stores blocks in the order they finish, so
    // the bytes of the file would depend on the thread schedule (seen: files differing at byte 417
    // between --threads 1 and 2 with identical pixels). One thread keeps files bit-for-bit equal.
    if film.layers.is_empty() {
        let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
            let p = film.pixels[y * w + x];
            (p[0], p[1], p[2], p[3])
        });
        return Image::from_channels((w, h), channels)
            .write()
            .non_parallel()
            .to_file(path)
            .map_err(|e| e.to_string());
    }
    // Beauty and layers in one part, channels looked up by name and sorted as EXR requires.
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = film
        .channel_names()
        .into_iter()
        .map(|name| {
            let plane = film.channel(&name).unwrap_or_default();
            AnyChannel::new(name.as_str(), FlatSamples::F32(plane))
        })
        .collect();
    let layer =
        Layer::new((w, h), LayerAttributes::default(), Encoding::FAST_LOSSLESS, AnyChannels::sort(channels));
    Image::from_layer(layer).write().non_parallel().to_file(path).map_err(|e| e.to_string())
}

/// The 8-bit sRGB RGB bytes a PNG of the film shows.
pub fn png_bytes(film: &Film, png: &PngOptions) -> Result<Vec<u8>, String> {
    let scale = png.exposure.exp2();
    let code = |c: f32| srgb8(png.tonemap.apply(c * scale));
    let Some(name) = &png.layer else {
        return Ok(film.pixels.iter().flat_map(|p| [code(p[0]), code(p[1]), code(p[2])]).collect());
    };
    let spec = film
        .layers
        .iter()
        .find(|l| &l.name == name)
        .ok_or_else(|| format!("no layer \"{name}\" in this render (ask for it with --aov)"))?;
    let normal = spec.name == "N";
    let mut out = Vec::with_capacity(film.pixels.len() * 3);
    for y in 0..film.height {
        for x in 0..film.width {
            let v = film.layer(name, x, y).unwrap_or(&[]);
            let get = |k: usize| {
                let c = v.get(k.min(v.len().saturating_sub(1))).copied().unwrap_or(0.0);
                if normal {
                    0.5 * c + 0.5
                } else {
                    c
                }
            };
            out.extend([code(get(0)), code(get(1)), code(get(2))]);
        }
    }
    Ok(out)
}

fn write_png(film: &Film, path: &Path, png: &PngOptions) -> Result<(), String> {
    let bytes = png_bytes(film, png)?;
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let encoder = image::codecs::png::PngEncoder::new(BufWriter::new(file));
    image::ImageEncoder::write_image(encoder, &bytes, film.width, film.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())
}
