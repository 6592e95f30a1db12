//! The render loop of `glint serve`: the scene loaded with the overrides whenever something
//! changed, a coarse preview, then the full render, each frame published with its event. A
//! change cancels the render in flight, which then starts over from the latest.

use super::live::Ready;
use super::live::{Frame, Live, Loader};
use glint::output::{png_file, PngOptions};
use glint::render::{self, Progress};
use glint::scene::{RenderSettings, Sampling};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The preview is the image this many times smaller each way, one ray a pixel.
const PREVIEW_SHRINK: u32 = 8;

pub struct Renderer {
    pub live: Arc<Live>,
    pub load: Arc<Loader>,
    pub png: PngOptions,
    pub alpha: bool,
    pub threads: Option<usize>,
    pub quiet: bool,
    pub scene_path: Option<PathBuf>,
}

impl Renderer {
    /// Runs until the server stops.
    pub fn run(self) {
        let pool = match render::pool(self.threads) {
            Ok(p) => p,
            Err(e) => {
                let mut state = self.live.lock();
                state.error = Some(format!("glint: {e}"));
                self.live.event(&mut state, "error", format!("glint: {e}"));
                return;
            }
        };
        let mut done = 0;
        loop {
            let (generation, sets, handed) = {
                let mut state = self.live.lock();
                while !state.stopping && state.wanted == done {
                    state = self.live.wait(state, std::time::Duration::from_secs(60));
                }
                if state.stopping {
                    return;
                }
                let handed = state.handed.take().filter(|(g, _)| *g == state.wanted).map(|(_, l)| l);
                (state.wanted, state.sets.clone(), handed)
            };
            let t0 = Instant::now();
            let loaded = match handed {
                Some(scene) => Ok(scene),
                None => {
                    let attempt = (self.load)(&sets);
                    self.live.lock().watch(self.scene_path.as_deref(), &attempt.files);
                    attempt.scene
                }
            };
            let scene = match loaded {
                Ok(s) => s,
                Err(msg) => {
                    let msg = glint::names::shortened(&msg);
                    let mut state = self.live.lock();
                    if state.wanted == generation {
                        if !self.quiet {
                            eprintln!("{msg}");
                        }
                        state.error = Some(msg.clone());
                        self.live.event(&mut state, "error", msg);
                        done = generation;
                    }
                    continue;
                }
            };
            let load_time = t0.elapsed();
            if pool.install(|| self.frame(generation, scene, load_time)) {
                done = generation;
            }
        }
    }

    /// Renders one generation: preview, then the full image; false where a change cancelled it.
    fn frame(&self, generation: u64, ready: Ready, load_time: std::time::Duration) -> bool {
        let (scene, settings) = &ready;
        let progress = {
            let mut state = self.live.lock();
            if state.wanted != generation {
                return false;
            }
            state.error = None;
            let p = Arc::new(Progress::default());
            state.progress = Some(p.clone());
            p
        };
        let mut png = self.png.clone();
        if self.alpha {
            png.alpha_background = Some(scene.background);
        }
        let t1 = Instant::now();
        if let Some(preview) = preview_settings(settings) {
            let result = render::render(scene, &preview, Some(&progress));
            let bytes = result
                .ok()
                .and_then(|(film, _)| png_file(&film, &PngOptions { layer: None, ..png.clone() }).ok());
            let mut state = self.live.lock();
            if progress.cancel.load(Ordering::Relaxed) || state.wanted != generation {
                return false;
            }
            if let Some(b) = bytes {
                state.preview = Some(Arc::new(b));
                let data = format!("{{\"frame\": {}}}", state.frames + 1);
                self.live.event(&mut state, "preview", data);
            }
        }
        let preview_time = t1.elapsed();
        let ready = Arc::new(ready);
        let progress = {
            let mut state = self.live.lock();
            state.scene = Some(ready.clone());
            let p = Arc::new(Progress::default());
            state.progress = Some(p.clone());
            p
        };
        let t2 = Instant::now();
        let result = render::render(&ready.0, &ready.1, Some(&progress));
        let render_time = t2.elapsed();
        let (film, counts) = match result {
            Ok(r) => r,
            Err(render::RenderError::Cancelled(_)) => return false,
            Err(e) => {
                let mut state = self.live.lock();
                let msg = format!("glint: {e}");
                state.error = Some(msg.clone());
                self.live.event(&mut state, "error", msg);
                return true;
            }
        };
        if progress.cancel.load(Ordering::Relaxed) {
            return false;
        }
        // The default layer's PNG at once: it is what the page asks for first.
        let first = png_file(&film, &png).ok().map(Arc::new);
        let mut state = self.live.lock();
        if state.wanted != generation {
            return false;
        }
        state.frames += 1;
        let number = state.frames;
        let pngs = first.into_iter().map(|b| (None, b)).collect();
        state.frame = Some(Arc::new(Frame { number, film: Arc::new(film), pngs: Mutex::new(pngs) }));
        state.progress = None;
        let since = state.changed_at.map(|t| t.elapsed());
        self.live.event(&mut state, "frame", format!("{{\"frame\": {number}}}"));
        drop(state);
        if !self.quiet {
            let since =
                since.map_or(String::new(), |s| format!(", {:.3} s after the change", s.as_secs_f64()));
            eprintln!(
                "glint: frame {number}: load {:.3} s, preview {:.3} s, render {:.3} s ({:.2} Mrays/s){since}",
                load_time.as_secs_f64(),
                preview_time.as_secs_f64(),
                render_time.as_secs_f64(),
                counts.total() as f64 / render_time.as_secs_f64().max(1e-9) / 1e6
            );
        }
        true
    }
}

/// The preview's image settings: a smaller image, one ray a pixel, no layers; `None` where the
/// image is small enough to need none.
fn preview_settings(img: &RenderSettings) -> Option<RenderSettings> {
    if img.width as u64 * img.height as u64 <= 256 * 256 {
        return None;
    }
    let shrink = |n: u32| n.div_ceil(PREVIEW_SHRINK).max(1);
    Some(RenderSettings {
        width: shrink(img.width),
        height: shrink(img.height),
        samples: 1,
        sampling: Sampling::Centre,
        layers: Default::default(),
        window: None,
        ..*img
    })
}
