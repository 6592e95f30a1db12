//! Image textures: sRGB texels decoded to linear, bilinear lookup, and a textured quad whose
//! pixels at the texel centres equal the texel's linear colour times the lighting.

use std::path::Path;

/// The sRGB decoding written out from IEC 61966-2-1.
fn linear(code: u8) -> f64 {
    let c = code as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn write_png(path: &Path, w: u32, h: u32, px: &[[u8; 3]]) {
    let mut img = image::RgbImage::new(w, h);
    for (i, p) in px.iter().enumerate() {
        img.put_pixel(i as u32 % w, i as u32 / w, image::Rgb(*p));
    }
    img.save(path).unwrap();
}

#[test]
fn texels_decode_from_srgb_and_filter_bilinearly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.png");
    write_png(&path, 2, 1, &[[0, 128, 255], [255, 64, 10]]);
    let t = glint::texture::Texture::decode(&std::fs::read(&path).unwrap()).unwrap();
    for (k, code) in [0u8, 128, 255].into_iter().enumerate() {
        assert!((t.texels[0][k] as f64 - linear(code)).abs() < 1e-6);
    }
    // At the texel centres, the texels; half way between, their mean; repeat wrapping.
    let (a, b) = (t.texels[0], t.texels[1]);
    assert!((t.sample(0.25, 0.5) - a).length() < 1e-6);
    assert!((t.sample(0.75, 0.5) - b).length() < 1e-6);
    assert!((t.sample(0.5, 0.5) - (a + b) * 0.5).length() < 1e-6);
    assert!((t.sample(1.25, 7.5) - a).length() < 1e-6);
    assert!((t.sample(0.0, 0.5) - (a + b) * 0.5).length() < 1e-6, "u = 0 blends with the wrapped texel");
}

#[test]
fn a_textured_quad_shows_the_linear_texels_times_the_lighting() {
    let dir = tempfile::tempdir().unwrap();
    // 2 x 2 texels; row 0 is the top of the image (v = 1).
    let px = [[255, 0, 0], [0, 128, 0], [0, 0, 64], [200, 100, 50]];
    write_png(&dir.path().join("tex.png"), 2, 2, &px);
    // The quad fills the 90° view exactly from 1 unit away; with W = H = 6 the pixel centres
    // 1 and 4 fall on the texel centres (u, v = 0.25, 0.75). A light at infinity straight on:
    // N·L = 1, Ip = 0.5, kd = 1 times the texture, no ambient: pixel = 0.5 · texel.
    let toml = r#"
[image]
width = 6
height = 6
[camera]
eye = [0.0, 0.0, 1.0]
look_at = [0.0, 0.0, 0.0]
fov = 90.0
[material.tex]
kd = [1.0, 1.0, 1.0]
kd_texture = "tex.png"
[[directional_light]]
direction = [0.0, 0.0, -1.0]
intensity = [0.5, 0.5, 0.5]
[[quad]]
corner = [-1.0, -1.0, 0.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 2.0, 0.0]
material = "tex"
"#;
    let (scene, mut settings, _) =
        glint::scene::load(glint::scene::Input::toml(toml, "t.toml", dir.path()), &Default::default())
            .unwrap();
    assert_eq!(scene.textures.len(), 1);
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    for (i, (x, y)) in [(1, 1), (4, 1), (1, 4), (4, 4)].into_iter().enumerate() {
        let p = film.get(x, y);
        for k in 0..3 {
            let want = 0.5 * linear(px[i][k]);
            assert!((p[k] as f64 - want).abs() < 1e-4, "pixel ({x},{y})[{k}]: {} vs {want}", p[k]);
        }
    }
    // The albedo layer shows the textured kd.
    settings.layers = glint::aov::AovSet::parse_list("albedo").unwrap();
    let film = glint::render::render(&scene, &settings, None).unwrap().0;
    assert!((film.layer("albedo", 1, 1).unwrap()[0] as f64 - linear(255)).abs() < 1e-4);
}

#[test]
fn a_missing_texture_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    let toml = "[camera]\neye = [0.0, 0.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 90.0\n[material.t]\nkd_texture = \"nope.png\"\n";
    let e = match glint::scene::load(
        glint::scene::Input::toml(toml, "t.toml", dir.path()),
        &Default::default(),
    ) {
        Err(e) => e,
        Ok(_) => panic!("accepted"),
    };
    assert!(
        e.to_string()
            .starts_with("t.toml:6:14: material \"t\": kd_texture: cannot read texture \"nope.png\""),
        "{e}"
    );
}

#[test]
fn a_texture_inside_the_limits_decodes_past_the_image_crates_own_cap() {
    // 8200 x 8200 texels of 16-bit RGBA: 538 MB decoded, past the decoder's default 512 MiB, yet
    // inside glint's side limit and its memory check.
    use image::ImageEncoder;
    let (w, h) = (8200u32, 8200u32);
    let mut raw = vec![0u8; w as usize * h as usize * 8];
    for (i, px) in raw.chunks_exact_mut(8).enumerate() {
        let v = if (i / w as usize + i % w as usize).is_multiple_of(2) { 0xffffu16 } else { 128 * 257 };
        for c in 0..3 {
            px[2 * c..2 * c + 2].copy_from_slice(&v.to_ne_bytes());
        }
        px[6..8].copy_from_slice(&0xffffu16.to_ne_bytes());
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut png,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::NoFilter,
    )
    .write_image(&raw, w, h, image::ExtendedColorType::Rgba16)
    .unwrap();
    drop(raw);
    let t = glint::texture::Texture::decode(&png).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((t.width, t.height), (w, h));
    // Texels (0, 0) and (1, 0): the 16-bit codes to 8 bits, then sRGB to linear.
    assert_eq!(t.texels[0], glam::Vec3::ONE);
    let half = glint::color::srgb_decode(128.0 / 255.0);
    assert!((t.texels[1].x - half).abs() < 1e-6, "{:?}", t.texels[1]);
}
