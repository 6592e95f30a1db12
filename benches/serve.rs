//! `glint serve`'s answer to an edit: the time from writing the scene file to the `preview` and
//! the `frame` event on a client's `/events` stream, and to the new PNG in hand, over a run of
//! edits of the default scene at 640 × 480 (a light's intensity, back and forth); medians and
//! ranges. The server runs as a process of its own, as a user runs it. Between edits, `glint
//! render` of the same file reports its render phase: what the frame cannot be faster than, on
//! the machine as it is that minute.
//!
//! `cargo bench --bench serve` (`-- --edits N`, default 15).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "common/mod.rs"]
mod common;
use common::repo;

fn get(addr: &str, path: &str) -> Vec<u8> {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").as_bytes()).expect("write");
    let mut out = Vec::new();
    s.read_to_end(&mut out).expect("read");
    out
}

fn summary(name: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    println!(
        "{name}: median {:.3} s, range {:.3}-{:.3} s ({} edits)",
        v[v.len() / 2],
        v[0],
        v[v.len() - 1],
        v.len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let edits: usize =
        args.iter().position(|a| a == "--edits").and_then(|i| args.get(i + 1)?.parse().ok()).unwrap_or(15);
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = dir.path().join("whitted.toml");
    let text = std::fs::read_to_string(repo("scenes/whitted.toml")).expect("the default scene");
    std::fs::write(&scene, &text).expect("write the scene");
    let mut child = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["serve", "whitted.toml", "--port", "0", "--quiet"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start glint serve");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout")).read_line(&mut line).expect("its address");
    let addr =
        line.split("http://").nth(1).and_then(|r| r.split('/').next()).expect("an address").to_string();
    get(&addr, "/image.png");
    let mut events = TcpStream::connect(&addr).expect("connect");
    events.write_all(b"GET /events HTTP/1.1\r\nHost: x\r\n\r\n").expect("write");
    let mut events = BufReader::new(events);
    let mut wait_for = |kind: &str| loop {
        let mut l = String::new();
        events.read_line(&mut l).expect("an event");
        if l.trim_end() == format!("event: {kind}") {
            return;
        }
    };
    let (mut preview, mut frame, mut png, mut render) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let stats = dir.path().join("stats.json");
    for k in 0..edits {
        let v = if k % 2 == 0 { "0.5" } else { "0.35" };
        let edited = text.replace("intensity = [0.35, 0.35, 0.35]", &format!("intensity = [{v}, {v}, {v}]"));
        let t0 = Instant::now();
        std::fs::write(&scene, edited).expect("edit");
        wait_for("preview");
        preview.push(t0.elapsed().as_secs_f64());
        wait_for("frame");
        frame.push(t0.elapsed().as_secs_f64());
        get(&addr, "/image.png");
        png.push(t0.elapsed().as_secs_f64());
        std::thread::sleep(Duration::from_millis(100));
        let out = dir.path().join("render.png");
        let status = Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(["render", "whitted.toml", "--quiet", "-o"])
            .arg(&out)
            .arg("--stats-json")
            .arg(&stats)
            .current_dir(dir.path())
            .status()
            .expect("glint render");
        assert!(status.success());
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats")).expect("JSON");
        render.push(json["seconds"]["render"].as_f64().expect("the render phase"));
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = child.kill();
    let _ = child.wait();
    summary("edit to preview event", preview);
    summary("edit to frame event", frame);
    summary("edit to the new PNG received", png);
    summary("glint render's render phase, same scene, between the edits", render);
}
