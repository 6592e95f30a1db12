//! What the server's threads share: the overrides, the last complete frame, the scene it came
//! from, the load error, and the stream of events; one lock and one condition variable.

use glint::film::Film;
use glint::render::Progress;
use glint::scene::{RenderSettings, Scene};
use std::collections::{BTreeSet, HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A complete render and the PNG files made of it so far, by layer (`None`: the default).
pub struct Frame {
    pub number: u64,
    pub film: Arc<Film>,
    pub pngs: Mutex<HashMap<Option<String>, Arc<Vec<u8>>>>,
}

/// A scene ready to render, and how: the command line's settings over the file's.
pub type Ready = (Scene, RenderSettings);

/// A scene read with the overrides: the scene ready to render, or why it does not load.
pub struct Attempt {
    pub scene: Result<Ready, String>,
    /// Every file it read or looked for (found or not): a change to one of them is a change of
    /// the scene, or may mend it.
    pub files: Vec<PathBuf>,
}

/// Loads the scene with the given overrides (`PATH=VALUE` lines, as `--set` takes them), set up
/// as `glint render` with the server's options would render it; the error as the CLI prints it.
pub type Loader = dyn Fn(&[String]) -> Attempt + Send + Sync;

/// One event of the `/events` stream.
#[derive(Clone, Debug)]
pub struct Event {
    pub id: u64,
    pub kind: &'static str,
    pub data: String,
}

/// How many events are kept for streams that fall behind.
const KEPT_EVENTS: usize = 256;

#[derive(Default)]
pub struct State {
    /// The overrides, one `PATH=VALUE` a line, as `--set` takes them.
    pub sets: Vec<String>,
    /// Bumped by every change (a file, `/set`); the renderer works towards the latest.
    pub wanted: u64,
    /// A scene `/set` loaded already for generation `wanted`, so the renderer need not.
    pub handed: Option<(u64, Ready)>,
    /// The render in flight, to cancel when something changes.
    pub progress: Option<Arc<Progress>>,
    pub frame: Option<Arc<Frame>>,
    pub frames: u64,
    /// The preview of the render in flight (or last done), a PNG file.
    pub preview: Option<Arc<Vec<u8>>>,
    /// The latest scene that loaded (`/explain` traces it).
    pub scene: Option<Arc<Ready>>,
    /// Why the scene does not load now, as the CLI would print it.
    pub error: Option<String>,
    /// The files to watch (canonical): the scene file and every file any attempt asked for.
    pub watched: BTreeSet<PathBuf>,
    pub events: VecDeque<Event>,
    pub next_event: u64,
    /// When the latest change was asked for (for the timing of its frame).
    pub changed_at: Option<Instant>,
    pub stopping: bool,
}

/// The shared state and its signal.
#[derive(Default)]
pub struct Live {
    state: Mutex<State>,
    signal: Condvar,
}

impl Live {
    pub fn lock(&self) -> MutexGuard<'_, State> {
        // A thread that panicked holding the lock left the state whole (every change is one
        // assignment): carry on with it.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits for a change (or `timeout`), the lock given back on return.
    pub fn wait<'a>(&self, guard: MutexGuard<'a, State>, timeout: Duration) -> MutexGuard<'a, State> {
        match self.signal.wait_timeout(guard, timeout) {
            Ok((g, _)) => g,
            Err(e) => e.into_inner().0,
        }
    }

    pub fn notify(&self) {
        self.signal.notify_all();
    }

    /// Something changed: a new generation is wanted, the render in flight is cancelled.
    pub fn change(&self, state: &mut State) {
        self.change_since(state, Instant::now());
    }

    /// [`Live::change`] of a change first seen at `since`.
    pub fn change_since(&self, state: &mut State, since: Instant) {
        state.wanted += 1;
        state.changed_at = Some(since);
        if let Some(p) = &state.progress {
            p.cancel.store(true, Ordering::Relaxed);
        }
        self.notify();
    }

    /// Adds an event to the stream.
    pub fn event(&self, state: &mut State, kind: &'static str, data: String) {
        state.events.push_back(Event { id: state.next_event, kind, data });
        state.next_event += 1;
        while state.events.len() > KEPT_EVENTS {
            state.events.pop_front();
        }
        self.notify();
    }
}

impl State {
    /// Watches the scene file and `files` from now on, as the watcher reports them: canonical,
    /// a missing file by its canonical folder.
    pub fn watch(&mut self, scene: Option<&Path>, files: &[PathBuf]) {
        self.watched.extend(scene.into_iter().chain(files.iter().map(PathBuf::as_path)).map(canonical));
    }
}

fn canonical(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    match (p.parent().filter(|d| !d.as_os_str().is_empty()), p.file_name()) {
        (Some(dir), Some(name)) => dir.canonicalize().map_or(p.to_path_buf(), |d| d.join(name)),
        (None, Some(name)) => std::env::current_dir().map_or(p.to_path_buf(), |d| d.join(name)),
        _ => p.to_path_buf(),
    }
}
