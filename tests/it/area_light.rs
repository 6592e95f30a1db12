//! Area lights: a tiny one renders as the point light at its centre; the umbra and penumbra of
//! an occluder follow similar triangles; the `light<k>` and `shadow` layers and `glint explain`
//! show it as one light, its points summed; located errors for bad shapes.

use glint::explain::{explain, LightEntry};
use glint::render::render;
use glint::scene::{load, Input, LoadOptions};
use std::path::Path;

fn scene(text: &str) -> (glint::Scene, glint::scene::RenderSettings) {
    load(Input::toml(text, "a.toml", Path::new(".")), &LoadOptions::default())
        .map(|(s, r, _)| (s, r))
        .unwrap()
}

/// Renders a scene with its file's settings.
fn render_pair(
    (scene, settings): &(glint::Scene, glint::scene::RenderSettings),
) -> Result<(glint::Film, glint::trace::RayCounts), glint::render::RenderError> {
    render(scene, settings, None)
}

fn error(text: &str) -> String {
    match load(Input::toml(text, "a.toml", Path::new(".")), &LoadOptions::default()) {
        Ok(_) => panic!("loaded: {text}"),
        Err(e) => e.to_string(),
    }
}

/// A red sphere on a floor, a blue glossy one, lit by `light`.
fn spheres(light: &str) -> String {
    format!(
        "[image]\nwidth = 64\nheight = 48\n[camera]\neye = [0.0, 3.0, 8.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 40\n\
         [ambient]\nintensity = [0.05, 0.05, 0.05]\n\
         [material.red]\nkd = [0.8, 0.2, 0.2]\nks = 0.5\nn = 30\n\
         [material.blue]\nkd = [0.1, 0.2, 0.8]\nks = 0.3\nn = 80\nkr = 0.3\n\
         [material.floor]\nkd = [0.7, 0.7, 0.7]\n\
         [[sphere]]\ncenter = [-0.8, 1.0, 0.0]\nradius = 1.0\nmaterial = \"red\"\n\
         [[sphere]]\ncenter = [1.3, 0.6, 0.8]\nradius = 0.6\nmaterial = \"blue\"\n\
         [[quad]]\ncorner = [-6.0, 0.0, 6.0]\nedge1 = [12.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -12.0]\nmaterial = \"floor\"\n\
         {light}"
    )
}

#[test]
fn a_tiny_area_light_renders_as_the_point_light_at_its_centre() {
    let point = render_pair(&scene(&spheres(
        "[[point_light]]\nposition = [2.0, 5.0, 3.0]\nintensity = [1.0, 0.9, 0.8]\nattenuation = [1.0, 0.02, 0.01]\n",
    )))
    .unwrap()
    .0;
    for shape in [
        "center = [2.0, 5.0, 3.0]\nradius = 0.0005",
        "corner = [1.9995, 5.0, 2.9995]\nedge1 = [0.001, 0.0, 0.0]\nedge2 = [0.0, 0.0, 0.001]",
    ] {
        let area = render_pair(&scene(&spheres(&format!(
            "[[area_light]]\n{shape}\nintensity = [1.0, 0.9, 0.8]\nattenuation = [1.0, 0.02, 0.01]\nsamples = 9\n"
        ))))
        .unwrap()
        .0;
        let mut worst = 0.0f32;
        for (p, a) in point.pixels.iter().zip(&area.pixels) {
            for c in 0..3 {
                worst = worst.max((p[c] - a[c]).abs());
            }
        }
        // Nine points of Ip/9 within 0.0005 of the centre: the same light to within the change
        // of L and d' over the light (and of a shadow's edge by a fraction of a pixel).
        assert!(worst < 2e-3, "{shape}: differs from the point light by {worst}");
    }
}

/// The `shadow` layer along the floor's line z = 0, seen straight down the rows by an
/// orthographic camera between the floor and the occluder: `(x, S)` for each pixel, 0.01 apart.
fn shadow_row(occluder: &str, light: &str) -> Vec<(f64, f32)> {
    let text = format!(
        "[image]\nwidth = 800\nheight = 1\naov = [\"shadow\"]\n\
         [camera]\nprojection = \"orthographic\"\northo_height = 0.01\neye = [0.0, 1.0, 20.0]\nlook_at = [0.0, 0.0, 0.0]\n\
         [material.floor]\nkd = [0.5, 0.5, 0.5]\n\
         [[quad]]\ncorner = [-50.0, 0.0, 50.0]\nedge1 = [100.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -100.0]\nmaterial = \"floor\"\n\
         {occluder}\n{light}"
    );
    let (s, settings) = scene(&text);
    let film = render(&s, &settings, None).unwrap().0;
    (0..800).map(|x| ((x as f64 + 0.5 - 400.0) * 0.01, film.layer("shadow", x, 0).unwrap()[0])).collect()
}

#[test]
fn umbra_and_penumbra_follow_similar_triangles() {
    // A strip light of width a = 1 at height H = 4 over x in [-0.5, 0.5], a square occluder of
    // width w = 2 at height h = 2 over x in [-1, 1] (long in z): a floor point at x sees the
    // light's point x_l past the occluder unless x (1 - h/H) + x_l h/H lies in [-w/2, w/2]. So
    // the umbra is |x| <= (wH - ah) / (2 (H - h)) = 1.5, the light fully seen from
    // |x| >= (wH + ah) / (2 (H - h)) = 2.5, and in between the seen fraction of the strip is
    // linear in x: S = (|x| - 1.5) / 1.
    let occluder = "[material.black]\nkd = [0.0, 0.0, 0.0]\n\
        [[quad]]\ncorner = [-1.0, 2.0, 30.0]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -60.0]\nmaterial = \"black\"";
    let light =
        "[[area_light]]\ncorner = [-0.5, 4.0, -0.5]\nedge1 = [1.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, 1.0]\n\
        intensity = [1.0, 1.0, 1.0]\nsamples = 256";
    let row = shadow_row(occluder, light);
    let mut worst = 0.0f64;
    for &(x, s) in &row {
        let want = ((x.abs() - 1.5) / 1.0).clamp(0.0, 1.0);
        worst = worst.max((s as f64 - want).abs());
    }
    // 256 points in 16 x 16 cells: the strip's seen fraction is right to a fraction of a column.
    assert!(worst < 0.04, "S off the similar-triangles ramp by {worst}");
    let umbra = row.iter().filter(|r| r.1 < 0.005).count() as f64 * 0.01;
    let lit = row.iter().filter(|r| r.1 > 0.995).count() as f64 * 0.01;
    assert!((umbra - 3.0).abs() <= 0.08, "umbra {umbra}, similar triangles 3.0");
    assert!((lit - (8.0 - 5.0)).abs() <= 0.08, "fully lit {lit}, similar triangles 3.0");

    // Half the light's width halves the penumbra: a = 0.5 gives the umbra 1.75 and light from 2.25.
    let narrow = light
        .replace("[-0.5, 4.0, -0.5]", "[-0.25, 4.0, -0.5]")
        .replace("[1.0, 0.0, 0.0]", "[0.5, 0.0, 0.0]");
    let row = shadow_row(occluder, &narrow);
    for &(x, s) in &row {
        let want = ((x.abs() - 1.75) / 0.5).clamp(0.0, 1.0);
        assert!((s as f64 - want).abs() < 0.05, "a = 0.5: S {s} at x {x}, want {want}");
    }
}

#[test]
fn a_sphere_lights_penumbra_is_its_silhouettes() {
    // A sphere light of radius r = 0.5 at height H = 4 over the edge of a half-plane at h = 2:
    // from the floor it is a disc of radius r (to within r²/d, 1.6% here), so the penumbra spans
    // |x| <= r h / (H - h) = 0.5, and the fraction of a disc seen past a straight edge is the
    // circular segment's: at x, the edge cuts the disc at t = x (H - h)/h / r from its centre.
    let occluder = "[material.black]\nkd = [0.0, 0.0, 0.0]\n\
        [[quad]]\ncorner = [-30.0, 2.0, 30.0]\nedge1 = [30.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -60.0]\nmaterial = \"black\"";
    let light =
        "[[area_light]]\ncenter = [0.0, 4.0, 0.0]\nradius = 0.5\nintensity = [1.0, 1.0, 1.0]\nsamples = 400";
    let row = shadow_row(occluder, light);
    let mut worst = 0.0f64;
    for &(x, s) in &row {
        let t = (x * 2.0 / 2.0 / 0.5).clamp(-1.0, 1.0);
        // Seen: the part of the unit disc with x_l > -t... beyond the edge's shadow line.
        let seen = 0.5 + (t * (1.0 - t * t).sqrt() + t.asin()) / std::f64::consts::PI;
        worst = worst.max((s as f64 - seen).abs());
    }
    assert!(worst < 0.05, "the sphere light's penumbra is off the disc's segments by {worst}");
    assert!(row.iter().all(|r| r.0 > -0.51 || r.1 < 0.005), "umbra beyond the penumbra");
    assert!(row.iter().all(|r| r.0 < 0.51 || r.1 > 0.995), "lit beyond the penumbra");
}

#[test]
fn layers_and_explain_show_an_area_light_as_one_light() {
    let text = spheres(
        "[[point_light]]\nposition = [-3.0, 4.0, 2.0]\nintensity = [0.5, 0.5, 0.5]\n\
         [[area_light]]\ncenter = [2.0, 4.0, 2.0]\nradius = 0.7\nintensity = [0.8, 0.8, 0.8]\nsamples = 12\n",
    )
    .replace(
        "width = 64\nheight = 48",
        "width = 64\nheight = 48\naov = [\"lights\", \"shadow\", \"diffuse\", \"specular\"]",
    );
    let (s, settings) = scene(&text);
    assert_eq!(s.lights.len(), 2);
    let film = render(&s, &settings, None).unwrap().0;
    let close = |a: [f32; 3], b: [f32; 3], what: &str| {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 2e-5 * a[k].abs().max(1.0), "{what}: {a:?} vs {b:?}");
        }
    };
    let mut penumbra = 0;
    for (x, y) in (0..12).flat_map(|j| (0..16).map(move |i| (4 * i + 1, 4 * j + 2))) {
        let e = explain(&s, &settings, x, y).unwrap();
        let px = film.get(x, y);
        close(e.color, [px[0], px[1], px[2]], "explain's colour is the render's");
        let Some(h) = e.samples[0].ray.hit.as_ref() else { continue };
        assert_eq!(h.lights.len(), 2, "one entry a light");
        let LightEntry::Area(a) = &h.lights[1] else { panic!("light 2 is the area light") };
        assert_eq!((a.light, a.samples, a.area), (2, 12, "sphere"));
        assert_eq!(a.points.len(), 12);
        let mut sum = [0.0f32; 3];
        let mut seen = 0.0f32;
        for p in &a.points {
            assert_eq!(p.light, 2);
            close(p.intensity, [0.8 / 12.0; 3], "each point has Ip/samples");
            sum = std::array::from_fn(|k| sum[k] + p.local[k]);
            seen += p.shadow.map_or(0.0, |s| s[0]) / 12.0;
        }
        close(a.local, sum, "the entry's local is the sum of its points'");
        let layer = |name: &str| {
            let v = film.layer(name, x, y).unwrap();
            [v[0], v[1], v[2]]
        };
        close(a.local, layer("light2"), "light2 layer");
        close(h.lights[0].local(), layer("light1"), "light1 layer");
        let s1 = match &h.lights[0] {
            LightEntry::Point(t) => t.shadow.map_or(0.0, |s| s[0]),
            LightEntry::Area(_) => panic!("light 1 is a point light"),
        };
        close(layer("shadow"), [(s1 + seen) / 2.0; 3], "shadow is the mean S over the two lights");
        if seen > 0.0 && seen < 1.0 {
            penumbra += 1;
        }
    }
    assert!(penumbra >= 3, "{penumbra} pixels in the area light's penumbra: the grid misses it");
}

#[test]
fn bad_area_lights_are_located_errors() {
    let base = "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n";
    for (light, want) in [
        (
            "[[area_light]]\ncorner = [0.0, 4.0, 0.0]\nedge1 = [1.0, 0.0, 0.0]\nedge2 = [2.0, 0.0, 0.0]\nintensity = [1.0, 1.0, 1.0]",
            "a.toml:11:9: area_light edge1 and edge2 must span a parallelogram",
        ),
        (
            "[[area_light]]\ncenter = [0.0, 4.0, 0.0]\nradius = -1.0\nintensity = [1.0, 1.0, 1.0]",
            "a.toml:10:10: area_light radius must be positive, not -1",
        ),
        (
            "[[area_light]]\ncorner = [0.0, 4.0, 0.0]\ncenter = [0.0, 4.0, 0.0]\nradius = 1.0\nintensity = [1.0, 1.0, 1.0]",
            "a.toml:10:10: an area_light is either a parallelogram",
        ),
        ("[[area_light]]\nintensity = [1.0, 1.0, 1.0]", "a.toml:8:1: an area_light is either a parallelogram"),
        (
            "[[area_light]]\ncenter = [0.0, 4.0, 0.0]\nradius = 1.0\nintensity = [1.0, 1.0, 1.0]\nsamples = 0",
            "a.toml:12:11: area_light samples must be 1 to 4096, not 0",
        ),
        (
            "[[area_light]]\ncenter = [0.0, 4.0, 0.0]\nradius = 1.0\nintensity = [1.0, 1.0, 1.0]\nsampels = 4",
            "a.toml:12:1: unknown key `sampels` (did you mean `samples`?)",
        ),
        (
            "[[area_light]]\ncenter = [0.0, 4.0, 0.0]\nradius = nan\nintensity = [1.0, 1.0, 1.0]",
            "a.toml:10:10: area_light radius must be a finite number",
        ),
    ] {
        let e = error(&format!("{base}{light}\n"));
        assert!(e.starts_with(want), "{light}\n got: {e}\nwant: {want}");
    }
}

#[test]
fn an_unshadowed_area_light_has_s_exactly_one() {
    // Σ (1/n) over n points is 1.0000004 for some n in f32; the mean of the points' S is their
    // sum over their number, which is 1 exactly where every point is seen and never more.
    for samples in [3, 7, 10, 36, 49, 100] {
        let light = format!(
            "[[area_light]]\ncorner = [-1.0, 6.0, -1.0]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, 2.0]\n\
             intensity = [1.0, 1.0, 1.0]\nsamples = {samples}\n"
        );
        let (s, mut settings) = scene(&format!(
            "[image]\nwidth = 16\nheight = 12\naov = [\"shadow\"]\n[camera]\neye = [0.0, 3.0, 8.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 30\n\
             [material.floor]\nkd = [0.7, 0.7, 0.7]\n\
             [[quad]]\ncorner = [-100.0, 0.0, 100.0]\nedge1 = [200.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -200.0]\nmaterial = \"floor\"\n{light}"
        ));
        let film = render(&s, &settings, None).unwrap().0;
        for y in 0..12 {
            for x in 0..16 {
                let v = film.layer("shadow", x, y).unwrap();
                assert_eq!(v[..3], [1.0, 1.0, 1.0], "{samples} points, ({x}, {y}): S = {v:?}");
            }
        }
        settings.layers = Default::default();
        let e = explain(&s, &settings, 8, 6).unwrap();
        let h = e.samples[0].ray.hit.as_ref().unwrap();
        let LightEntry::Area(a) = &h.lights[0] else { panic!("an area light") };
        assert_eq!(a.shadow, [1.0; 3], "{samples} points: explain's S");
    }
}
