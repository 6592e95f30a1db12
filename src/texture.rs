//! Image textures: decoded once from sRGB to linear, sampled bilinearly with repeat wrapping.
//! The only module besides `output` that imports image (it reads, output writes). Where the
//! bytes come from is the scene reader's business.

use crate::color::{srgb_decode, Rgb};
use crate::limits::MAX_TEXTURE_SIDE;

/// A texture of linear RGB texels, row by row from the top of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Rgb>,
}

impl Texture {
    /// Decodes a PNG, JPEG or TGA file's bytes; its 8-bit sRGB values become linear. The size is
    /// read first, so that an absurd texture is refused before its texels are decoded.
    pub fn decode(bytes: &[u8]) -> Result<Texture, String> {
        let open = || Ok::<_, String>(image::ImageReader::new(std::io::Cursor::new(bytes)));
        let reader = open()?.with_guessed_format().map_err(|e| e.to_string())?;
        let (w, h) = reader.into_dimensions().map_err(|e| e.to_string())?;
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
            return Err(format!(
                "{w}x{h} texels: textures must be between 1 and {MAX_TEXTURE_SIDE} on a side"
            ));
        }
        // Linear texels (12 bytes) plus the decoded image (up to 8 bytes a texel) at once.
        let texels = w as u64 * h as u64;
        crate::limits::check_memory(&format!("a texture of {w}x{h} texels"), texels * 20)?;
        // The decoder's own allocation cap (512 MiB by default) gives way to glint's memory
        // check just made: a 16k texture is inside the limits and refused by that cap.
        let mut limits = image::Limits::no_limits();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        let mut reader = open()?.with_guessed_format().map_err(|e| e.to_string())?;
        reader.limits(limits);
        let img = reader.decode().map_err(|e| e.to_string())?.into_rgb8();
        // A table for the 256 codes: exact, and much cheaper than powf per texel.
        let lut: Vec<f32> = (0..256).map(|c| srgb_decode(c as f32 / 255.0)).collect();
        let texels = img
            .pixels()
            .map(|p| Rgb::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]))
            .collect();
        Ok(Texture { width: w, height: h, texels })
    }

    /// Number of texels held.
    pub fn texel_count(&self) -> usize {
        self.texels.len()
    }

    fn texel(&self, x: i64, y: i64) -> Rgb {
        let x = x.rem_euclid(self.width as i64) as usize;
        let y = y.rem_euclid(self.height as i64) as usize;
        self.texels[y * self.width as usize + x]
    }

    /// The bilinearly filtered value at texture coordinates `(u, v)`, repeating outside [0, 1):
    /// `u` runs left to right, `v` bottom to top (the OBJ convention), texel centres at
    /// `((i + ½)/W, 1 - (j + ½)/H)`.
    pub fn sample(&self, u: f32, v: f32) -> Rgb {
        if !(u.is_finite() && v.is_finite()) {
            return Rgb::ZERO;
        }
        let x = u as f64 * self.width as f64 - 0.5;
        let y = (1.0 - v as f64) * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0) * (1.0 - fx) + self.texel(x0 + 1, y0) * fx;
        let bottom = self.texel(x0, y0 + 1) * (1.0 - fx) + self.texel(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// A material's use of a texture: which one, and the `-s`/`-o` (or `uv_scale`) transform of the
/// coordinates, `uv' = uv·scale + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub id: u32,
    pub scale: [f32; 2],
    pub offset: [f32; 2],
}

impl TextureRef {
    pub fn new(id: u32) -> Self {
        TextureRef { id, scale: [1.0, 1.0], offset: [0.0, 0.0] }
    }

    pub fn sample(&self, textures: &[Texture], uv: [f32; 2]) -> Rgb {
        textures.get(self.id as usize).map_or(Rgb::ONE, |t| {
            t.sample(uv[0] * self.scale[0] + self.offset[0], uv[1] * self.scale[1] + self.offset[1])
        })
    }
}
