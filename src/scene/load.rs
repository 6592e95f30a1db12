//! The one way into a scene: [`load`] takes a file or text in any format glint reads, with the
//! command line's options, and gives the render model, the file's render settings and a report
//! of what reading it did. The format's reader comes from [`super::formats::reader`].

use super::error::SceneError;
use super::files::Files;
use super::formats;
use super::options::{Doc, Format, Input, LoadOptions, Loaded};
use std::path::Path;

/// The built-in default scene: a recreation of Whitted's 1980 picture (`scenes/whitted.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/whitted.toml");
/// The name the default scene goes by in messages and default output names.
pub const DEFAULT_SCENE_NAME: &str = "whitted.toml";

/// Reads and builds a scene in any format glint reads (TOML, NFF, glTF, a bare OBJ or PLY): the
/// render model, the file's render settings, what loading it did.
pub fn load(input: Input, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let (label, path, format, base) = match input {
        Input::Path(path) => {
            let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            (path.display().to_string(), Some(path), Format::of_scene(path)?, folder)
        }
        Input::Text { label, format, base, .. } => (label.to_string(), None, format, base),
        Input::Default => (DEFAULT_SCENE_NAME.to_string(), None, Format::Toml, Path::new(".")),
    };
    let files = gate(opts, base, &label)?;
    check_options(opts, format)?;
    let (read, reads_text) = formats::reader(format);
    // The scene file itself is the one the user named: read through the plain gate (regular
    // files only), whatever confines the files it references.
    let owned = match (input, reads_text) {
        (Input::Path(p), true) => Some(
            Files::default()
                .read_text(p)
                .map_err(|e| SceneError::whole(&label, format!("cannot read scene file: {e}")))?,
        ),
        _ => None,
    };
    let text = match input {
        Input::Text { text, .. } => text,
        Input::Default => super::load::DEFAULT_SCENE,
        Input::Path(_) => owned.as_deref().unwrap_or(""),
    };
    read(&Doc { label: &label, path, text, base, files: &files }, opts)
}

/// The gate for the scene's referenced files: the caller's, or the disk (confined to `folder`
/// under `--restrict-paths`).
fn gate(opts: &LoadOptions, folder: &Path, label: &str) -> Result<Files, SceneError> {
    match (&opts.files, opts.restrict_paths) {
        (Some(f), _) => Ok(f.clone()),
        (None, true) => Files::restricted(folder).map_err(|e| SceneError::whole(label, e)),
        (None, false) => Ok(Files::default()),
    }
}

/// The options that apply to one format only, refused for the others.
fn check_options(opts: &LoadOptions, format: Format) -> Result<(), SceneError> {
    if opts.mtl.is_some() && format != Format::Obj {
        return Err(SceneError::whole("--mtl", "applies to a bare .obj scene only"));
    }
    let gltf = matches!(format, Format::Gltf | Format::Glb);
    if !gltf && (opts.gltf.scene.is_some() || opts.gltf.camera.is_some()) {
        return Err(SceneError::whole("--scene-index/--camera", "apply to glTF scenes only (.gltf, .glb)"));
    }
    if opts.frame.is_some() && format != Format::Toml {
        return Err(SceneError::whole("--frame", "frames are those of a TOML scene's [animation]"));
    }
    if !opts.sets.is_empty() && format != Format::Toml {
        return Err(SceneError::whole("--set", "overrides apply to TOML scenes only"));
    }
    Ok(())
}
