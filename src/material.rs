//! Materials of the render model: the coefficients of the local model plus Whitted's ray weights.

use crate::color::Rgb;
use crate::texture::{Texture, TextureRef};

/// A material with every coefficient resolved (defaults applied, names gone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflection `ka`.
    pub ka: Rgb,
    /// Diffuse reflection `kd`.
    pub kd: Rgb,
    /// Specular coefficient `ks` (replaced by the Fresnel reflectance when `fresnel`).
    pub ks: Rgb,
    /// Phong exponent `n`.
    pub n: f32,
    /// Weight of the reflected ray `kr`.
    pub kr: Rgb,
    /// Weight of the transmitted ray `kt`; also the transmission of shadow rays crossing the surface.
    pub kt: Rgb,
    /// Index of refraction `μ` of the inside (the outside is 1).
    pub ior: f32,
    /// Use the Fresnel equation instead of the constants `ks`, `kr`, `kt` alone.
    pub fresnel: bool,
    /// An optional checker pattern alternating `ka`, `kd` with its own.
    pub checker: Option<Checker>,
    /// Phong's or Blinn's highlight.
    pub highlight: crate::shade::Highlight,
    /// Textures multiplying `ka`, `kd` and `ks` (MTL's map_Ka, map_Kd, map_Ks).
    pub ka_texture: Option<TextureRef>,
    pub kd_texture: Option<TextureRef>,
    pub ks_texture: Option<TextureRef>,
    /// No lighting at all: the colour is `kd` (MTL's illum 0).
    pub unlit: bool,
    /// Light the surface gives off, added to the ambient term (glTF's `emissiveFactor`).
    pub emission: Rgb,
}

/// A checker pattern over the surface's texture coordinates: squares of side `1/squares` in u and v;
/// a square whose `floor(u·squares) + floor(v·squares)` is odd takes the checker's `ka` and `kd`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    pub squares: f32,
    pub ka: Rgb,
    pub kd: Rgb,
}

impl Default for Material {
    /// The default material: a matte grey, `kd = ka = 0.8`.
    fn default() -> Self {
        let kd = Rgb::splat(0.8);
        Material {
            ka: kd,
            kd,
            ks: Rgb::ZERO,
            n: 32.0,
            kr: Rgb::ZERO,
            kt: Rgb::ZERO,
            ior: 1.5,
            fresnel: false,
            checker: None,
            highlight: crate::shade::Highlight::Phong,
            ka_texture: None,
            kd_texture: None,
            ks_texture: None,
            unlit: false,
            emission: Rgb::ZERO,
        }
    }
}

impl Material {
    /// The ambient term `ka·Ia`, plus the light the surface gives off.
    #[inline]
    pub fn ambient_term(&self, ka: Rgb, ia: Rgb) -> Rgb {
        crate::shade::ambient(ka, ia) + self.emission
    }

    /// Whether anything about the material varies over the surface's texture coordinates (a
    /// checker or a texture): where nothing does, the hit's coordinates need not be computed (a
    /// sphere's cost an `atan2` and an `acos`, a twentieth of a render of spheres).
    #[inline]
    pub fn uses_uv(&self) -> bool {
        self.checker.is_some()
            || self.ka_texture.is_some()
            || self.kd_texture.is_some()
            || self.ks_texture.is_some()
    }

    /// `(ka, kd, ks)` at texture coordinates `uv`: the checker's pair where it applies, each
    /// multiplied by its texture.
    #[inline]
    pub fn coefficients_at(&self, uv: [f32; 2], textures: &[Texture]) -> (Rgb, Rgb, Rgb) {
        let (mut ka, mut kd) = match self.checker {
            Some(c) => {
                let parity = (uv[0] * c.squares).floor() + (uv[1] * c.squares).floor();
                if parity.rem_euclid(2.0) >= 1.0 {
                    (c.ka, c.kd)
                } else {
                    (self.ka, self.kd)
                }
            }
            None => (self.ka, self.kd),
        };
        let mut ks = self.ks;
        if let Some(t) = self.ka_texture {
            ka *= t.sample(textures, uv);
        }
        if let Some(t) = self.kd_texture {
            kd *= t.sample(textures, uv);
        }
        if let Some(t) = self.ks_texture {
            ks *= t.sample(textures, uv);
        }
        (ka, kd, ks)
    }
}
