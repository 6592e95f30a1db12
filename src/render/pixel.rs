//! A pixel's eye rays, each once, and how the render sums them, for every sampling mode: what
//! `glint explain` traces.

use super::adaptive;
use super::view::{eye_point, View};
use crate::scene::{RenderSettings, Sampling, Scene};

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
