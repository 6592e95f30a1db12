//! The thin lens: `aperture = 0` is the pinhole bit for bit; the focal plane renders as the
//! pinhole renders it; a point off it spreads over the circle of confusion the thin-lens formula
//! gives; region renders of a lens render are its windows, bit for bit.

use glint::render::render;
use glint::scene::RenderSettings;

/// Renders a scene with its file's settings.
fn render_pair(
    (scene, settings): &(glint::Scene, RenderSettings),
) -> Result<(glint::Film, glint::trace::RayCounts), glint::render::RenderError> {
    render(scene, settings, None)
}
use glint::scene::{load, Input, LoadOptions, Window};
use std::path::Path;

fn scene(camera_extra: &str, body: &str, image: &str) -> (glint::Scene, glint::scene::RenderSettings) {
    let text = format!(
        "[image]\n{image}\n[camera]\neye = [0.0, 0.0, 10.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 30.0\n{camera_extra}\n[ambient]\nintensity = [0.3, 0.3, 0.3]\n[[point_light]]\nposition = [3.0, 4.0, 8.0]\nintensity = [1.0, 1.0, 1.0]\n{body}"
    );
    load(Input::toml(&text, "l.toml", Path::new(".")), &LoadOptions::default())
        .map(|(s, r, _)| (s, r))
        .unwrap()
}

const PLANE: &str = "[material.floor]\nkd = [0.8, 0.1, 0.1]\nks = 0.0\nchecker = { squares = 8, kd = [0.9, 0.9, 0.2] }\n[[quad]]\ncorner = [-4.0, -4.0, 0.0]\nedge1 = [8.0, 0.0, 0.0]\nedge2 = [0.0, 8.0, 0.0]\nmaterial = \"floor\"\n";

#[test]
fn aperture_zero_is_the_pinhole_bit_for_bit() {
    let image = "width = 40\nheight = 40\nsamples = 4";
    let a = render_pair(&scene("", PLANE, image)).unwrap().0;
    let b = render_pair(&scene("aperture = 0.0\nfocus_distance = 3.0", PLANE, image)).unwrap().0;
    assert!(a.pixels == b.pixels);
}

#[test]
fn the_focal_plane_renders_as_the_pinhole_renders_it() {
    // The plane z = 0 is at the focus distance (10, the default: eye to look_at): every lens ray
    // meets it where its pinhole ray does, so the colours (diffuse, no highlight) are the same.
    let image = "width = 48\nheight = 48\nsamples = 9";
    let pinhole = render_pair(&scene("", PLANE, image)).unwrap().0;
    let lens = render_pair(&scene("aperture = 0.4", PLANE, image)).unwrap().0;
    let mut worst = 0.0f32;
    for (p, l) in pinhole.pixels.iter().zip(&lens.pixels) {
        for c in 0..3 {
            worst = worst.max((p[c] - l[c]).abs());
        }
    }
    assert!(worst < 1e-3, "the focal plane differs by {worst}");
    // Nearer than the plane, it blurs: the same plane moved to z = 5 differs from the pinhole.
    let near = PLANE.replace("corner = [-4.0, -4.0, 0.0]", "corner = [-4.0, -4.0, 5.0]");
    let p = render_pair(&scene("", &near, image)).unwrap().0;
    let l = render_pair(&scene("aperture = 0.4", &near, image)).unwrap().0;
    assert!(p.pixels.iter().zip(&l.pixels).any(|(a, b)| (a[0] - b[0]).abs() > 0.05));
}

#[test]
fn a_point_off_the_focal_plane_spreads_over_the_circle_of_confusion() {
    // A sphere of radius 0.02 at depth z = 5, focus F = 10, lens radius R = 0.5: on the view
    // plane at distance 1 its image is a disc of radius R·|1 - z/F|/z = 0.05, widened by the
    // sphere's own radius 0.02/5 = 0.004; a pixel is 2·tan(15°)/200 of it.
    let body = "[[sphere]]\ncenter = [0.0, 0.0, 5.0]\nradius = 0.02\n";
    let image = "width = 200\nheight = 200\nsamples = 64";
    let px = 2.0 * 15f64.to_radians().tan() / 200.0;
    let blur = (0.5 * (1.0 - 5.0 / 10.0) / 5.0 + 0.004) / px;
    let reach = |s: &(glint::Scene, glint::scene::RenderSettings)| {
        let film = render_pair(s).unwrap().0;
        let mut r: f64 = 0.0;
        for y in 0..200 {
            for x in 0..200 {
                if film.get(x, y)[3] > 0.0 {
                    r = r.max(((x as f64 + 0.5 - 100.0).powi(2) + (y as f64 + 0.5 - 100.0).powi(2)).sqrt());
                }
            }
        }
        r
    };
    let pinhole = reach(&scene("", body, image));
    let lens = reach(&scene("aperture = 0.5\nfocus_distance = 10.0", body, image));
    assert!(pinhole < 2.5, "the pinhole sees the sphere within {pinhole} pixels");
    // The outermost touched pixel centre lies within a pixel's half-diagonal of the disc's edge.
    assert!((lens - blur).abs() < 1.2, "the blur reaches {lens} pixels, the formula {blur}");
}

#[test]
fn regions_of_a_lens_render_are_its_windows() {
    let image = "width = 32\nheight = 24\nsamples = 4";
    let (s, settings) = scene("aperture = 0.3\nfocus_distance = 7.0", PLANE, image);
    let full = render(&s, &settings, None).unwrap().0;
    let w = Window { x0: 5, x1: 19, y0: 3, y1: 17 };
    let part = render(&s, &RenderSettings { window: Some(w), ..settings }, None).unwrap().0;
    for y in w.y0..w.y1 {
        for x in w.x0..w.x1 {
            assert_eq!(part.get(x - w.x0, y - w.y0), full.get(x, y), "pixel {x},{y}");
        }
    }
    // glint explain traces the same lens rays: its colour is the render's.
    for (x, y) in [(3, 4), (16, 12), (30, 22)] {
        let e = glint::explain::explain(&s, &settings, x, y).unwrap();
        let p = full.get(x, y);
        assert_eq!(e.color, [p[0], p[1], p[2]], "pixel {x},{y}");
        assert_eq!(e.samples.len(), 4);
    }
    let e = load(
        Input::toml("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nprojection = \"orthographic\"\northo_height = 2.0\naperture = 0.1\n", "o.toml", Path::new(".")),
        &LoadOptions::default(),
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.starts_with("o.toml:6:") && e.contains("perspective"), "{e}");
}
