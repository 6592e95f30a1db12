//! What the sampling modes' loops share from the start: the view a render sees through, the job
//! it works from, and where each eye ray of a pixel goes ([`eye_point`], for every mode).

use super::worker::Progress;
use crate::aov::LayerSpec;
use crate::camera::{Camera, Raster};
use crate::geometry::Ray;
use crate::sampling::sample_offset;
use crate::scene::{RenderSettings, Sampling, Scene, Window};
use std::sync::Arc;

/// The camera a render sees through and its raster map for the image: the scene's camera (made
/// for the image's shape where it frames automatically), the SPD's corner framing for corner
/// sampling, and the stratified grid of a pixel (which a thin lens stratifies over).
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub camera: Camera,
    pub raster: Raster,
}

impl View {
    pub fn new(scene: &Scene, settings: &RenderSettings) -> View {
        let camera = scene.camera_for(settings);
        // Adaptive sampling's pixel is the same square of the view as stratified sampling's (for
        // NFF's angle, the outermost pixel centres are the angle apart), not the SPD's corner grid.
        let mut raster =
            camera.raster(settings.width, settings.height, settings.sampling == Sampling::Corners);
        if settings.sampling == Sampling::Stratified {
            let cols = (settings.samples as f64).sqrt().ceil() as u32;
            raster.strata = (cols, settings.samples.div_ceil(cols.max(1)));
        }
        View { camera, raster }
    }

    /// The eye ray through image point `(px, py)`.
    #[inline]
    pub fn eye_ray(&self, px: f32, py: f32) -> Ray {
        self.camera.primary_ray(&self.raster, px, py)
    }
}

/// What every sampling mode's loop works from: the scene, how it is rendered, the view, the
/// layers' layout, the window and whoever watches the progress.
#[derive(Clone, Copy)]
pub(super) struct Job<'a> {
    pub scene: &'a Scene,
    pub settings: &'a RenderSettings,
    pub view: View,
    pub layout: &'a [LayerSpec],
    pub progress: &'a Option<Arc<Progress>>,
    pub win: Window,
}

/// The image point of eye ray `s` of the `n` of pixel `(x, y)` under `mode`: the pixel centre, a
/// stratified sample, or (corner sampling) its corner `s` (top left, top right, bottom left,
/// bottom right). Adaptive sampling's points beyond the corners come from its refinement
/// ([`pixel_samples`]).
#[inline]
pub fn eye_point(mode: Sampling, x: u32, y: u32, s: u32, n: u32) -> [f32; 2] {
    let (fx, fy) = (x as f32, y as f32);
    match mode {
        Sampling::Centre => [fx + 0.5, fy + 0.5],
        Sampling::Stratified => {
            let (ox, oy) = sample_offset(x, y, s, n);
            [fx + ox, fy + oy]
        }
        Sampling::Corners | Sampling::Adaptive => [fx + (s % 2) as f32, fy + (s / 2) as f32],
    }
}
