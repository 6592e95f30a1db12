//! The bodies of the fuzz targets, shared by the fuzzer (`fuzz_targets/*.rs`) and by the corpus
//! replay in `tests/fuzz_replay.rs`. Each must return normally for any input: a scene error is a
//! correct outcome, a panic or a hang is a finding. Files a scene references are served from
//! memory only, so that a fuzzed path never touches the disk.

#![allow(dead_code)]

use glint::scene::{self, Files};
use std::path::Path;

/// The names every target needs: one folder that exists nowhere on disk.
const DIR: &str = "/glint-fuzz";

/// A TOML scene through the reader and the builder.
pub fn toml_scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = glint::scene::load(
        glint::scene::Input::toml(text, "fuzz.toml", Path::new(DIR)),
        &glint::scene::LoadOptions { files: Some(Files::memory_only()), ..Default::default() },
    );
}

/// An NFF scene through the reader and the builder.
pub fn nff_scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = glint::scene::load(glint::scene::Input::nff(text, "fuzz.nff"), &Default::default());
}

/// An OBJ and its MTL (the bytes before and after the first NUL) through the mesh loader, with
/// the MTL in memory: as `m.mtl` for the OBJ's own `mtllib`, and given explicitly when the first
/// byte is odd.
pub fn obj_mtl(data: &[u8]) {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let files =
        Files::memory_only().with_file(format!("{DIR}/m.obj"), obj).with_file(format!("{DIR}/m.mtl"), mtl);
    let obj_path = format!("{DIR}/m.obj");
    let mtl_path = format!("{DIR}/m.mtl");
    let explicit = data.first().is_some_and(|b| b % 2 == 1);
    let _ = glint::scene::load(
        glint::scene::Input::Path(Path::new(&obj_path)),
        &glint::scene::LoadOptions {
            mtl: (explicit.then_some(Path::new(&mtl_path))).map(std::path::Path::to_path_buf),
            files: Some(files.clone()),
            ..Default::default()
        },
    );
}

/// A glTF file (binary when the bytes start as a GLB does, else JSON) through the reader and the
/// builder, with a second file `b.bin` beside it: the bytes after the first NUL.
pub fn gltf_scene(data: &[u8]) {
    let (doc, bin) = match data.iter().position(|&b| b == 0) {
        Some(i) if !data.starts_with(b"glTF") => (&data[..i], &data[i + 1..]),
        _ => (data, &[][..]),
    };
    let name = if data.starts_with(b"glTF") { "f.glb" } else { "f.gltf" };
    let path = format!("{DIR}/{name}");
    let files = Files::memory_only().with_file(&path, doc).with_file(format!("{DIR}/b.bin"), bin);
    let _ = glint::scene::load(
        glint::scene::Input::Path(Path::new(&path)),
        &glint::scene::LoadOptions { files: Some(files), ..Default::default() },
    );
}

/// A PLY file (any encoding) through the mesh loader, as a bare scene.
pub fn ply_mesh(data: &[u8]) {
    let path = format!("{DIR}/m.ply");
    let files = Files::memory_only().with_file(&path, data);
    let _ = glint::scene::load(
        glint::scene::Input::Path(Path::new(&path)),
        &glint::scene::LoadOptions { files: Some(files), ..Default::default() },
    );
}

/// A tiny render (at most 8 x 8 pixels, 4 samples, depth 3) of any TOML (first byte even) or NFF
/// (odd) scene that builds. Every pixel of every layer must come out finite.
pub fn tiny_render(data: &[u8]) {
    let Some((&first, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    let loaded = if first % 2 == 0 {
        glint::scene::load(
            glint::scene::Input::toml(text, "fuzz.toml", Path::new(DIR)),
            &glint::scene::LoadOptions { files: Some(Files::memory_only()), ..Default::default() },
        )
    } else {
        glint::scene::load(glint::scene::Input::nff(text, "fuzz.nff"), &Default::default())
    };
    let Ok((s, mut img, _)) = loaded else { return };
    img.width = img.width.clamp(1, 8);
    img.height = img.height.clamp(1, 8);
    if img.samples > 4 {
        img.samples = 4;
        img.sampling = scene::Sampling::for_samples(4);
    }
    img.max_depth = img.max_depth.min(3);
    img.window = None;
    img.threads = Some(1);
    let Ok((film, _)) = glint::render::render(&s, &img, None) else { return };
    for name in film.channel_names() {
        let values = film.channel(&name).unwrap_or_default();
        // Depth is +inf where the primary ray missed, by convention; nothing else may be.
        let ok = |v: &f32| v.is_finite() || (name.starts_with("Z") && *v == f32::INFINITY);
        assert!(values.iter().all(ok), "channel {name} has a non-finite value");
    }
}
