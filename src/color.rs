//! RGB colour: linear, HDR, unbounded; and the sRGB transfer function both ways, which only the
//! readers of 8-bit images and the writers of display images use.

/// A linear RGB triple (light intensity or a reflection coefficient per channel).
pub type Rgb = glam::Vec3;

/// True when every channel is exactly zero: such a weight spawns no ray.
#[inline]
pub fn is_black(c: Rgb) -> bool {
    c == Rgb::ZERO
}

/// The sRGB transfer function (IEC 61966-2-1), linear [0, 1] to encoded [0, 1]:
/// `12.92·c` below 0.0031308, else `1.055·c^(1/2.4) - 0.055`.
#[inline]
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse sRGB transfer function (IEC 61966-2-1): encoded [0, 1] to linear.
#[inline]
pub fn srgb_decode(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
