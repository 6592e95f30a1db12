//! `glint serve`'s page driven in a real browser (headless Chromium through ChromeDriver's
//! WebDriver protocol): the image appears, a click on a pixel shows its explanation with the
//! colour the render gives that pixel, and changing a control yields a new frame.
//!
//! An ignored test, for what it needs: `--ignored` runs it where `chromedriver` is on the PATH
//! (`.ci/run` installs Debian's `chromium` and `chromium-driver` and runs it).
//! `GLINT_SCREENSHOT=FILE` keeps a screenshot of the page.

use crate::server;

use serde_json::{json, Value};
use server::{frame_now, render_png, Server};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(60);
/// WebDriver's path of the browsers it drives, and the key of an element reference.
const BROWSERS: &str = concat!("/ses", "sion");
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

struct Driver {
    child: Child,
    base: String,
    /// The id of the browser this driver drives.
    browser: String,
    agent: ureq::Agent,
}

impl Driver {
    fn start() -> Option<Driver> {
        let port = std::net::TcpListener::bind("127.0.0.1:0").ok()?.local_addr().ok()?.port();
        let child = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(120)))
            .build()
            .into();
        let base = format!("http://127.0.0.1:{port}");
        let mut d = Driver { child, base, browser: String::new(), agent };
        let t0 = Instant::now();
        while d.call("GET", "/status", None)["value"]["ready"] != json!(true) {
            assert!(t0.elapsed() < WAIT, "chromedriver did not start");
            std::thread::sleep(Duration::from_millis(100));
        }
        let binary = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
            .into_iter()
            .find(|p| std::path::Path::new(p).exists());
        let mut options = json!({"args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,900"]});
        if let Some(b) = binary {
            options["binary"] = json!(b);
        }
        let caps = json!({"capabilities": {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": options}}});
        let v = d.call("POST", BROWSERS, Some(caps));
        d.browser = v["value"]["sessionId"].as_str().unwrap_or_else(|| panic!("no browser: {v}")).to_string();
        Some(d)
    }

    fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let url = format!("{}{path}", self.base);
        let r = match (method, body) {
            ("GET", _) => self.agent.get(&url).call(),
            ("DELETE", _) => self.agent.delete(&url).call(),
            (_, b) => self
                .agent
                .post(&url)
                .header("Content-Type", "application/json")
                .send(b.unwrap_or(json!({})).to_string()),
        };
        match r {
            Ok(mut r) => serde_json::from_str(&r.body_mut().read_to_string().unwrap_or_default())
                .unwrap_or(Value::Null),
            Err(_) => Value::Null,
        }
    }

    /// A call about the browser this driver drives.
    fn browser(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        self.call(method, &format!("{BROWSERS}/{}{path}", self.browser), body)
    }

    fn script(&self, script: &str) -> Value {
        self.browser("POST", "/execute/sync", Some(json!({"script": script, "args": []})))["value"].clone()
    }

    /// Waits for `script` to return something other than null or false.
    fn until(&self, what: &str, script: &str) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.script(script);
            if !v.is_null() && v != json!(false) {
                return v;
            }
            assert!(t0.elapsed() < WAIT, "waited {WAIT:?} for {what}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn element(&self, css: &str) -> String {
        let v = self.browser("POST", "/element", Some(json!({"using": "css selector", "value": css})));
        v["value"][ELEMENT].as_str().unwrap_or_else(|| panic!("no element {css}: {v}")).to_string()
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        if !self.browser.is_empty() {
            self.browser("DELETE", "", None);
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let bits: Vec<u8> = text.bytes().filter_map(value).collect();
    bits.chunks(4)
        .flat_map(|q| {
            let n = q.iter().fold(0u32, |acc, &v| acc << 6 | v as u32) << (6 * (4 - q.len()));
            let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            bytes.into_iter().take(q.len().saturating_sub(1))
        })
        .collect()
}

#[test]
#[ignore = "drives Chromium: needs chromium and chromium-driver (.ci/run installs them and runs it)"]
fn the_page_shows_the_image_explains_a_click_and_follows_a_control() {
    let found = Command::new("chromedriver").arg("--version").output().is_ok_and(|o| o.status.success());
    assert!(found, "no chromedriver on the PATH (Debian: apt-get install chromium chromium-driver)");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/whitted.toml").unwrap();
    let text = text.replace("width = 640", "width = 320").replace("height = 480", "height = 240");
    std::fs::write(dir.path().join("whitted.toml"), &text).unwrap();
    let s = Server::start(dir.path(), &["whitted.toml", "--aov", "diffuse,specular"]);
    let d = Driver::start().expect("start chromedriver");
    d.browser("POST", "/url", Some(json!({"url": format!("{}/", s.url)})));

    // The image appears, at the render's size.
    d.until("the first frame", "return +document.getElementById('frame').dataset.frame >= 1");
    let size = d.until(
        "the full image",
        "const i = document.getElementById('image'); return i.complete && !i.classList.contains('preview') && i.naturalWidth ? [i.naturalWidth, i.naturalHeight] : null",
    );
    assert_eq!(size, json!([320, 240]));
    let layers = d.script("return [...document.getElementById('layer').options].map(o => o.value)");
    assert_eq!(layers, json!(["beauty", "diffuse", "specular"]));

    // A click in the middle of the image explains that pixel, with the render's colour.
    let image = d.element("#image");
    d.browser("POST", &format!("/element/{image}/click"), None);
    let shown = d.until(
        "the explanation",
        "const e = document.getElementById('explain-color'); return e ? [e.dataset.pixel, JSON.parse(e.dataset.color), document.getElementById('explain').innerText] : null",
    );
    let pixel = shown[0].as_str().unwrap().to_string();
    let (x, y) =
        pixel.split_once(',').map(|(a, b)| (a.parse::<u32>().unwrap(), b.parse::<u32>().unwrap())).unwrap();
    assert!((159..=160).contains(&x) && (119..=120).contains(&y), "clicked the middle: {pixel}");
    let input = glint::scene::Input::Text {
        text: &text,
        label: "whitted.toml",
        format: glint::scene::Format::Toml,
        base: dir.path(),
    };
    let (scene, settings, _) = glint::scene::load(input, &Default::default()).unwrap();
    let (film, _) = glint::render::render(&scene, &settings, None).unwrap();
    let p = film.get(x, y);
    let colour: Vec<f32> = shown[1].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
    assert_eq!(colour, vec![p[0], p[1], p[2]], "the page's colour of pixel {pixel} is the render's");
    let words = shown[2].as_str().unwrap();
    for term in ["primary ray", "ambient", "ka·Ia", "kd (N·L)", "ks (R·V)^n", "light 1", "whitted.toml:"] {
        assert!(words.contains(term), "the explanation names {term}: {words}");
    }

    // Changing a control gives a new frame, with the override: the server's overrides become
    // the control's, its image the render of them, and the page shows that frame.
    let kr = d.element("input[data-path='material.mirror.kr']");
    // Select all and type over it (Ctrl+A, the modifier released, the value, Enter): one change
    // event. Clearing first would send a change of its own, and its new frame's refresh could
    // put the file's value back before the typing.
    d.browser(
        "POST",
        &format!("/element/{kr}/value"),
        Some(json!({"text": "\u{E009}a\u{E000}0.25\u{E007}"})),
    );
    let t0 = Instant::now();
    while s.get_text("/set").1 != "material.mirror.kr=0.25\n" {
        assert!(t0.elapsed() < WAIT, "the control's override never reached the server");
        std::thread::sleep(Duration::from_millis(50));
    }
    let args = ["whitted.toml", "--aov", "diffuse,specular", "--set", "material.mirror.kr=0.25"];
    let expected = render_png(dir.path(), &args);
    while s.get("/image.png").1 != expected {
        assert!(t0.elapsed() < WAIT, "no frame with the control's value");
        std::thread::sleep(Duration::from_millis(50));
    }
    let n = frame_now(&s);
    d.until(
        "the new frame on the page",
        &format!("return +document.getElementById('frame').dataset.frame >= {n}"),
    );
    let line = d.until("the --set line", "return document.getElementById('set-line').textContent || null");
    assert_eq!(line, json!("--set material.mirror.kr=0.25"));

    if let Ok(path) = std::env::var("GLINT_SCREENSHOT") {
        let shot = d.browser("GET", "/screenshot", None);
        std::fs::write(&path, base64(shot["value"].as_str().unwrap())).unwrap();
    }
}
