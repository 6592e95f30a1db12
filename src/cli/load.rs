//! The scene a subcommand names, or the built-in default scene, through the library's one loader.

use glint::scene::{self, Input, LoadOptions, Loaded};
use std::path::PathBuf;

pub fn load(path: &Option<PathBuf>, opts: &LoadOptions) -> Result<Loaded, String> {
    let input = match path {
        Some(p) => Input::Path(p),
        None => Input::Default,
    };
    scene::load(input, opts).map_err(|e| e.to_string())
}
