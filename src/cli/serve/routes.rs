//! The server's routes: the page, the image, a pixel's explanation, the event stream and the
//! overrides. Each request is answered on a thread of its own; whatever it asks, the answer is
//! a status and a body, never a panic, never a file beyond what the routes make.

use super::http::{query, read_request, write_reply, Reply, Request};
use super::live::{Live, Loader};
use glint::explain::explain;
use glint::output::{png_file, PngOptions};
use glint::scene::formats::toml::controls::{controls, Control};
use serde::Serialize;
use std::io::Write;
use std::net::TcpStream;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The page: HTML, CSS and script in one file, nothing fetched from elsewhere.
const PAGE: &str = include_str!("page.html");

/// How long `/image.png` waits for the first frame.
const FIRST_FRAME_WAIT: Duration = Duration::from_secs(600);
/// How often a quiet event stream says it is still there (and finds a closed connection).
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// The routes and the methods each takes.
const ROUTES: [(&str, &str); 9] = [
    ("/", "GET, HEAD"),
    ("/index.html", "GET, HEAD"),
    ("/image.png", "GET, HEAD"),
    ("/preview.png", "GET, HEAD"),
    ("/explain", "GET, HEAD"),
    ("/state", "GET, HEAD"),
    ("/set", "GET, HEAD, POST"),
    ("/events", "GET"),
    ("/favicon.ico", "GET, HEAD"),
];

/// What the routes need besides the shared state.
pub struct Routes {
    pub live: Arc<Live>,
    pub load: Arc<Loader>,
    pub png: PngOptions,
    pub alpha: bool,
    /// The scene file (`None`: the built-in scene).
    pub scene_path: Option<PathBuf>,
    pub toml: bool,
}

fn text(status: u16, body: impl Into<String>) -> Reply {
    Reply::text(status, body)
}

fn json(value: &impl Serialize) -> Reply {
    Reply::new(200, "application/json", serde_json::to_vec(value).unwrap_or_default())
}

impl Routes {
    /// Reads one request from the connection and answers it.
    pub fn handle(&self, mut stream: TcpStream) {
        let rq = match read_request(&mut stream) {
            Ok(rq) => rq,
            Err(Some(reply)) => {
                let _ = write_reply(&mut stream, &reply, false);
                return;
            }
            Err(None) => return,
        };
        let head_only = rq.method == "HEAD";
        let get = rq.method == "GET" || head_only;
        let reply = match (rq.path.as_str(), get) {
            ("/" | "/index.html", true) => Reply::new(200, "text/html; charset=utf-8", PAGE),
            ("/image.png", true) => self.image(&rq.query),
            ("/preview.png", true) => self.preview(),
            ("/explain", true) => self.explain(&rq.query),
            ("/state", true) => self.state(),
            ("/set", true) => text(200, self.live.lock().sets.join("\n")),
            ("/set", false) if rq.method == "POST" => self.set(&rq),
            ("/events", true) if !head_only => return self.events(stream),
            ("/favicon.ico", true) => Reply::new(204, "image/x-icon", Vec::new()),
            (path, _) => match ROUTES.iter().find(|(p, _)| *p == path) {
                Some((_, allow)) => {
                    text(405, format!("{} is not a method of {path}", rq.method)).with("Allow", *allow)
                }
                None => text(404, format!("no such page: {path}")),
            },
        };
        let _ = write_reply(&mut stream, &reply, head_only);
    }

    /// The last complete frame as PNG, waiting for the first.
    fn image(&self, q: &str) -> Reply {
        let frame = {
            let t0 = Instant::now();
            let mut state = self.live.lock();
            loop {
                if let Some(f) = &state.frame {
                    break f.clone();
                }
                if let Some(e) = &state.error {
                    return text(503, format!("no image yet: the scene does not load:\n{e}"));
                }
                if t0.elapsed() > FIRST_FRAME_WAIT || state.stopping {
                    return text(503, "no image yet");
                }
                state = self.live.wait(state, Duration::from_millis(500));
            }
        };
        let layer = match query(q, "layer") {
            Some(l) if l == "beauty" || l.is_empty() => None,
            Some(l) => Some(l),
            None => self.png.layer.clone(),
        };
        if let Some(name) = &layer {
            if !frame.film.layers.iter().any(|l| &l.name == name) {
                let have: Vec<&str> = frame.film.layers.iter().map(|l| l.name.as_str()).collect();
                return text(
                    404,
                    format!("no layer \"{name}\" in this render (it has: beauty {})", have.join(" ")),
                );
            }
        }
        let mut pngs = frame.pngs.lock().unwrap_or_else(|e| e.into_inner());
        let bytes = match pngs.get(&layer) {
            Some(b) => b.clone(),
            None => {
                let mut png = PngOptions { layer: layer.clone(), ..self.png.clone() };
                if self.alpha {
                    png.alpha_background = self.live.lock().scene.as_ref().map(|s| s.0.background);
                }
                match png_file(&frame.film, &png) {
                    Ok(b) => {
                        let b = Arc::new(b);
                        pngs.insert(layer, b.clone());
                        b
                    }
                    Err(e) => return text(500, e),
                }
            }
        };
        Reply::new(200, "image/png", bytes.as_slice()).with("X-Glint-Frame", frame.number.to_string())
    }

    fn preview(&self) -> Reply {
        match self.live.lock().preview.clone() {
            Some(b) => Reply::new(200, "image/png", b.as_slice()),
            None => text(404, "no preview yet"),
        }
    }

    /// `glint explain --json` for a pixel of the latest scene.
    fn explain(&self, q: &str) -> Reply {
        let number = |key: &str| -> Result<u32, String> {
            let v = query(q, key).ok_or_else(|| format!("give {key}: /explain?x=X&y=Y"))?;
            v.trim()
                .parse()
                .map_err(|_| format!("{key} = \"{}\" is not a whole number", glint::names::quote(&v)))
        };
        let (x, y) = match (number("x"), number("y")) {
            (Ok(x), Ok(y)) => (x, y),
            (Err(e), _) | (_, Err(e)) => return text(400, e),
        };
        let Some(scene) = self.live.lock().scene.clone() else {
            return text(503, "the scene has not loaded yet");
        };
        match explain(&scene.0, &scene.1, x, y) {
            Ok(e) => json(&e),
            Err(e) => text(400, format!("pixel {x},{y}: {e}")),
        }
    }

    /// What the page shows besides the image: the frame, the error, the layers, the controls.
    fn state(&self) -> Reply {
        #[derive(Serialize)]
        struct PageState<'a> {
            frame: u64,
            error: Option<String>,
            width: u32,
            height: u32,
            layers: Vec<String>,
            controls: Vec<Control>,
            sets: &'a [String],
            scene: String,
        }
        let state = self.live.lock();
        let (width, height) = state.frame.as_ref().map_or((0, 0), |f| f.film.display);
        let mut layers = vec!["beauty".to_string()];
        if let Some(f) = &state.frame {
            layers.extend(f.film.layers.iter().map(|l| l.name.clone()));
        }
        let controls = match (self.toml, &self.scene_path) {
            (false, _) => Vec::new(),
            (true, Some(p)) => std::fs::read_to_string(p)
                .ok()
                .and_then(|t| controls(&t, &p.display().to_string(), &state.sets).ok())
                .unwrap_or_default(),
            (true, None) => controls(glint::scene::DEFAULT_SCENE, "", &state.sets).unwrap_or_default(),
        };
        let scene = self
            .scene_path
            .as_ref()
            .map_or(glint::scene::DEFAULT_SCENE_NAME.to_string(), |p| p.display().to_string());
        json(&PageState {
            frame: state.frame.as_ref().map_or(0, |f| f.number),
            error: state.error.clone(),
            width,
            height,
            layers,
            controls,
            sets: &state.sets,
            scene,
        })
    }

    /// `POST /set`: the overrides replaced by the body's lines, if the scene loads with them.
    fn set(&self, rq: &Request) -> Reply {
        let Ok(body) = std::str::from_utf8(&rq.body) else { return text(400, "the body is not UTF-8 text") };
        let sets: Vec<String> = body
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        // Loaded here, so that a bad override is this request's answer; the renderer then takes
        // this scene rather than reading it again.
        let attempt = (self.load)(&sets);
        let mut state = self.live.lock();
        state.watch(self.scene_path.as_deref(), &attempt.files);
        let loaded = match attempt.scene {
            Ok(s) => s,
            Err(e) => return text(400, e),
        };
        state.sets = sets;
        self.live.change(&mut state);
        state.handed = Some((state.wanted, loaded));
        text(200, state.sets.join("\n"))
    }

    /// `GET /events`: Server-Sent Events, one `frame`, `preview` or `error` event each, until the
    /// client goes or the server stops.
    fn events(&self, mut w: TcpStream) {
        let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\n\r\nretry: 1000\n\n";
        if w.write_all(head.as_bytes()).and_then(|_| w.flush()).is_err() {
            return;
        }
        let mut next = self.live.lock().next_event;
        loop {
            let mut out = String::new();
            {
                let mut state = self.live.lock();
                let t0 = Instant::now();
                while !state.stopping && state.next_event == next && t0.elapsed() < KEEP_ALIVE {
                    state = self.live.wait(state, KEEP_ALIVE);
                }
                if state.stopping {
                    return;
                }
                for e in state.events.iter().filter(|e| e.id >= next) {
                    out.push_str(&format!("id: {}\nevent: {}\n", e.id, e.kind));
                    for line in e.data.lines() {
                        out.push_str(&format!("data: {line}\n"));
                    }
                    out.push('\n');
                }
                next = state.next_event;
            }
            if out.is_empty() {
                out.push_str(": still here\n\n");
            }
            if w.write_all(out.as_bytes()).and_then(|_| w.flush()).is_err() {
                return;
            }
        }
    }
}
