//! Showing a render's progress on stderr: the only indicatif importer.
//!
//! On a terminal, a bar with percentage, rays per second and ETA, redrawn in place. Anywhere else
//! (a log file, a batch job) a plain line every few seconds and never a carriage return, so logs
//! stay readable.

use glint::render::Progress;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A running progress display; `finish` stops it.
pub struct Reporter {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// How often the plain (non-terminal) line is printed.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

impl Reporter {
    /// Starts showing `progress` on stderr.
    pub fn start(progress: Arc<Progress>) -> Reporter {
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let terminal = std::io::stderr().is_terminal();
        let thread = std::thread::spawn(move || {
            // Nothing is shown until the render has said how much work there is: a bar of length
            // 0 reads 100%.
            while progress.total.load(Ordering::Relaxed) == 0 {
                if stop2.load(Ordering::Relaxed) {
                    return;
                }
                std::thread::park_timeout(Duration::from_millis(20));
            }
            // From the render's start, not this thread's first look: rays counted before that
            // look over the time since it made rates of thousands of Mrays/s.
            let t0 = *progress.started.get_or_init(Instant::now);
            let total = progress.total.load(Ordering::Relaxed);
            let rate = |p: &Progress| {
                p.rays.load(Ordering::Relaxed) as f64 / t0.elapsed().as_secs_f64().max(1e-9) / 1e6
            };
            // The time left from the share of rows done so far at the pace so far: the render
            // takes its rows spread over the image, so that share is a fair sample of the work
            // (taken top to bottom, the cheap sky made the estimate run short). indicatif's own
            // estimate follows the last few steps, with the same fault.
            let eta = |done: u64| {
                let frac = done as f64 / total as f64;
                (frac > 0.0).then(|| t0.elapsed().as_secs_f64() * (1.0 - frac) / frac)
            };
            let eta_words = |done: u64| eta(done).map_or("ETA -".to_string(), |s| format!("ETA {s:.0} s"));
            if terminal {
                let bar = indicatif::ProgressBar::new(total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg}")
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                while !stop2.load(Ordering::Relaxed) {
                    let done = progress.done.load(Ordering::Relaxed);
                    bar.set_position(done);
                    bar.set_message(format!("{:.2} Mrays/s, {}", rate(&progress), eta_words(done)));
                    std::thread::park_timeout(Duration::from_millis(100));
                }
                bar.finish_and_clear();
            } else {
                let mut last = Instant::now();
                while !stop2.load(Ordering::Relaxed) {
                    std::thread::park_timeout(Duration::from_millis(100));
                    if last.elapsed() < PLAIN_EVERY {
                        continue;
                    }
                    last = Instant::now();
                    let done = progress.done.load(Ordering::Relaxed);
                    eprintln!(
                        "glint: {:.0}% ({done} of {total} rows), {:.2} Mrays/s, {}",
                        done as f64 / total as f64 * 100.0,
                        rate(&progress),
                        eta_words(done)
                    );
                }
            }
        });
        Reporter { stop, thread: Some(thread) }
    }

    /// Stops the display (clearing the bar). The thread is woken, not waited for: a sleep of its
    /// 100 ms period here added 50 ms on average to every render.
    pub fn finish(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}
