//! RGB colour: linear, HDR, unbounded. The sRGB curve lives only in `output`.

/// A linear RGB triple (light intensity or a reflection coefficient per channel).
pub type Rgb = glam::Vec3;

/// True when every channel is exactly zero: such a weight spawns no ray.
#[inline]
pub fn is_black(c: Rgb) -> bool {
    c == Rgb::ZERO
}
