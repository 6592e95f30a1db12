//! glTF scenes written by the test: a pixel whose camera, light and material give a value worked
//! out by hand; a two-level hierarchy whose instances land where the matrix product says; broken
//! files as located errors.

use glint::scene::{load, Input, LoadOptions};
use image::ImageEncoder;
use serde_json::json;
use std::path::Path;

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn u16s(v: &[u16]) -> Vec<u8> {
    let mut b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    b.resize(b.len().div_ceil(4) * 4, 0);
    b
}

/// A GLB of `doc` with `bin` as its binary chunk.
fn glb(doc: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = doc.to_string().into_bytes();
    j.resize(j.len().div_ceil(4) * 4, b' ');
    let mut b = bin.to_vec();
    b.resize(b.len().div_ceil(4) * 4, 0);
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

/// A unit square (two triangles, normals +z) in a buffer: positions, normals, indices; and the
/// glTF accessors and views describing it, starting at buffer `buffer`.
fn square(half: f32) -> (Vec<u8>, serde_json::Value, serde_json::Value) {
    let h = half;
    let pos = f32s(&[-h, -h, 0.0, h, -h, 0.0, h, h, 0.0, -h, h, 0.0]);
    let nrm = f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let idx = u16s(&[0, 1, 2, 0, 2, 3]);
    let mut bin = pos.clone();
    bin.extend_from_slice(&nrm);
    bin.extend_from_slice(&idx);
    let views = json!([
        {"buffer": 0, "byteOffset": 0, "byteLength": 48},
        {"buffer": 0, "byteOffset": 48, "byteLength": 48},
        {"buffer": 0, "byteOffset": 96, "byteLength": 12}
    ]);
    let accessors = json!([
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-h, -h, 0.0], "max": [h, h, 0.0]},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}
    ]);
    (bin, views, accessors)
}

fn load_file(path: &Path) -> Result<glint::scene::Loaded, String> {
    load(Input::Path(path), &LoadOptions::default()).map_err(|e| e.to_string())
}

/// The scene of the hand-worked pixel: a camera at (0, 0, 5), a point light at (0.5, 0.5, 3), a
/// 2 × 2 square at z = 0 in material "Clay".
fn hand_scene(dir: &Path) -> std::path::PathBuf {
    hand_scene_with(dir, |_| {})
}

/// [`hand_scene`] with its document changed by `change` first.
fn hand_scene_with(dir: &Path, change: impl Fn(&mut serde_json::Value)) -> std::path::PathBuf {
    let (bin, views, accessors) = square(1.0);
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 2.0}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"camera": 0, "translation": [0.0, 0.0, 5.0], "name": "Camera"},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0.5, 0.5, 3.0]},
            {"mesh": 0}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.0, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "Clay", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.4, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}, "emissiveFactor": [0.05, 0.0, 0.0]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors
    });
    let mut doc = doc;
    change(&mut doc);
    let path = dir.join("one.glb");
    std::fs::write(&path, glb(&doc, &bin)).unwrap();
    path
}

#[test]
fn bad_lights_strides_and_aspect_ratios_are_errors_at_their_json_paths() {
    let dir = tempfile::tempdir().unwrap();
    let light = "extensions.KHR_lights_punctual.lights[0]";
    type Change = fn(&mut serde_json::Value);
    let cases: [(Change, String); 5] = [
        (
            |d| d["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"] = json!(-2.0),
            format!("{light}.intensity: must be finite and not negative, not -2"),
        ),
        (
            |d| d["extensions"]["KHR_lights_punctual"]["lights"][0]["color"] = json!([1.0, -0.5, 0.0]),
            format!("{light}.color: must be finite and not negative"),
        ),
        (
            |d| d["cameras"][0]["perspective"]["aspectRatio"] = json!(1e-30),
            "cameras[0].perspective.aspectRatio: 1e-30 would make a 640-pixel-wide image 6.4e32 pixels high"
                .into(),
        ),
        (
            |d| d["bufferViews"][0]["byteStride"] = json!(4),
            "bufferViews[0].byteStride: 4 is smaller than an element of accessors[0], 12 bytes".into(),
        ),
        (
            |d| {
                d["extensions"]["KHR_lights_punctual"]["lights"][0] =
                    json!({"type": "spot", "spot": {"innerConeAngle": 0.2, "outerConeAngle": 2.0}})
            },
            format!("{light}.spot: the cone angles must lie between 0 and π/2"),
        ),
    ];
    for (change, want) in cases {
        let path = hand_scene_with(dir.path(), change);
        let e = load_file(&path).err().unwrap_or_else(|| panic!("loaded: {want}"));
        assert!(e.starts_with(&format!("{}: ", path.display())) && e.contains(&want), "{want}: {e}");
    }
    // A spot whose inner cone is wider than its outer: rendered with a hard edge, and said.
    let path = hand_scene_with(dir.path(), |d| {
        d["extensions"]["KHR_lights_punctual"]["lights"][0] =
            json!({"type": "spot", "spot": {"innerConeAngle": 0.7, "outerConeAngle": 0.5}})
    });
    let (_, _, report) = load_file(&path).unwrap();
    assert!(
        report.warnings.iter().any(
            |w| w.contains(&format!("{light}.spot: innerConeAngle 0.7 is wider than outerConeAngle 0.5"))
        ),
        "{:?}",
        report.warnings
    );
}

#[test]
fn one_side_given_takes_the_other_from_the_camera_aspect() {
    let dir = tempfile::tempdir().unwrap();
    let path = hand_scene_with(dir.path(), |d| d["cameras"][0]["perspective"]["aspectRatio"] = json!(2.0));
    let size = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(["check", path.to_str().unwrap()])
            .args(args)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.lines()
            .find_map(|l| l.trim().strip_prefix("image: ")?.split(',').next().map(str::to_string))
            .unwrap()
    };
    assert_eq!(size(&[]), "640x320");
    assert_eq!(size(&["--width", "1920"]), "1920x960");
    assert_eq!(size(&["--height", "100"]), "200x100");
    assert_eq!(size(&["--width", "50", "--height", "60"]), "50x60");
}

/// Pixel (40, 20) of a 64 × 64 render of the hand scene, by hand, for a diffuse `kd` and
/// `emission`: the ray leaves (0, 0, 5) along (u, v, -1), u = (40.5 - 32)·s, v = (32 - 20.5)·s,
/// s = 2·tan(0.4)/64, and meets z = 0 at p = (5u, 5v, 0); the light, Ip = 2·(1, 0.9, 0.8),
/// arrives over d² (attenuation 0, 0, 1): colour = emission + kd·Ip·(N·L)/d².
fn by_hand(kd: [f64; 3], emission: [f64; 3]) -> [f64; 3] {
    let s = 2.0 * 0.4f64.tan() / 64.0;
    let (u, v) = ((40.5 - 32.0) * s, (32.0 - 20.5) * s);
    let p = [5.0 * u, 5.0 * v, 0.0];
    let to = [0.5 - p[0], 0.5 - p[1], 3.0 - p[2]];
    let d2 = to[0] * to[0] + to[1] * to[1] + to[2] * to[2];
    let n_dot_l = to[2] / d2.sqrt();
    let ip = [2.0, 1.8, 1.6];
    [0, 1, 2].map(|c| emission[c] + kd[c] * ip[c] * n_dot_l / d2)
}

fn assert_pixel((scene, settings): &(glint::Scene, glint::scene::RenderSettings), want: [f64; 3]) {
    let settings = glint::scene::RenderSettings { width: 64, height: 64, ..*settings };
    let (film, _) = glint::render::render(scene, &settings, None).unwrap();
    let got = film.get(40, 20);
    for c in 0..3 {
        assert!(
            (got[c] as f64 - want[c]).abs() < 2e-5 * want[c].max(1.0),
            "channel {c}: {} by hand, {}",
            want[c],
            got[c]
        );
    }
}

#[test]
fn a_pixel_of_camera_light_and_material_is_the_model_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let path = hand_scene(dir.path());
    let (scene, settings, report) = load_file(&path).unwrap();
    assert_eq!((settings.width, settings.height), (640, 640), "640 wide at the camera's aspect ratio");
    assert!(report.summary.iter().any(|l| l.contains("1 camera(s), 1 light(s)")), "{:?}", report.summary);
    // kd = (0.8, 0.4, 0.2): no metal, roughness 1 (so ks = 0); no ambient light (glTF has none).
    // The material keeps its glTF name (explain shows it).
    assert!(scene.material_names.iter().any(|n| n == "Clay"));
    assert_pixel(&(scene, settings), by_hand([0.8, 0.4, 0.2], [0.05, 0.0, 0.0]));
}

#[test]
fn the_base_colour_texture_multiplies_the_factor() {
    // A 1 × 1 texture of sRGB (255, 128, 0) in the GLB's buffer, on TEXCOORD_0: kd = factor ×
    // the texel decoded from sRGB by the IEC formula.
    let dir = tempfile::tempdir().unwrap();
    let (mut bin, mut views, mut accessors) = square(1.0);
    let uv = f32s(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&[255, 128, 0], 1, 1, image::ExtendedColorType::Rgb8)
        .unwrap();
    let uv_at = bin.len();
    bin.extend_from_slice(&uv);
    let png_at = bin.len();
    bin.extend_from_slice(&png);
    views.as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": uv_at, "byteLength": uv.len()}));
    views.as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": png_at, "byteLength": png.len()}));
    accessors
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"}));
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 2.0}]}},
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"camera": 0, "translation": [0.0, 0.0, 5.0]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0.5, 0.5, 3.0]},
            {"mesh": 0}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.0, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 3}, "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.4, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0, "baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors
    });
    let path = dir.path().join("tex.glb");
    std::fs::write(&path, glb(&doc, &bin)).unwrap();
    let (scene, settings, _) = load_file(&path).unwrap();
    let srgb = |c: f64| if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    let texel = [srgb(1.0), srgb(128.0 / 255.0), srgb(0.0)];
    assert_pixel(&(scene, settings), by_hand([0.8 * texel[0], 0.4 * texel[1], 0.2 * texel[2]], [0.0; 3]));
}

#[test]
fn a_toml_scene_places_gltf_content_and_overrides_its_materials_by_name() {
    let dir = tempfile::tempdir().unwrap();
    hand_scene(dir.path());
    let toml = |extra: &str| {
        format!("[image]\nwidth = 64\nheight = 64\n[[gltf]]\nfile = \"one.glb\"\nuse_camera = true\nuse_lights = true\n{extra}")
    };
    let load_toml = |text: &str, sets: &[&str]| {
        let opts = LoadOptions { sets: sets.iter().map(|s| s.to_string()).collect(), ..Default::default() };
        load(Input::toml(text, "s.toml", dir.path()), &opts)
            .map(|(s, r, _)| (s, r))
            .map_err(|e| e.to_string())
    };
    // Moved as a whole, camera and all: the same picture.
    let moved = load_toml(&toml("translate = [3.0, -1.0, 2.0]\nrotate = [0.0, 90.0, 0.0]"), &[]).unwrap();
    assert_pixel(&moved, by_hand([0.8, 0.4, 0.2], [0.05, 0.0, 0.0]));
    // The scene's material of the same name replaces the file's (its emission with it).
    let text = toml("[material.\"Clay\"]\nkd = [0.2, 0.2, 0.2]\nks = 0.0");
    assert_pixel(&load_toml(&text, &[]).unwrap(), by_hand([0.2, 0.2, 0.2], [0.0; 3]));
    // --set reaches it through TOML's quoted keys.
    let set = load_toml(&text, &["material.\"Clay\".kd=[0.4, 0.1, 0.0]"]).unwrap();
    assert_pixel(&set, by_hand([0.4, 0.1, 0.0], [0.0; 3]));
    // The file's camera and the scene's own cannot both be taken.
    let both =
        format!("{}[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n", toml(""));
    let e = load_toml(&both, &[]).err().unwrap_or_default();
    assert!(e.contains("use_camera") && e.contains("[camera]"), "{e}");
    // Without use_lights the file's light stays out: only the emission is left.
    let text = "[image]\nwidth = 64\nheight = 64\n[[gltf]]\nfile = \"one.glb\"\nuse_camera = true\n";
    assert_pixel(&load_toml(text, &[]).unwrap(), [0.05, 0.0, 0.0]);
    let e = load_toml("[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n[[gltf]]\nfile = \"none.glb\"\n", &[]).err().unwrap_or_default();
    assert!(e.contains("s.toml:") && e.contains("none.glb"), "{e}");
}

#[test]
fn instances_land_where_the_matrix_product_says() {
    let dir = tempfile::tempdir().unwrap();
    let (bin, views, accessors) = square(0.1);
    std::fs::write(dir.path().join("square.bin"), &bin).unwrap();
    // Parent: translate (2, 0, 0), scale 2. Child A: translate (1, 1, 0) -> centre (4, 2), half
    // size 0.2. Child B: a matrix rotating 90° about z and translating (0, -1, 0) -> centre
    // (2, -2). Both use mesh 0: one mesh, two instances.
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0, 3]}],
        "nodes": [
            {"translation": [2.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0], "children": [1, 2]},
            {"mesh": 0, "translation": [1.0, 1.0, 0.0]},
            {"mesh": 0, "matrix": [0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 1.0]},
            {"camera": 0, "translation": [0.0, 0.0, 10.0]}
        ],
        "cameras": [{"type": "orthographic", "orthographic": {"xmag": 5.0, "ymag": 5.0, "znear": 0.1, "zfar": 100.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": bin.len(), "uri": "square.bin"}],
        "bufferViews": views,
        "accessors": accessors
    });
    let path = dir.path().join("two.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let (scene, mut settings, report) = load_file(&path).unwrap();
    assert!(
        report.summary.iter().any(|l| l.contains("1 of them instanced (2 instance(s))")),
        "{:?}",
        report.summary
    );
    assert_eq!(scene.instances.len(), 2);
    // The orthographic camera spans 10 × 10 units: 100 × 100 pixels of 0.1, world (x, y) at
    // pixel ((x + 5)·10, (5 - y)·10).
    settings.width = 100;
    settings.height = 100;
    let (film, _) = glint::render::render(&scene, &settings, None).unwrap();
    let covered = |x: u32, y: u32| film.get(x, y)[3] > 0.5;
    for (x, y) in [(90, 30), (88, 28), (91, 31), (70, 70), (68, 68), (71, 71)] {
        assert!(covered(x, y), "pixel ({x}, {y}) inside an instance");
    }
    for (x, y) in [(50, 50), (93, 30), (86, 30), (70, 74), (30, 70)] {
        assert!(!covered(x, y), "pixel ({x}, {y}) outside both");
    }
    let hits = (0..100).flat_map(|y| (0..100).map(move |x| (x, y))).filter(|&(x, y)| covered(x, y)).count();
    assert_eq!(hits, 2 * 16, "two squares of 0.4 × 0.4 units: 4 × 4 pixel centres each");
}

#[test]
fn broken_files_are_errors_with_their_json_path() {
    let dir = tempfile::tempdir().unwrap();
    let (bin, views, accessors) = square(1.0);
    let write = |name: &str, doc: &serde_json::Value, bin: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, glb(doc, bin)).unwrap();
        load_file(&p).err().unwrap_or_default()
    };
    let base = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 2}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors
    });
    assert!(load_file(&{
        let p = dir.path().join("ok.glb");
        std::fs::write(&p, glb(&base, &bin)).unwrap();
        p
    })
    .is_ok());
    // An index out of range in the JSON.
    let mut bad = base.clone();
    bad["meshes"][0]["primitives"][0]["indices"] = json!(7);
    let e = write("index.glb", &bad, &bin);
    assert!(e.contains("index.glb") && e.contains("meshes[0].primitives[0].indices"), "{e}");
    // A buffer shorter than it says.
    let e = write("short.glb", &base, &bin[..60]);
    assert!(e.contains("buffers[0]"), "{e}");
    // An accessor running past its view.
    let mut bad = base.clone();
    bad["accessors"][0]["count"] = json!(400);
    let e = write("accessor.glb", &bad, &bin);
    assert!(e.contains("accessors[0]"), "{e}");
    // A vertex index past the positions.
    let mut big = bin.clone();
    big[96] = 9;
    let e = write("vertex.glb", &base, &big);
    assert!(e.contains("meshes[0].primitives[0]") && e.contains("index 9"), "{e}");
    // Not glTF at all; a buffer file outside the folder under --restrict-paths.
    let p = dir.path().join("junk.gltf");
    std::fs::write(&p, "{ not json").unwrap();
    assert!(load_file(&p).err().unwrap_or_default().contains("junk.gltf"));
    let mut outside = base.clone();
    outside["buffers"][0]["uri"] = json!("../elsewhere.bin");
    let p = dir.path().join("outside.gltf");
    std::fs::write(&p, outside.to_string()).unwrap();
    let opts = LoadOptions { restrict_paths: true, ..Default::default() };
    let e = load(Input::Path(&p), &opts).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("buffers[0]") && e.contains("--restrict-paths"), "{e}");
}
