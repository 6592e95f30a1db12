//! Checks of single values of a TOML scene: finite, in range, not zero; each error points at the
//! value's span.

use super::file::{Num3, Vec3Def};
use crate::color::Rgb;
use crate::scene::error::{SceneError, Source};
use glam::{Vec3, Vec3A};
use std::ops::Range;
use toml::Spanned;

/// Checks of single values, each pointing at the value's span.
pub(super) struct Check<'a> {
    pub src: &'a Source<'a>,
}

impl Check<'_> {
    pub fn err(&self, span: Range<usize>, msg: impl Into<String>) -> SceneError {
        self.src.error(span, msg)
    }

    pub fn finite(&self, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("{what} must be a finite number, not {x}")))
        }
    }

    /// A finite number that is not negative.
    pub fn non_negative(&self, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
        let x = self.finite(v, what)?;
        if x < 0.0 {
            return Err(self.err(v.span(), format!("{what} must not be negative, not {x}")));
        }
        Ok(x)
    }

    pub fn vec3(&self, v: &Vec3Def, what: &str) -> Result<Vec3A, SceneError> {
        self.triple(v.span(), *v.get_ref(), what)
    }

    pub fn triple(&self, span: Range<usize>, a: [f32; 3], what: &str) -> Result<Vec3A, SceneError> {
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vec3A::from_array(a))
        } else {
            Err(self.err(span, format!("{what} must be finite numbers, not {a:?}")))
        }
    }

    /// A colour or coefficient: finite and non-negative in every channel.
    pub fn rgb(&self, span: Range<usize>, a: [f32; 3], what: &str) -> Result<Rgb, SceneError> {
        let v = self.triple(span.clone(), a, what)?;
        if v.min_element() < 0.0 {
            return Err(self.err(span, format!("{what} must not be negative, not {a:?}")));
        }
        Ok(Vec3::from(v))
    }

    pub fn rgb_def(&self, v: &Vec3Def, what: &str) -> Result<Rgb, SceneError> {
        self.rgb(v.span(), *v.get_ref(), what)
    }

    pub fn coef(&self, v: &Spanned<Num3>, what: &str) -> Result<Rgb, SceneError> {
        self.rgb(v.span(), v.get_ref().to_array(), what)
    }

    pub fn direction(&self, v: &Vec3Def, what: &str) -> Result<Vec3A, SceneError> {
        let d = self.vec3(v, what)?;
        d.try_normalize().ok_or_else(|| self.err(v.span(), format!("{what} must not be a zero vector")))
    }
}
