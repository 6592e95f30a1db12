//! Where a pixel's eye rays go and how the render sums them, for every sampling mode: the
//! render's loops and `glint explain` take them from here.

use super::adaptive;
use super::run::View;
use crate::sampling::sample_offset;
use crate::scene::{RenderSettings, Sampling, Scene};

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

/// One eye ray of a pixel: its image point and its share of the pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeSample {
    pub position: [f32; 2],
    pub weight: f32,
}

/// A pixel's eye rays, each once, and how the render sums their values: the pixel is
/// `(Σ_k w_k · value[i_k]) / divisor` over `sum`'s `(i_k, w_k)` in order, added to zero one after
/// another (so, in f32, bit for bit).
#[derive(Clone, Debug, PartialEq)]
pub struct PixelSamples {
    pub samples: Vec<EyeSample>,
    pub sum: Vec<(usize, f32)>,
    pub divisor: f32,
}

/// Pixel `(x, y)`'s eye rays under `settings`' sampling, seen through `view`.
pub fn pixel_samples(
    scene: &Scene,
    settings: &RenderSettings,
    view: &View,
    x: u32,
    y: u32,
) -> Result<PixelSamples, String> {
    let img = settings;
    let even = |n: u32| {
        let samples = (0..n)
            .map(|s| EyeSample { position: eye_point(img.sampling, x, y, s, n), weight: 1.0 / n as f32 });
        PixelSamples {
            samples: samples.collect(),
            sum: (0..n as usize).map(|i| (i, 1.0)).collect(),
            divisor: n as f32,
        }
    };
    Ok(match img.sampling {
        Sampling::Centre => even(1),
        Sampling::Stratified => even(img.samples),
        Sampling::Corners => even(4),
        Sampling::Adaptive => {
            let p = adaptive::pixel_points((scene, settings, view), x, y)?;
            let samples = p.points.into_iter().map(|(position, weight)| EyeSample { position, weight });
            PixelSamples { samples: samples.collect(), sum: p.sum, divisor: 1.0 }
        }
    })
}
