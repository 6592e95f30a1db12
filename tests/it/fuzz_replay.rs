//! Replays the fuzz corpus and the crashing inputs the fuzzer found (kept in the repository) through
//! the same target bodies, so that CI covers them without the fuzzer (tests/fuzz/README.md).

use crate::targets;

use std::path::Path;

/// Runs `body` on every file under tests/fuzz/{corpus,artifacts}/<target>; returns how many.
fn replay(target: &str, body: fn(&[u8])) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz");
    let mut n = 0;
    for kind in ["corpus", "artifacts"] {
        let Ok(dir) = std::fs::read_dir(root.join(kind).join(target)) else { continue };
        let mut paths: Vec<_> = dir.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        paths.sort();
        for p in paths {
            let data = std::fs::read(&p).unwrap();
            let r = std::panic::catch_unwind(|| body(&data));
            assert!(r.is_ok(), "{target}: {} panicked", p.display());
            n += 1;
        }
    }
    n
}

#[test]
fn toml_scene_corpus() {
    assert!(replay("toml_scene", targets::toml_scene) > 0);
}

#[test]
fn nff_scene_corpus() {
    assert!(replay("nff_scene", targets::nff_scene) > 0);
}

#[test]
fn obj_mtl_corpus() {
    assert!(replay("obj_mtl", targets::obj_mtl) > 0);
}

#[test]
fn tiny_render_corpus() {
    assert!(replay("tiny_render", targets::tiny_render) > 0);
}

#[test]
fn gltf_scene_corpus() {
    assert!(replay("gltf_scene", targets::gltf_scene) > 0);
}

#[test]
fn ply_mesh_corpus() {
    assert!(replay("ply_mesh", targets::ply_mesh) > 0);
}
