//! Every scene of the Standard Procedural Databases renders at its own resolution under the SPD
//! procedure: all 47 files where they lie beside the repository, in ../shared/scenes/spd (an
//! ignored test: `--ignored` runs it there); scenes/spd_mini.nff, inside the repo, always.

use std::path::{Path, PathBuf};

fn render_checked(path: &Path) -> glint::trace::RayCounts {
    let (scene, settings, _) = glint::scene::load(glint::scene::Input::Path(path), &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let (film, counts) = glint::render::render(&scene, &settings, None).unwrap();
    assert_eq!(counts.nonfinite_pixels, 0, "{}", path.display());
    assert_eq!(counts.primary, (settings.width as u64 + 1) * (settings.height as u64 + 1));
    assert!(counts.primary_hits > 0, "{}: nothing in view", path.display());
    assert!(film.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())));
    counts
}

#[test]
fn the_mini_nff_scene_renders() {
    let c = render_checked(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/spd_mini.nff"));
    assert!(c.reflected > 0 && c.refracted > 0 && c.shadow > 0);
}

#[test]
#[ignore = "needs all 47 files of the SPD beside the repository, in ../shared/scenes/spd"]
fn every_spd_scene_renders() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/spd");
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut files: Vec<PathBuf> =
        entries.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "nff")).collect();
    files.sort();
    assert!(files.len() >= 47, "{} NFF files", files.len());
    for f in files {
        render_checked(&f);
    }
}
