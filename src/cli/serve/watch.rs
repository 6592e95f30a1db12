//! Watching the scene's folder: a change to the scene file or to a file it reads (or looked for
//! and did not find) asks for a new frame, after a short pause that gathers an editor's several
//! writes of one save into one change. Other files in the folder (a log the server writes
//! to, say) are not the scene's.

use super::live::Live;
use notify::{EventKind, RecursiveMode, Watcher};
use std::path::Path;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The pause after a change before the scene is read again: an editor's save is often a write,
/// a rename and a change of attributes, a few milliseconds apart.
const SETTLE: Duration = Duration::from_millis(40);

/// Starts watching `folder` (and everything below it); the watcher stops when dropped.
pub fn start(live: Arc<Live>, folder: &Path) -> Result<notify::RecommendedWatcher, String> {
    let (tx, rx) = mpsc::channel::<()>();
    let seen = live.clone();
    let mut watcher = notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
        let Ok(event) = res else { return };
        // Reading a file is an event too (the renderer's own reads): only changes count.
        if matches!(event.kind, EventKind::Access(_) | EventKind::Other) {
            return;
        }
        let state = seen.lock();
        let relevant = event.paths.iter().any(|p| state.watched.contains(p));
        drop(state);
        if relevant {
            let _ = tx.send(());
        }
    })
    .map_err(|e| format!("cannot watch {}: {e}", folder.display()))?;
    watcher
        .watch(folder, RecursiveMode::Recursive)
        .map_err(|e| format!("cannot watch {}: {e}", folder.display()))?;
    std::thread::spawn(move || {
        while rx.recv().is_ok() {
            let seen = Instant::now();
            std::thread::sleep(SETTLE);
            while rx.try_recv().is_ok() {}
            let mut state = live.lock();
            live.change_since(&mut state, seen);
        }
    });
    Ok(watcher)
}
