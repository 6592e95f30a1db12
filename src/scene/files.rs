//! Where the files a scene references (meshes, MTL libraries, textures) come from, and which of
//! them it may reach. One gate for every read, so that `--restrict-paths` cannot be bypassed by a
//! reader that forgot to ask, and so that tests and fuzz targets can serve files from memory.

use std::collections::{BTreeSet, HashMap};
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The largest referenced file read into memory whole (meshes, MTL): 4 GiB. A larger OBJ would
/// need far more memory than the machines glint runs on have (see `limits`), so it is refused
/// before a byte is read.
const MAX_FILE_BYTES: u64 = 4 << 30;

/// The gate for referenced files.
#[derive(Clone, Debug, Default)]
pub struct Files {
    /// `--restrict-paths`: the scene's folder, lexically normalised and canonical; every
    /// referenced file must lie inside both.
    root: Option<(PathBuf, PathBuf)>,
    /// Files served from memory instead of the disk, by path as resolved.
    memory: HashMap<PathBuf, Vec<u8>>,
    /// Only files in `memory` exist: the disk is never read (fuzzing).
    sealed: bool,
    /// Every path asked for, found or not, shared by clones: what must be watched to see the
    /// scene change (`glint serve`).
    asked: Arc<Mutex<BTreeSet<PathBuf>>>,
}

impl Files {
    /// Every referenced file must lie inside `folder` (the scene's own folder): absolute paths,
    /// `..` that climbs out of it and symbolic links that lead out of it are refused.
    pub fn restricted(folder: &Path) -> Result<Files, String> {
        let lexical = normalise(&absolute(folder));
        let canonical = folder
            .canonicalize()
            .map_err(|e| format!("cannot resolve the scene's folder {}: {e}", folder.display()))?;
        Ok(Files { root: Some((lexical, canonical)), ..Files::default() })
    }

    /// Files served from memory only (see [`Files::with_file`]); the disk is never read.
    pub fn memory_only() -> Files {
        Files { sealed: true, ..Files::default() }
    }

    /// Serves `bytes` as the file `path` (tests and fuzzing); the disk is not asked for it.
    pub fn with_file(mut self, path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) -> Files {
        self.memory.insert(normalise(&path.into()), bytes.into());
        self
    }

    /// Every path asked for through this gate or its clones, found or not, each once.
    pub fn asked(&self) -> Vec<PathBuf> {
        self.asked.lock().map(|a| a.iter().cloned().collect()).unwrap_or_default()
    }

    /// Checks that `written` (a path as the scene writes it), taken relative to `base`, may be
    /// read; returns the path to read. Without a restriction every path may.
    pub fn resolve(&self, base: &Path, written: &str) -> Result<PathBuf, String> {
        let path = base.join(written);
        let Some((lexical, canonical)) = &self.root else { return Ok(path) };
        if Path::new(written).is_absolute() || written.starts_with('/') || written.starts_with('\\') {
            return Err(format!("\"{written}\" is an absolute path, which --restrict-paths forbids"));
        }
        let normal = normalise(&absolute(&path));
        if !normal.starts_with(lexical) || normal.components().any(|c| c == Component::ParentDir) {
            return Err(format!(
                "\"{written}\" leads outside the scene's folder, which --restrict-paths forbids"
            ));
        }
        // The words stay inside; a symbolic link on the way may still lead out.
        if let Ok(real) = path.canonicalize() {
            if !real.starts_with(canonical) {
                return Err(format!(
                    "\"{written}\" leads outside the scene's folder through a symbolic link, which \
                     --restrict-paths forbids"
                ));
            }
        }
        Ok(path)
    }

    /// A file the user named on the command line (`--mtl`): it must exist as a regular file and,
    /// under `--restrict-paths`, lie inside the scene's folder.
    pub fn given(&self, path: &Path) -> Result<(), String> {
        if self.memory.contains_key(&normalise(path)) {
            return Ok(());
        }
        self.len(path).map_err(|e| format!("{}: {e}", path.display()))?;
        if let Some((_, canonical)) = &self.root {
            let real = path.canonicalize().map_err(|e| format!("{}: {e}", path.display()))?;
            if !real.starts_with(canonical) {
                return Err(format!(
                    "{} lies outside the scene's folder, which --restrict-paths forbids",
                    path.display()
                ));
            }
        }
        Ok(())
    }

    /// The bytes of `path`, from memory when served from there. On disk it must be a regular
    /// file (a FIFO or a device is refused before it is opened, so that it cannot block or run
    /// on), and no more than its size is read, nor more than [`MAX_FILE_BYTES`].
    pub fn read(&self, path: &Path) -> Result<Vec<u8>, String> {
        use std::io::Read;
        if let Some(b) = self.memory.get(&normalise(path)) {
            return Ok(b.clone());
        }
        let len = self.len(path)?;
        let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
        // The size was read before the open; a file that grows meanwhile is cut at one byte past
        // it, and refused.
        let mut bytes = Vec::with_capacity(len as usize);
        file.take(len + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
        if bytes.len() as u64 > len {
            return Err("the file grew while it was read".into());
        }
        Ok(bytes)
    }

    /// The size of `path` in bytes: a regular file's (what is not one is an error), at most
    /// [`MAX_FILE_BYTES`].
    pub fn len(&self, path: &Path) -> Result<u64, String> {
        if let Ok(mut asked) = self.asked.lock() {
            if !asked.contains(path) {
                asked.insert(path.to_path_buf());
            }
        }
        match self.memory.get(&normalise(path)) {
            Some(b) => Ok(b.len() as u64),
            None if self.sealed => Err("no such file (files are served from memory)".into()),
            None => {
                // `metadata` follows links but opens nothing, so a FIFO cannot block here.
                let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
                if !meta.is_file() {
                    let what = if meta.is_dir() {
                        "a folder"
                    } else {
                        "not a regular file (a device, a FIFO or a socket)"
                    };
                    return Err(format!("{what}: glint reads regular files only"));
                }
                if meta.len() > MAX_FILE_BYTES {
                    return Err(format!(
                        "{} bytes is more than the {MAX_FILE_BYTES} bytes glint reads",
                        meta.len()
                    ));
                }
                Ok(meta.len())
            }
        }
    }

    /// The text of `path`, which must be UTF-8 (a leading byte-order mark is dropped).
    pub fn read_text(&self, path: &Path) -> Result<String, String> {
        let bytes = self.read(path)?;
        let mut text = String::from_utf8(bytes).map_err(|e| {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let col = good.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
            format!("line {line}, byte {col}: not UTF-8 text")
        })?;
        if text.starts_with('\u{feff}') {
            text.drain(..3);
        }
        Ok(text)
    }
}

/// `path` made absolute against the working directory (as it stands, unresolved).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// `path` with `.` removed and each `..` cancelling the component before it (without asking the
/// file system); a `..` with nothing left to cancel stays.
fn normalise(path: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalise_cancels_parents() {
        assert_eq!(normalise(Path::new("a/./b/../c")), PathBuf::from("a/c"));
        assert_eq!(normalise(Path::new("a/../../c")), PathBuf::from("../c"));
        assert_eq!(normalise(Path::new("/a/../../c")), PathBuf::from("/c"));
    }

    #[test]
    fn restriction_refuses_escapes_and_allows_inside() {
        let dir = std::env::temp_dir();
        let f = Files::restricted(&dir).unwrap();
        assert!(f.resolve(&dir, "m/x.obj").is_ok());
        assert!(f.resolve(&dir.join("m"), "../t.png").is_ok());
        assert!(f.resolve(&dir, "../x.obj").is_err());
        assert!(f.resolve(&dir, "/etc/passwd").is_err());
        assert!(f.resolve(&dir, "m/../../x.obj").is_err());
    }
}
