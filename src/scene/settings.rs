//! How a scene is rendered, apart from what is rendered: the image and its sampling, the depth of
//! the ray tree, the layers, the window, the threads ([`RenderSettings`]). A reader gives the
//! file's (`[image]`, NFF's `v`); the command line, `glint serve`, explain, benches and tests
//! override that value, never the scene.

use crate::aov::AovSet;
use crate::color::Display;
use crate::limits::{MAX_ADAPTIVE_DEPTH, MAX_DEPTH, MAX_IMAGE_SIDE, MAX_PIXELS, MAX_SAMPLES};

/// Where eye rays go through the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// One ray through each pixel centre (`samples` must be 1).
    Centre,
    /// `samples` rays per pixel, stratified and jittered, averaged with equal weights.
    Stratified,
    /// The SPD procedure: one ray through each pixel corner, `(W+1)·(H+1)` rays, each pixel the
    /// mean of its four corners (`samples` must be 1).
    Corners,
    /// Whitted's adaptive supersampling: the pixel corners, and each square whose corners differ
    /// by more than [`Adaptive::threshold`] split in four, to [`Adaptive::depth`] (`samples` must
    /// be 1).
    Adaptive,
}

impl Sampling {
    /// The name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Sampling::Centre => "centre",
            Sampling::Stratified => "stratified",
            Sampling::Corners => "corners",
            Sampling::Adaptive => "adaptive",
        }
    }

    /// A mode by its name (`center` too).
    pub fn parse(s: &str) -> Result<Sampling, String> {
        match s {
            "centre" | "center" => Ok(Sampling::Centre),
            "stratified" => Ok(Sampling::Stratified),
            "corners" => Ok(Sampling::Corners),
            "adaptive" => Ok(Sampling::Adaptive),
            other => Err(format!(
                "unknown sampling \"{}\" (use \"centre\", \"stratified\", \"corners\" or \"adaptive\")",
                crate::names::quote(other)
            )),
        }
    }

    /// What `--samples N` asks for: the pixel centre for one, stratified for more.
    pub fn for_samples(n: u32) -> Sampling {
        if n == 1 {
            Sampling::Centre
        } else {
            Sampling::Stratified
        }
    }
}

/// How to render a scene, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Rays per pixel; 1 is one ray through the pixel centre.
    pub samples: u32,
    pub sampling: Sampling,
    /// Secondary rays spawned at depth k are traced only while k < max_depth.
    pub max_depth: u32,
    /// The layers to render besides the beauty.
    pub layers: AovSet,
    /// Render only this window of the image (a region render); `None` for all of it.
    pub window: Option<Window>,
    /// The settings of adaptive sampling (used with [`Sampling::Adaptive`] only).
    pub adaptive: Adaptive,
    /// The shape (width / height) the scene's camera was made for, where the file says one (a
    /// glTF camera's `aspectRatio`): an image size given by one side takes the other from it.
    pub aspect: Option<f32>,
    /// Worker threads; `None` for every core.
    pub threads: Option<usize>,
}

/// How adaptive sampling refines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    /// A square is split where its corners' display values differ by more than this in a channel;
    /// in (0, 1].
    pub threshold: f32,
    /// The most splits of a pixel, 0 to [`MAX_ADAPTIVE_DEPTH`].
    pub depth: u32,
    /// The display transform the corners are compared under: the render's PNG settings.
    pub display: Display,
}

impl Default for Adaptive {
    fn default() -> Self {
        Adaptive { threshold: 0.1, depth: 3, display: Display::default() }
    }
}

/// A window of pixels: columns `x0..x1`, rows `y0..y1` (half-open, 0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
}

impl Window {
    /// Checks the window against a `width × height` image: not empty, inside it.
    pub fn check(&self, width: u32, height: u32) -> Result<(), String> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 || self.x1 > width || self.y1 > height {
            return Err(format!(
                "window {},{},{},{} is empty or outside the {width}x{height} image",
                self.x0, self.x1, self.y0, self.y1
            ));
        }
        Ok(())
    }

    /// Tile `i` of `n`: the image cut into `n` horizontal bands of whole rows, band `i` (0-based)
    /// being rows `floor(i·H/n)..floor((i+1)·H/n)`.
    pub fn band(i: u32, n: u32, width: u32, height: u32) -> Result<Window, String> {
        if n == 0 || i >= n || n > height {
            return Err(format!("tile {i}/{n}: need 0 <= I < N <= the image height ({height})"));
        }
        let y = |k: u32| (k as u64 * height as u64 / n as u64) as u32;
        Ok(Window { x0: 0, x1: width, y0: y(i), y1: y(i + 1) })
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            samples: 1,
            sampling: Sampling::Centre,
            max_depth: 5,
            layers: AovSet::default(),
            window: None,
            adaptive: Adaptive::default(),
            aspect: None,
            threads: None,
        }
    }
}

/// The setting that a failed check is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageField {
    Width,
    Height,
    Samples,
    Threshold,
    AdaptiveDepth,
}

impl RenderSettings {
    /// Caps `max_depth` at [`MAX_DEPTH`]; the warning says so.
    pub fn cap_depth(&mut self) -> Option<String> {
        (self.max_depth > MAX_DEPTH).then(|| {
            let w = format!("max_depth {} is more than glint traces: capped at {MAX_DEPTH}", self.max_depth);
            self.max_depth = MAX_DEPTH;
            w
        })
    }

    /// The image `width` pixels wide (`height` high, where only that is given) at the camera's
    /// aspect ratio, the other side rounded and kept inside the limits; `None` where the camera
    /// has no aspect ratio or both sides or neither are given.
    pub fn one_side(&self, width: Option<u32>, height: Option<u32>) -> Option<(u32, u32)> {
        let a = self.aspect.filter(|a| a.is_finite() && *a > 0.0)?;
        let side = |v: f32| (v.round() as u32).clamp(1, MAX_IMAGE_SIDE);
        match (width, height) {
            (Some(w), None) => Some((w, side(w as f32 / a))),
            (None, Some(h)) => Some((side(h as f32 * a), h)),
            _ => None,
        }
    }

    /// Checks the limits; the message says which value is wrong and why.
    pub fn validate(&self) -> Result<(), (ImageField, String)> {
        for (field, name, v) in
            [(ImageField::Width, "width", self.width), (ImageField::Height, "height", self.height)]
        {
            if v == 0 || v > MAX_IMAGE_SIDE {
                return Err((
                    field,
                    format!("image {name} must be between 1 and {MAX_IMAGE_SIDE} pixels, not {v}"),
                ));
            }
        }
        let pixels = self.width as u64 * self.height as u64;
        if pixels > MAX_PIXELS {
            let msg = format!(
                "image of {}x{} = {pixels} pixels is larger than the limit of {MAX_PIXELS} pixels",
                self.width, self.height
            );
            return Err((ImageField::Width, msg));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err((
                ImageField::Samples,
                format!("samples must be between 1 and {MAX_SAMPLES}, not {}", self.samples),
            ));
        }
        if self.samples != 1 && self.sampling != Sampling::Stratified {
            return Err((
                ImageField::Samples,
                format!(
                    "sampling \"{}\" takes one ray per point: samples must be 1, not {}",
                    self.sampling.name(),
                    self.samples
                ),
            ));
        }
        let t = self.adaptive.threshold;
        if !(t > 0.0 && t <= 1.0) {
            return Err((ImageField::Threshold, format!("threshold must be in (0, 1], not {t}")));
        }
        if self.adaptive.depth > MAX_ADAPTIVE_DEPTH {
            let d = self.adaptive.depth;
            let msg = format!("adaptive_depth must be between 0 and {MAX_ADAPTIVE_DEPTH}, not {d}");
            return Err((ImageField::AdaptiveDepth, msg));
        }
        Ok(())
    }
}
