//! The film: linear HDR pixels and layers, straight from the tracer. Nothing here tone maps or
//! clamps.

use crate::aov::LayerSpec;

/// A `width × height` image of linear RGBA pixels, row by row from the top left, with optional
/// extra layers (`layers`, their values interleaved per pixel in `layer_data`).
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Where this film's top-left pixel sits in the full image (non-zero for a region render).
    pub origin: (u32, u32),
    /// The full image's size; a region render covers part of it.
    pub display: (u32, u32),
    pub pixels: Vec<[f32; 4]>,
    pub layers: Vec<LayerSpec>,
    pub layer_data: Vec<f32>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Film::from_pixels(width, height, vec![[0.0; 4]; width as usize * height as usize])
    }

    /// A film of the given pixels, `width × height` of them row by row, without layers.
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<[f32; 4]>) -> Self {
        assert_eq!(pixels.len(), width as usize * height as usize, "a film's pixels are width × height");
        Film {
            width,
            height,
            origin: (0, 0),
            display: (width, height),
            pixels,
            layers: Vec::new(),
            layer_data: Vec::new(),
        }
    }

    pub fn get(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Values per pixel in `layer_data`.
    pub fn layer_width(&self) -> usize {
        crate::aov::width(&self.layers)
    }

    /// The values of the layer called `name` at pixel `(x, y)`.
    pub fn layer(&self, name: &str, x: u32, y: u32) -> Option<&[f32]> {
        let mut off = 0;
        for l in &self.layers {
            if l.name == name {
                let base = (y as usize * self.width as usize + x as usize) * self.layer_width() + off;
                return Some(&self.layer_data[base..base + l.channels.len()]);
            }
            off += l.channels.len();
        }
        None
    }

    /// One channel of the film as a plane, by its EXR name (`R`, `A`, `diffuse.G`, `Z`, ...).
    pub fn channel(&self, name: &str) -> Option<Vec<f32>> {
        let beauty = ["R", "G", "B", "A"].iter().position(|&c| c == name);
        if let Some(k) = beauty {
            return Some(self.pixels.iter().map(|p| p[k]).collect());
        }
        let w = self.layer_width();
        let mut off = 0;
        for l in &self.layers {
            if let Some(c) = l.channel_names().iter().position(|n| n == name) {
                return Some(self.layer_data.chunks_exact(w).map(|px| px[off + c]).collect());
            }
            off += l.channels.len();
        }
        None
    }

    /// Every channel name, beauty first.
    pub fn channel_names(&self) -> Vec<String> {
        let mut v: Vec<String> = ["R", "G", "B", "A"].iter().map(|s| s.to_string()).collect();
        for l in &self.layers {
            v.extend(l.channel_names());
        }
        v
    }
}
