//! The orthographic camera: parallel eye rays from the plane through the eye, the image spanning
//! `ortho_height` world units. Against a sphere the depth at each pixel is worked out by hand.

use glint::scene::{load, Format, Input, LoadOptions};
use std::path::Path;

fn scene(camera: &str) -> (glint::Scene, glint::scene::RenderSettings) {
    let text = format!(
        "[image]\nwidth = 40\nheight = 30\naov = [\"Z\"]\n[camera]\n{camera}\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n"
    );
    let input = Input::Text { text: &text, label: "o.toml", format: Format::Toml, base: Path::new(".") };
    load(input, &LoadOptions::default()).map(|(s, r, _)| (s, r)).unwrap()
}

#[test]
fn orthographic_depth_is_the_plane_to_the_sphere() {
    // The image spans 3 units high and 4 wide (40 × 30 pixels of 0.1): pixel (x, y)'s ray leaves
    // the plane z = 5 at u = (x + 0.5 - 20)·0.1, v = (15 - y - 0.5)·0.1 and meets the unit sphere
    // at t = 5 - sqrt(1 - u² - v²) where u² + v² < 1.
    let (s, settings) = scene(
        "eye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nprojection = \"orthographic\"\northo_height = 3.0",
    );
    let (film, _) = glint::render::render(&s, &settings, None).unwrap();
    let (mut hits, mut expected_hits) = (0, 0);
    for y in 0..30u32 {
        for x in 0..40u32 {
            let u = (x as f64 + 0.5 - 20.0) * 0.1;
            let v = (15.0 - y as f64 - 0.5) * 0.1;
            let r2 = u * u + v * v;
            let z = film.layer("Z", x, y).unwrap()[0];
            if r2 < 1.0 {
                expected_hits += 1;
                let t = 5.0 - (1.0 - r2).sqrt();
                assert!((z as f64 - t).abs() < 1e-5, "pixel {x},{y}: Z {z}, by hand {t}");
            }
            if z.is_finite() {
                hits += 1;
            }
        }
    }
    assert_eq!(hits, expected_hits);
}

#[test]
fn orthographic_keys_are_checked() {
    let bad = |camera: &str| {
        let text = format!("[camera]\n{camera}\n");
        let input = Input::Text { text: &text, label: "o.toml", format: Format::Toml, base: Path::new(".") };
        load(input, &LoadOptions::default()).err().map(|e| e.to_string()).unwrap_or_default()
    };
    let frame = "eye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n";
    assert!(bad(&format!("{frame}projection = \"orthographic\"")).contains("needs ortho_height"));
    assert!(bad(&format!("{frame}projection = \"orthographic\"\northo_height = 0.0"))
        .contains("must be positive"));
    assert!(bad(&format!("{frame}projection = \"orthographic\"\northo_height = 2.0\nfov = 40.0"))
        .contains("not fov"));
    assert!(bad(&format!("{frame}projection = \"fisheye\"\nfov = 40.0"))
        .contains("\"perspective\" or \"orthographic\""));
    assert!(bad(&format!("{frame}fov = 40.0\northo_height = 2.0")).contains("ortho_height is for"));
}
