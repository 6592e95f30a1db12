//! Materials of the render model: the coefficients of the local model plus Whitted's ray weights.

use crate::color::Rgb;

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
        }
    }
}

impl Material {
    /// `(ka, kd)` at texture coordinates `uv`.
    #[inline]
    pub fn ka_kd_at(&self, uv: [f32; 2]) -> (Rgb, Rgb) {
        match self.checker {
            Some(c) => {
                let parity = (uv[0] * c.squares).floor() + (uv[1] * c.squares).floor();
                if parity.rem_euclid(2.0) >= 1.0 {
                    (c.ka, c.kd)
                } else {
                    (self.ka, self.kd)
                }
            }
            None => (self.ka, self.kd),
        }
    }
}
