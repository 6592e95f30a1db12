//! What a load is given: where a scene comes from ([`Input`]), the format its extension names
//! ([`Format`]), the command line's options ([`LoadOptions`]), and the document a reader gets
//! ([`Doc`]); what it gives back ([`Loaded`]).

use super::error::SceneError;
use super::files::Files;
use super::formats::gltf::GltfOptions;
use super::model::Scene;
use super::report::LoadReport;
use super::reuse::Reuse;
use super::settings::RenderSettings;
use std::path::{Path, PathBuf};

/// A scene loaded: the render model, the file's render settings, and what loading it did.
pub type Loaded = (Scene, RenderSettings, LoadReport);

/// The scene a reader reads: its name in messages, its file (where it comes from one), its text
/// (for the formats read as text: TOML, NFF), and the folder its relative paths start in.
pub struct Doc<'a> {
    pub label: &'a str,
    pub path: Option<&'a Path>,
    pub text: &'a str,
    pub base: &'a Path,
    /// The gate of the files it references.
    pub files: &'a Files,
}

/// The formats of scene files, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Toml,
    Nff,
    /// A bare Wavefront OBJ: framed automatically.
    Obj,
    /// A bare PLY mesh: framed automatically, as an OBJ.
    Ply,
    /// A glTF 2.0 scene, as JSON (with its buffers) or binary.
    Gltf,
    Glb,
}

impl Format {
    /// Every format with the extension that names it.
    pub const ALL: [(Format, &'static str); 6] = [
        (Format::Toml, "toml"),
        (Format::Nff, "nff"),
        (Format::Obj, "obj"),
        (Format::Ply, "ply"),
        (Format::Gltf, "gltf"),
        (Format::Glb, "glb"),
    ];

    /// A bare mesh, framed and lit automatically.
    pub fn is_mesh(self) -> bool {
        matches!(self, Format::Obj | Format::Ply)
    }

    /// The format a file's extension names (in any case); `None` for any other extension.
    pub fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        Format::ALL.iter().find(|(_, e)| ext.eq_ignore_ascii_case(e)).map(|&(f, _)| f)
    }

    /// The format of the scene file `path`, or an error that lists the extensions glint reads.
    pub fn of_scene(path: &Path) -> Result<Format, SceneError> {
        Format::of(path).ok_or_else(|| {
            let exts: Vec<String> = Format::ALL.iter().map(|(_, e)| format!(".{e}")).collect();
            SceneError::whole(
                &path.display().to_string(),
                format!(
                    "not a scene file glint reads: scenes are known by their extension ({})",
                    exts.join(", ")
                ),
            )
        })
    }
}

/// Where a scene comes from.
#[derive(Clone, Copy, Debug)]
pub enum Input<'a> {
    /// A file; its extension says its format.
    Path(&'a Path),
    /// A TOML or NFF text in memory: `label` names it in messages, `base` is the folder its
    /// relative paths start in.
    Text { text: &'a str, label: &'a str, format: Format, base: &'a Path },
    /// The built-in default scene ([`DEFAULT_SCENE`]).
    Default,
}

impl<'a> Input<'a> {
    /// A glint TOML scene in memory; relative paths start in `base`.
    pub fn toml(text: &'a str, label: &'a str, base: &'a Path) -> Input<'a> {
        Input::Text { text, label, format: Format::Toml, base }
    }

    /// An NFF scene in memory (NFF refers to no other file).
    pub fn nff(text: &'a str, label: &'a str) -> Input<'a> {
        Input::Text { text, label, format: Format::Nff, base: Path::new(".") }
    }
}

/// How a scene is loaded, beyond where it comes from.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `--set PATH=VALUE` overrides (TOML scenes only).
    pub sets: Vec<String>,
    /// For a bare OBJ: the MTL to use instead of the file's own `mtllib`.
    pub mtl: Option<PathBuf>,
    /// `--restrict-paths`: every file the scene references must lie inside the scene's folder.
    pub restrict_paths: bool,
    /// The gate the files a scene references are read through instead of the disk's (tests and
    /// fuzzing serve them from memory).
    pub files: Option<Files>,
    /// For a glTF scene: which of its scenes and cameras (`--scene-index`, `--camera`).
    pub gltf: GltfOptions,
    /// For an animated TOML scene: the frame (`None`: frame 0). Its keys' values are set before
    /// `sets`, as `--set` would set them.
    pub frame: Option<u32>,
    /// A BVH kept from an earlier load of an animated scene (a frame sequence's), taken where
    /// the geometry is the same; `None`: none, but the file alone and the file with its `--set`s
    /// still share one. A still does not use it.
    pub reuse: Option<Reuse>,
}
