//! Files written whole or not at all: each to a hidden temporary name beside it, renamed into
//! place once written; what a killed writer left behind is removed by the next one.

use std::fs;
use std::path::{Path, PathBuf};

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

pub(super) fn temp_path(path: &Path, index: usize) -> Result<PathBuf, String> {
    let name = path.file_name().ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let dir = temp_dir_of(path);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".glint-{}-{index}.tmp", std::process::id()));
    Ok(dir.join(tmp_name))
}
