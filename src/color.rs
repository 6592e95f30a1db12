//! RGB colour: linear, HDR, unbounded; the sRGB transfer function both ways, which only the
//! readers of 8-bit images and the writers of display images use; and the display transform
//! (exposure, a tone map, the sRGB curve) that a PNG applies and adaptive sampling compares under.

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

/// How linear values are mapped for display (PNG only; EXR stays linear and unscaled).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemap {
    /// Clamp to [0, 1].
    #[default]
    Clamp,
    /// Reinhard's `c / (1 + c)` per channel (Reinhard et al., "Photographic Tone Reproduction", 2002).
    Reinhard,
    /// The ACES filmic curve as fitted by Narkowicz (2015):
    /// `c (2.51 c + 0.03) / (c (2.43 c + 0.59) + 0.14)`.
    Aces,
}

impl Tonemap {
    pub fn parse(s: &str) -> Result<Tonemap, String> {
        match s {
            "clamp" => Ok(Tonemap::Clamp),
            "reinhard" => Ok(Tonemap::Reinhard),
            "aces" => Ok(Tonemap::Aces),
            _ => Err(format!("unknown tone map \"{s}\" (use clamp, reinhard or aces)")),
        }
    }

    /// The display value of a linear value (then clamped to [0, 1] and sRGB encoded).
    #[inline]
    pub fn apply(self, c: f32) -> f32 {
        let c = c.max(0.0);
        match self {
            Tonemap::Clamp => c,
            Tonemap::Reinhard => c / (1.0 + c),
            Tonemap::Aces => c * (2.51 * c + 0.03) / (c * (2.43 * c + 0.59) + 0.14),
        }
    }
}

/// The display transform of a PNG: a linear value times `2^exposure`, tone mapped, clamped to
/// [0, 1] (NaN to 0), then the sRGB curve. Adaptive sampling compares colours under it, so that
/// it refines where the picture shows a difference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Display {
    pub exposure: f32,
    pub tonemap: Tonemap,
}

impl Display {
    /// The display values of a colour.
    #[inline]
    pub fn rgb(self, c: Rgb) -> Rgb {
        self.map(c, srgb_encode)
    }

    /// The display values of a colour within [`SRGB_NEAR`] of [`Display::rgb`]'s, the sRGB curve
    /// taken from [`srgb_encode_near`].
    #[inline]
    pub fn rgb_near(self, c: Rgb) -> Rgb {
        self.map(c, srgb_encode_near)
    }

    /// Each channel exposed, tone mapped, clamped to [0, 1] (NaN to 0), then through `curve`.
    #[inline]
    fn map(self, c: Rgb, curve: impl Fn(f32) -> f32) -> Rgb {
        let scale = self.exposure.exp2();
        let channel = |c: f32| {
            let t = self.tonemap.apply(c * scale);
            curve(if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) })
        };
        Rgb::new(channel(c.x), channel(c.y), channel(c.z))
    }
}

/// How far [`srgb_encode_near`] may be from [`srgb_encode`]: the interpolation's error,
/// `h²/8·max|f''|` with `h = 1/4096`, is largest just above the curve's knee (1.8e-5 there),
/// with room for rounding.
pub const SRGB_NEAR: f32 = 2.5e-5;

/// Intervals of [0, 1] in [`srgb_encode_near`]'s table.
const NEAR_STEPS: usize = 4096;

/// [`srgb_encode`] of `c` in [0, 1] within [`SRGB_NEAR`], by linear interpolation in a table of
/// 4097 values of it: a tenth of the `powf`'s cost.
#[inline]
pub fn srgb_encode_near(c: f32) -> f32 {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let t =
        TABLE.get_or_init(|| (0..=NEAR_STEPS).map(|k| srgb_encode(k as f32 / NEAR_STEPS as f32)).collect());
    let x = c.clamp(0.0, 1.0) * NEAR_STEPS as f32;
    let k = (x as usize).min(NEAR_STEPS - 1);
    let f = x - k as f32;
    t[k] + (t[k + 1] - t[k]) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_near_curve_is_within_its_bound() {
        let one = 1.0f32.to_bits();
        let knee = 0.0031308f32.to_bits();
        // Every 97th float of [0, 1], and every float near the knee, where the error is largest.
        let around_knee = knee.saturating_sub(1 << 16)..knee + (1 << 16);
        let mut worst = 0.0f32;
        for bits in (0..=one).step_by(97).chain(around_knee) {
            let c = f32::from_bits(bits);
            worst = worst.max((srgb_encode_near(c) - srgb_encode(c)).abs());
        }
        assert!(worst <= SRGB_NEAR, "{worst}");
        assert!(worst > SRGB_NEAR / 10.0, "the bound is far from the error: {worst}");
    }
}
