//! The server itself: the listener, the renderer and watcher started, a thread a connection,
//! Ctrl-C.

use super::http;
use super::live::{Live, Loader};
use super::renderer::Renderer;
use super::routes::Routes;
use super::watch;
use glint::output::PngOptions;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// How to serve.
pub struct Config {
    pub addr: SocketAddr,
    /// The scene file, watched with its folder (`None`: the built-in scene, never changing).
    pub scene: Option<PathBuf>,
    /// The overrides to start with (the command line's `--set`).
    pub sets: Vec<String>,
    pub threads: Option<usize>,
    /// How PNGs show the film (the command line's `--exposure`, `--tonemap`, `--layer`).
    pub png: PngOptions,
    /// PNGs with alpha (`--alpha`).
    pub alpha: bool,
    pub quiet: bool,
    pub load: Box<Loader>,
}

/// The most requests answered at once; one more is told 503 (busy).
const MAX_REQUESTS: usize = 512;

/// Serves until Ctrl-C (or SIGTERM); prints the address it listens on first.
pub fn run(config: Config) -> Result<(), String> {
    let listener = std::net::TcpListener::bind(config.addr)
        .map_err(|e| format!("glint: cannot listen on {}: {e}", config.addr))?;
    let addr = listener.local_addr().unwrap_or(config.addr);
    let live = Arc::new(Live::default());
    {
        let mut state = live.lock();
        state.sets = config.sets.clone();
        live.change(&mut state);
    }
    let load: Arc<Loader> = Arc::from(config.load);
    let toml = config
        .scene
        .as_deref()
        .is_none_or(|p| glint::scene::Format::of(p) == Some(glint::scene::Format::Toml));
    let _watcher = match &config.scene {
        Some(p) => {
            let folder =
                p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
            let folder = folder.canonicalize().map_err(|e| format!("glint: {}: {e}", folder.display()))?;
            Some(watch::start(live.clone(), &folder).map_err(|e| format!("glint: {e}"))?)
        }
        None => None,
    };
    let renderer = Renderer {
        live: live.clone(),
        load: load.clone(),
        png: config.png.clone(),
        alpha: config.alpha,
        threads: config.threads,
        quiet: config.quiet,
        scene_path: config.scene.clone(),
    };
    std::thread::spawn(move || renderer.run());
    let stop = live.clone();
    // Ctrl-C or SIGTERM: the streams are told to end, and the listener is woken by a connection
    // of its own so that the accept loop sees the flag. Setting the handler fails only where one
    // is set already; then signals act as usual.
    let _ = ctrlc::set_handler(move || {
        let mut state = stop.lock();
        state.stopping = true;
        stop.notify();
        drop(state);
        let _ = std::net::TcpStream::connect(addr);
    });
    let scene = config
        .scene
        .as_ref()
        .map_or(glint::scene::DEFAULT_SCENE_NAME.to_string(), |p| p.display().to_string());
    println!("glint: serving {scene} at http://{addr}/ (Ctrl-C to stop)");
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let routes = Arc::new(Routes {
        live: live.clone(),
        load,
        png: config.png,
        alpha: config.alpha,
        scene_path: config.scene,
        toml,
    });
    let busy = Arc::new(AtomicUsize::new(0));
    for stream in listener.incoming() {
        if live.lock().stopping {
            break;
        }
        // A failed accept (a connection reset before it was taken, no file descriptors left)
        // costs that connection only.
        let Ok(mut stream) = stream else { continue };
        if busy.fetch_add(1, Ordering::SeqCst) >= MAX_REQUESTS {
            busy.fetch_sub(1, Ordering::SeqCst);
            let _ = http::write_reply(
                &mut stream,
                &http::Reply::text(503, "busy: too many requests at once"),
                false,
            );
            continue;
        }
        let (routes, done) = (routes.clone(), busy.clone());
        let spawned = std::thread::Builder::new().name("glint-request".into()).spawn(move || {
            routes.handle(stream);
            done.fetch_sub(1, Ordering::SeqCst);
        });
        if spawned.is_err() {
            busy.fetch_sub(1, Ordering::SeqCst);
        }
    }
    Ok(())
}
