//! Writing images: the only module that imports exr and image, and the only place where linear
//! HDR values become display values (PNG). Files are written to temporary files beside them and
//! renamed into place, so that a failed write never leaves a half-written or damaged file.

mod atomic;
mod exr;
mod png;

pub use atomic::{clean_stale_temps, write_bytes};
pub use exr::{merge_exr, MergeReport};
pub use png::{png_bytes, srgb8, srgb8_fast, PngOptions, Tonemap};

use crate::film::Film;
use atomic::temp_path;
use std::fs;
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
            Format::Exr => exr::write_exr(film, &tmp),
            Format::Png => png::write_png(film, &tmp, png),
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
