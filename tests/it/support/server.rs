//! A `glint serve` started for a test on a free port, and an HTTP client for it.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

pub struct Server {
    pub child: Child,
    pub url: String,
    pub agent: ureq::Agent,
}

impl Server {
    /// `glint serve ARGS --port 0` in `dir`, once it has printed its address.
    pub fn start(dir: &Path, args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_glint"))
            .arg("serve")
            .args(args)
            .args(["--port", "0", "--quiet"])
            .current_dir(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start glint serve");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .trim_end_matches('/')
            .to_string();
        assert!(url.starts_with("http://127.0.0.1:"), "binds loopback by default: {url}");
        let config = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(60)))
            .build();
        Server { child, url, agent: ureq::Agent::new_with_config(config) }
    }

    pub fn addr(&self) -> String {
        self.url.trim_start_matches("http://").to_string()
    }

    /// GET: the status and the body.
    pub fn get(&self, path: &str) -> (u16, Vec<u8>) {
        let mut r = self.agent.get(&format!("{}{path}", self.url)).call().expect("GET");
        let status = r.status().as_u16();
        (status, r.body_mut().with_config().limit(1 << 30).read_to_vec().expect("body"))
    }

    pub fn get_text(&self, path: &str) -> (u16, String) {
        let (s, b) = self.get(path);
        (s, String::from_utf8(b).expect("UTF-8"))
    }

    pub fn post(&self, path: &str, body: &str) -> (u16, String) {
        let mut r = self.agent.post(&format!("{}{path}", self.url)).send(body).expect("POST");
        (r.status().as_u16(), r.body_mut().read_to_string().expect("body"))
    }

    /// The `/events` stream, its events (`(kind, data)`) sent down a channel as they come.
    pub fn events(&self) -> mpsc::Receiver<(String, String)> {
        let r = self.agent.get(&format!("{}/events", self.url)).call().expect("GET /events");
        assert_eq!(r.status().as_u16(), 200);
        let (tx, rx) = mpsc::channel();
        let reader = BufReader::new(r.into_body().into_reader());
        std::thread::spawn(move || {
            let (mut kind, mut data) = (String::new(), Vec::<String>::new());
            for line in reader.lines() {
                let Ok(line) = line else { return };
                if line.is_empty() {
                    if !kind.is_empty() && tx.send((std::mem::take(&mut kind), data.join("\n"))).is_err() {
                        return;
                    }
                    data.clear();
                } else if let Some(k) = line.strip_prefix("event: ") {
                    kind = k.to_string();
                } else if let Some(d) = line.strip_prefix("data: ") {
                    data.push(d.to_string());
                }
            }
        });
        rx
    }

    /// Sends SIGINT and waits for the exit.
    pub fn interrupt(mut self) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        Command::new("kill").args(["-INT", &pid]).status().expect("kill -INT");
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            assert!(t0.elapsed() < Duration::from_secs(20), "serve did not stop on SIGINT");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The next event of `kind` within `timeout`, skipping others.
pub fn next_event(rx: &mpsc::Receiver<(String, String)>, kind: &str, timeout: Duration) -> String {
    let t0 = Instant::now();
    loop {
        let left =
            timeout.checked_sub(t0.elapsed()).unwrap_or_else(|| panic!("no {kind} event in {timeout:?}"));
        match rx.recv_timeout(left) {
            Ok((k, d)) if k == kind => return d,
            Ok(_) => {}
            Err(e) => panic!("no {kind} event in {timeout:?}: {e}"),
        }
    }
}

/// The number of the next `frame` event after frame `after`.
pub fn frame_after(rx: &mpsc::Receiver<(String, String)>, after: u64, timeout: Duration) -> u64 {
    let t0 = Instant::now();
    loop {
        let left = timeout.checked_sub(t0.elapsed()).unwrap_or_else(|| panic!("no frame after {after}"));
        let data = next_event(rx, "frame", left);
        let v: serde_json::Value = serde_json::from_str(&data).expect("JSON");
        let n = v["frame"].as_u64().expect("a frame number");
        if n > after {
            return n;
        }
    }
}

/// The number of the frame the server shows now.
pub fn frame_now(s: &Server) -> u64 {
    let v: serde_json::Value = serde_json::from_slice(&s.get("/state").1).expect("JSON");
    v["frame"].as_u64().expect("frame")
}

/// `glint ARGS` in `dir`: its output, which must succeed.
pub fn glint(dir: &Path, args: &[&str]) -> Vec<u8> {
    let o =
        Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir).output().expect("run glint");
    assert!(o.status.success(), "glint {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

/// What `glint render ARGS -o x.png` writes.
pub fn render_png(dir: &Path, args: &[&str]) -> Vec<u8> {
    let out = dir.join("expected.png");
    let mut all: Vec<&str> = args.to_vec();
    let o = out.to_str().unwrap();
    all.extend(["-o", o, "--quiet"]);
    let mut cmd = vec!["render"];
    cmd.extend(all);
    glint(dir, &cmd);
    let bytes = std::fs::read(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    bytes
}

/// Reads what a raw request over TCP gets back (the status line and all), the connection
/// closed by the server or after `timeout`.
pub fn raw(addr: &str, request: &[u8], timeout: Duration) -> String {
    use std::io::Write;
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(timeout)).unwrap();
    let _ = s.write_all(request);
    let mut out = Vec::new();
    let mut buf = [0u8; 4096];
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        out.extend_from_slice(&buf[..n]);
        if out.windows(4).any(|w| w == b"\r\n\r\n") {
            break;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}
