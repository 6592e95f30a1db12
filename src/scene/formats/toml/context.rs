//! The state of one TOML file's build that its parts share: the checks, the builder, the errors
//! so far, the material names resolved to ids, where each entry was defined.

use super::check::Check;
use crate::names::{closest_name, quote};
use crate::scene::builder::SceneBuilder;
use crate::scene::error::SceneError;
use crate::scene::sources::Lines;
use std::collections::HashMap;
use std::path::Path;
use toml::Spanned;

/// Resolves material names to ids.
pub(super) struct Materials<'a> {
    pub(super) ids: HashMap<&'a str, u32>,
}

impl Materials<'_> {
    pub(super) fn resolve(
        &self,
        name: &Option<Spanned<String>>,
        builder: &mut SceneBuilder,
        check: &Check,
    ) -> Result<u32, SceneError> {
        match name {
            None => Ok(builder.default_material()),
            Some(n) => self.ids.get(n.get_ref().as_str()).copied().ok_or_else(|| {
                let mut msg = format!("unknown material \"{}\"", quote(n.get_ref()));
                if let Some(best) = closest_name(n.get_ref(), self.ids.keys().copied()) {
                    msg.push_str(&format!(" (did you mean \"{best}\"?)"));
                }
                check.err(n.span(), msg)
            }),
        }
    }
}

/// The build of one file: its checks, the builder, and every error found so far (each item is
/// checked even after one fails, so that one run reports every independent mistake).
pub(super) struct Build<'a> {
    pub(super) check: Check<'a>,
    pub(super) b: SceneBuilder,
    pub(super) errors: Vec<SceneError>,
    pub(super) materials: Materials<'a>,
    /// The folder relative paths start in.
    pub(super) base: &'a Path,
    /// The file's lines and its id among the scene's sources: where each entry was defined.
    pub(super) lines: Lines<'a>,
    pub(super) file: u32,
}

impl<'a> Build<'a> {
    /// Runs `f` on each item, keeping its error and going on.
    pub(super) fn each<T>(
        &mut self,
        items: &[T],
        mut f: impl FnMut(&mut Self, &T) -> Result<(), SceneError>,
    ) {
        for item in items {
            if let Err(e) = f(self, item) {
                self.errors.push(e);
            }
        }
    }

    /// The primitives added from now on come from the entry at byte `offset` of the file.
    pub(super) fn source(&mut self, offset: usize) {
        let (line, col) = self.lines.at(offset);
        self.b.source(self.file, line, col);
    }

    pub(super) fn material(&mut self, name: &Option<Spanned<String>>) -> Result<u32, SceneError> {
        self.materials.resolve(name, &mut self.b, &self.check)
    }
}
