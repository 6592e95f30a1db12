//! `glint serve` over HTTP, against a server on a free port: its image is `glint render`'s, an
//! edit of the scene gives a frame event and the new image, a broken edit an error event and
//! the old image, `/set` and `/explain` answer as `--set` and `glint explain` do, bad requests
//! get 4xx while everything else keeps being served, Ctrl-C exits 0.

use crate::server;

use server::{frame_after, frame_now, glint, next_event, raw, render_png, Server};
use std::path::Path;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(30);

/// A small copy of the default scene in a folder of its own.
fn scene_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/whitted.toml").unwrap();
    let text = text.replace("width = 640", "width = 160").replace("height = 480", "height = 120");
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    dir
}

fn edit(dir: &Path, from: &str, to: &str) {
    let p = dir.join("s.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(from), "{from} in the scene");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn the_image_is_what_render_writes_and_follows_edits() {
    let dir = scene_dir();
    let d = dir.path();
    let s = Server::start(d, &["s.toml", "--aov", "diffuse"]);
    let events = s.events();
    // Asked before the first frame is done, it waits for it.
    let (status, first) = s.get("/image.png");
    assert_eq!(status, 200);
    assert_eq!(first, render_png(d, &["s.toml", "--aov", "diffuse"]));
    let (status, diffuse) = s.get("/image.png?layer=diffuse");
    assert_eq!(status, 200);
    assert_eq!(diffuse, render_png(d, &["s.toml", "--layer", "diffuse"]));
    assert_ne!(diffuse, first);
    assert_eq!(s.get("/image.png?layer=specular").0, 404);
    assert_eq!(s.get("/image.png?layer=nonsense").0, 404);

    let shown = frame_now(&s);
    edit(d, "intensity = [0.35, 0.35, 0.35]", "intensity = [0.8, 0.2, 0.2]");
    let shown = frame_after(&events, shown, WAIT);
    let (_, edited) = s.get("/image.png");
    assert_eq!(edited, render_png(d, &["s.toml", "--aov", "diffuse"]));
    assert_ne!(edited, first);

    // A broken edit: an error event with the CLI's located message; the image stays.
    edit(d, "radius = 0.9", "radius = -0.9");
    let error = next_event(&events, "error", WAIT);
    assert!(error.starts_with("s.toml:") && error.contains("radius must be positive"), "{error}");
    let (status, kept) = s.get("/image.png");
    assert_eq!((status, &kept), (200, &edited));
    let state: serde_json::Value = serde_json::from_slice(&s.get("/state").1).unwrap();
    assert!(state["error"].as_str().unwrap().contains("radius must be positive"));

    // Mended, it renders again.
    edit(d, "radius = -0.9", "radius = 0.9");
    frame_after(&events, shown, WAIT);
    assert_eq!(s.get("/image.png").1, edited);
}

#[test]
fn set_replaces_the_overrides_and_locates_bad_ones() {
    let dir = scene_dir();
    let d = dir.path();
    let s = Server::start(d, &["s.toml", "--set", "material.glass.n=50"]);
    assert_eq!(s.get_text("/set"), (200, "material.glass.n=50\n".to_string()));
    let events = s.events();
    s.get("/image.png");
    let shown = frame_now(&s);
    let lines = "material.mirror.kr=0.3\n\n# a comment\npoint_light.1.intensity=[0.9, 0.1, 0.1]\n";
    let (status, body) = s.post("/set", lines);
    assert_eq!(status, 200, "{body}");
    frame_after(&events, shown, WAIT);
    let expected = render_png(
        d,
        &["s.toml", "--set", "material.mirror.kr=0.3", "--set", "point_light.1.intensity=[0.9, 0.1, 0.1]"],
    );
    assert_eq!(s.get("/image.png").1, expected);
    assert_eq!(s.get_text("/set").1, "material.mirror.kr=0.3\npoint_light.1.intensity=[0.9, 0.1, 0.1]\n");

    // A bad override is refused, located; the overrides and the image stay.
    let (status, body) = s.post("/set", "material.mirror.kr=0.3\nmaterial.mirorr.kd=[1,0,0]\n");
    assert_eq!(status, 400);
    assert!(body.contains("--set:1:") && body.contains("did you mean `mirror`"), "{body}");
    let (status, body) = s.post("/set", "material.mirror.kr=[1,0\n");
    assert_eq!(status, 400);
    assert!(body.starts_with("--set:1:"), "{body}");
    assert_eq!(s.get_text("/set").1, "material.mirror.kr=0.3\npoint_light.1.intensity=[0.9, 0.1, 0.1]\n");
    assert_eq!(s.get("/image.png").1, expected);

    // The controls show the overridden values.
    let state: serde_json::Value = serde_json::from_slice(&s.get("/state").1).unwrap();
    let mirror =
        state["controls"].as_array().unwrap().iter().find(|c| c["path"] == "material.mirror").unwrap();
    let kr = mirror["keys"].as_array().unwrap().iter().find(|k| k["key"] == "kr").unwrap();
    assert_eq!(kr["value"], "0.3");
}

#[test]
fn explain_answers_as_the_command_does() {
    let dir = scene_dir();
    let d = dir.path();
    let s = Server::start(d, &["s.toml", "--samples", "4"]);
    s.get("/image.png");
    for (x, y) in [(80, 100), (60, 60), (0, 0)] {
        let (status, body) = s.get_text(&format!("/explain?x={x}&y={y}"));
        assert_eq!(status, 200, "{body}");
        let served: serde_json::Value = serde_json::from_str(&body).unwrap();
        let cli =
            glint(d, &["explain", "s.toml", "--samples", "4", "--pixel", &format!("{x},{y}"), "--json"]);
        assert_eq!(served, serde_json::from_slice::<serde_json::Value>(&cli).unwrap(), "pixel {x},{y}");
    }
    // With overrides, the sources still point into the file as it stands.
    let events = s.events();
    let shown = frame_now(&s);
    assert_eq!(s.post("/set", "material.glass.ka=[0.1,0.1,0.1]\n").0, 200);
    frame_after(&events, shown, WAIT);
    let served: serde_json::Value = serde_json::from_str(&s.get_text("/explain?x=80&y=100").1).unwrap();
    let cli = glint(d, &["explain", "s.toml", "--samples", "4", "--pixel", "80,100", "--json"]);
    let cli: serde_json::Value = serde_json::from_slice(&cli).unwrap();
    let source = |v: &serde_json::Value| v["samples"][0]["ray"]["hit"]["source"].clone();
    assert_eq!(source(&served), source(&cli));
    for bad in ["/explain", "/explain?x=1", "/explain?x=a&y=1", "/explain?x=-1&y=2", "/explain?x=160&y=0"] {
        assert_eq!(s.get(bad).0, 400, "{bad}");
    }
}

#[test]
fn bad_requests_get_4xx_and_the_server_keeps_serving() {
    let dir = scene_dir();
    let d = dir.path();
    std::fs::write(d.join("secret.txt"), "not for the page").unwrap();
    let s = Server::start(d, &["s.toml"]);
    let addr = s.addr();
    let t = Duration::from_secs(10);
    let status = |reply: &str| reply.split_whitespace().nth(1).unwrap_or("").to_string();
    let cases: Vec<(Vec<u8>, &[&str])> = vec![
        (b"\x00\x01garbage\r\n\r\n".to_vec(), &["400"]),
        (b"GET /../secret.txt HTTP/1.1\r\nHost: x\r\n\r\n".to_vec(), &["404"]),
        (b"GET /%2e%2e/secret.txt HTTP/1.1\r\nHost: x\r\n\r\n".to_vec(), &["404"]),
        (b"GET /s.toml HTTP/1.1\r\nHost: x\r\n\r\n".to_vec(), &["404"]),
        (b"POST /set HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999999\r\n\r\n".to_vec(), &["413"]),
        (
            b"POST /set HTTP/1.1\r\nHost: x\r\nContent-Length: 999999999999999999999999\r\n\r\n".to_vec(),
            &["400", "413"],
        ),
        (b"DELETE /set HTTP/1.1\r\nHost: x\r\n\r\n".to_vec(), &["405"]),
        (b"POST /image.png HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n".to_vec(), &["405"]),
        (
            [b"GET / HTTP/1.1\r\nHost: x\r\nX-Big: ".to_vec(), vec![b'a'; 200_000], b"\r\n\r\n".to_vec()]
                .concat(),
            &["431"],
        ),
        (
            [b"GET /".to_vec(), vec![b'a'; 20_000], b" HTTP/1.1\r\nHost: x\r\n\r\n".to_vec()].concat(),
            &["414"],
        ),
    ];
    for (request, want) in &cases {
        let reply = raw(&addr, request, t);
        let got = status(&reply);
        assert!(
            want.contains(&got.as_str()),
            "{:?}: {reply:?}",
            String::from_utf8_lossy(&request[..40.min(request.len())])
        );
        assert!(!reply.contains("not for the page"));
        assert_eq!(s.get("/").0, 200, "still serving after {:?}", String::from_utf8_lossy(&request[..20]));
    }
    let (status, page) = s.get_text("/");
    assert_eq!(status, 200);
    assert!(page.contains("<script>") && !page.contains("src=\"http"), "self-contained");
    assert_eq!(s.get("/image.png").0, 200);
}

#[test]
fn many_event_streams_do_not_hold_up_the_rest() {
    let dir = scene_dir();
    let s = Server::start(dir.path(), &["s.toml"]);
    let streams: Vec<_> = (0..64).map(|_| s.events()).collect();
    let t0 = std::time::Instant::now();
    assert_eq!(s.get("/").0, 200);
    assert_eq!(s.get("/image.png").0, 200);
    assert_eq!(s.get("/explain?x=5&y=5").0, 200);
    assert!(t0.elapsed() < WAIT);
    // Every stream hears the next frame.
    let shown = frame_now(&s);
    assert_eq!(s.post("/set", "material.mirror.kr=0.5").0, 200);
    for rx in &streams {
        frame_after(rx, shown, WAIT);
    }
}

#[test]
fn ctrl_c_stops_it_cleanly() {
    let dir = scene_dir();
    let s = Server::start(dir.path(), &["s.toml"]);
    let _events = s.events();
    assert_eq!(s.get("/image.png").0, 200);
    let status = s.interrupt();
    assert!(status.success(), "{status:?}");
}

#[test]
fn bad_command_lines_fail_before_serving() {
    let dir = scene_dir();
    for args in
        [vec!["serve", "missing.toml", "--port", "0"], vec!["serve", "s.toml", "-o", "x.png", "--port", "0"]]
    {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("glint: "));
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["serve", "s.toml", "--port", "99999"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
