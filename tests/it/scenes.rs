//! Every scene shipped in `scenes/` loads and renders: no NaN, something in view, and the
//! built-in default scene is `scenes/whitted.toml`.

use std::path::{Path, PathBuf};

fn scene_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_scene_renders() {
    let files = scene_files();
    assert!(files.len() >= 12, "scenes/ holds only {} scenes", files.len());
    for path in files {
        let (scene, mut settings, report) =
            glint::scene::load(glint::scene::Input::Path(&path), &Default::default())
                .unwrap_or_else(|e| panic!("{e}"));
        assert!(report.warnings.is_empty(), "{}: {:?}", path.display(), report.warnings);
        // Small, to keep the test quick; the aspect ratio does not matter here.
        settings.width = 40;
        settings.height = 30;
        let (film, counts) = glint::render::render(&scene, &settings, None).unwrap();
        assert_eq!(counts.nonfinite_pixels, 0, "{}", path.display());
        assert!(counts.primary_hits > 0, "{}: nothing in view", path.display());
        assert!(film.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
    }
}

#[test]
fn the_default_scene_is_the_shipped_whitted_scene() {
    let shipped =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted.toml")).unwrap();
    assert_eq!(glint::scene::DEFAULT_SCENE, shipped);
}

#[test]
fn the_bunny_mesh_is_all_there() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bunny.toml");
    let (scene, _settings, _) =
        glint::scene::load(glint::scene::Input::Path(&path), &Default::default()).unwrap();
    // 69,451 faces in the OBJ, plus one sphere and the two triangles of the floor quad.
    assert_eq!(scene.shapes().len(), 69_451 + 1 + 2);
}

/// A render in a caller's pool of the asked-for size runs in it (as the CLI's does); asked for
/// another size, or called outside a pool, it starts its own. Every way gives the same film, bit
/// for bit, as one thread does.
#[test]
fn renders_in_a_callers_pool_equal_their_own_pools() {
    use glint::render::{pool, render};
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted.toml"))
        .unwrap()
        .replace("width = 640", "width = 64")
        .replace("height = 480", "height = 48");
    let (scene, settings, _) = glint::scene::load(
        glint::scene::Input::toml(&text, "whitted.toml", Path::new(".")),
        &Default::default(),
    )
    .unwrap();
    let bits = |threads: Option<usize>, in_pool: Option<usize>| {
        let settings = glint::scene::RenderSettings { threads, ..settings };
        let film = match in_pool {
            Some(n) => pool(Some(n)).unwrap().install(|| render(&scene, &settings, None)),
            None => render(&scene, &settings, None),
        };
        let film = film.unwrap().0;
        assert_eq!((film.width, film.height), (64, 48));
        film.pixels.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<u32>>()
    };
    let one = bits(Some(1), None);
    for (threads, in_pool) in [(Some(3), Some(3)), (None, Some(2)), (Some(1), Some(3)), (Some(2), None)] {
        assert!(bits(threads, in_pool) == one, "threads {threads:?} in a pool of {in_pool:?}");
    }
}
