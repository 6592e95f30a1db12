//! Writing images: the only module that writes with exr and image (texture.rs only decodes),
//! and the only place where linear HDR values become display
//! values (PNG). Files are written to temporary files beside them and renamed into place, so that
//! a failed write never leaves a half-written or damaged file.

mod atomic;
mod exr;
mod png;

pub use atomic::clean_stale_temps;
pub use exr::{merge_exr, MergeReport};
pub use png::{png_bytes, png_file, srgb8, srgb8_fast, PngOptions};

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

/// Writes the film to every `(path, format)`: all of them or none (see [`Staged`]).
pub fn write_all(film: &Film, outputs: &[(PathBuf, Format)], png: &PngOptions) -> Result<(), String> {
    stage(film, outputs, png)?.commit()
}

/// Outputs written to temporary files beside their paths, not yet in place: [`Staged::commit`]
/// renames every one of them into place, and a `Staged` dropped uncommitted removes them, so
/// that a failure anywhere (a full disk, a folder that vanished) leaves every existing file as it
/// was.
pub struct Staged {
    /// (temporary file, final path).
    written: Vec<(PathBuf, PathBuf)>,
}

/// Nothing staged yet (`Staged::default()`): files added by [`Staged::add_bytes`].
impl Default for Staged {
    fn default() -> Staged {
        Staged { written: Vec::new() }
    }
}

/// Writes the film to a temporary file beside each of `outputs`.
pub fn stage(film: &Film, outputs: &[(PathBuf, Format)], png: &PngOptions) -> Result<Staged, String> {
    let mut staged = Staged { written: Vec::new() };
    for (path, format) in outputs {
        staged.add(path, |tmp| match format {
            Format::Exr => exr::write_exr(film, tmp),
            Format::Png => png::write_png(film, tmp, png),
        })?;
    }
    Ok(staged)
}

impl Staged {
    /// Adds a file of `bytes` at `path` (the statistics, say) to the outputs.
    pub fn add_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<(), String> {
        self.add(path, |tmp| fs::write(tmp, bytes).map_err(|e| e.to_string()))
    }

    fn add(&mut self, path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), String> {
        clean_stale_temps(path);
        let tmp = temp_path(path, self.written.len())?;
        if let Err(e) = write(&tmp) {
            let _ = fs::remove_file(&tmp);
            return Err(format!("{}: cannot write: {e}", path.display()));
        }
        self.written.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Renames every output into place.
    pub fn commit(mut self) -> Result<(), String> {
        for (tmp, path) in std::mem::take(&mut self.written) {
            if let Err(e) = fs::rename(&tmp, &path) {
                return Err(format!("{}: cannot write: {e}", path.display()));
            }
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.written {
            let _ = fs::remove_file(tmp);
        }
    }
}

/// Checks, before any work, that `path` can be written: not a folder, its folder there, and a
/// file can be made in it (made and removed at once).
pub fn check_writable(path: &Path) -> Result<(), String> {
    let say = |why: String| format!("{}: cannot write: {why}", path.display());
    if path.is_dir() {
        return Err(say("it is a folder".into()));
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(say(format!("there is no folder {}", dir.display())));
    }
    let probe = temp_path(path, usize::MAX)?;
    fs::OpenOptions::new().write(true).create_new(true).open(&probe).map_err(|e| say(e.to_string()))?;
    let _ = fs::remove_file(&probe);
    Ok(())
}
