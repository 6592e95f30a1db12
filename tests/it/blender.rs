//! A scene exported from Blender 3.4 (`scenes/gltf/make_blender_scene.py` makes it, and Blender's
//! own flat render of its objects' silhouette): rendered by glint from the file's camera, the
//! objects cover the pixels Blender's render covers.

use glint::scene::{load, Input, LoadOptions};
use std::path::Path;

#[test]
fn the_exported_scene_has_blenders_silhouette_from_its_camera() {
    let (scene, mut settings, report) =
        load(Input::Path(Path::new("scenes/gltf/blender_objects.glb")), &LoadOptions::default()).unwrap();
    assert!(report.summary.iter().any(|l| l.contains("1 camera(s), 3 light(s)")), "{:?}", report.summary);
    // The camera's aspect ratio (16:9) gives the image its shape: Blender rendered 320 × 180.
    assert_eq!((settings.width, settings.height), (640, 360));
    settings.width = 320;
    settings.height = 180;
    let (film, _) = glint::render::render(&scene, &settings, None).unwrap();
    let blender = image::open("scenes/gltf/blender_silhouette.png").unwrap().to_rgba8();
    assert_eq!(blender.dimensions(), (320, 180));
    let (mut both, mut either, mut differ) = (0, 0, 0);
    for y in 0..180 {
        for x in 0..320 {
            let ours = film.get(x, y)[3] > 0.5;
            let theirs = blender.get_pixel(x, y)[3] > 127;
            both += usize::from(ours && theirs);
            either += usize::from(ours || theirs);
            differ += usize::from(ours != theirs);
        }
    }
    let iou = both as f64 / either as f64;
    // Pixels on the silhouette's edge may fall either way (two samplers, two triangle tests).
    assert!(either > 5000, "the objects cover {either} pixels");
    assert!(iou > 0.99, "intersection over union {iou:.4}: {differ} pixels differ of {either}");
}
