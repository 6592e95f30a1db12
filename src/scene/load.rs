//! The one way into a scene: [`load`] takes a file or text in any format glint reads, with the
//! command line's options, and gives the render model and a report of what reading it did. Every
//! format's reader plugs in here.

use super::builder::{BuildNotes, SceneBuilder};
use super::error::{SceneError, Source};
use super::files::Files;
use super::gltf::{self, GltfOptions};
use super::model::Scene;
use super::nff;
use super::obj::bare;
use super::reuse::Reuse;
use super::sources::Lines;
use super::toml::{animation, build, overrides};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The built-in default scene: a recreation of Whitted's 1980 picture (`scenes/whitted.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/whitted.toml");
/// The name the default scene goes by in messages and default output names.
pub const DEFAULT_SCENE_NAME: &str = "whitted.toml";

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

/// How long reading took, split as the statistics report it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadTimes {
    pub parse: Duration,
    pub build: Duration,
}

/// What loading a scene did besides building it.
#[derive(Clone, Debug, Default)]
pub struct LoadReport {
    /// Things the reader accepted but the user should hear about.
    pub warnings: Vec<String>,
    /// What the file holds, in words, for `glint check` (glTF's nodes, instances, cameras).
    pub summary: Vec<String>,
    /// An animated scene's number of frames.
    pub frames: Option<u32>,
    /// How many mesh files were read (each once, however many entries use it).
    pub meshes_read: usize,
    /// The scene names its sampling (see [`BuildNotes::sampling_given`]).
    pub sampling_given: bool,
    /// The BVH was kept from an earlier load of the same geometry (`LoadOptions::reuse`).
    pub bvh_reused: bool,
    pub times: LoadTimes,
}

impl LoadReport {
    fn new(notes: BuildNotes, parse: Duration, build: Duration) -> LoadReport {
        LoadReport {
            warnings: notes.warnings,
            summary: notes.summary,
            frames: None,
            meshes_read: notes.meshes_read,
            sampling_given: notes.sampling_given,
            bvh_reused: notes.bvh_reused,
            // A scene file's mesh files are read while it is built; reading them is parsing.
            times: LoadTimes { parse: parse + notes.read_time, build: build.saturating_sub(notes.read_time) },
        }
    }
}

/// Reads and builds a scene: TOML, NFF or a bare OBJ.
pub fn load(input: Input, opts: &LoadOptions) -> Result<(Scene, LoadReport), SceneError> {
    let (text, label, format, base, files);
    let owned;
    match input {
        Input::Path(path) => {
            let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            label = path.display().to_string();
            format = Format::of_scene(path)?;
            base = folder;
            files = gate(opts, folder, &label)?;
            if format.is_mesh() {
                check_options(opts, format)?;
                if let Some(mtl) = &opts.mtl {
                    files.given(mtl).map_err(|e| SceneError::whole("--mtl", e))?;
                }
                return finish_timed(Instant::now(), || bare::read(path, opts.mtl.as_deref(), &files));
            }
            if matches!(format, Format::Gltf | Format::Glb) {
                check_options(opts, format)?;
                return finish_timed(Instant::now(), || {
                    let (mut b, summary) = gltf::bare(path, &files, &opts.gltf)?;
                    b.summary = summary;
                    Ok(b)
                });
            }
            owned = Files::default()
                .read_text(path)
                .map_err(|e| SceneError::whole(&label, format!("cannot read scene file: {e}")))?;
            text = owned.as_str();
        }
        Input::Text { text: t, label: l, format: f, base: b } => {
            (text, label, format, base) = (t, l.to_string(), f, b);
            files = gate(opts, base, &label)?;
        }
        Input::Default => {
            (text, label, format, base) =
                (DEFAULT_SCENE, DEFAULT_SCENE_NAME.to_string(), Format::Toml, Path::new("."));
            files = gate(opts, base, &label)?;
        }
    }
    check_options(opts, format)?;
    match format {
        Format::Nff => {
            let src = Source { file: &label, text };
            finish_timed(Instant::now(), || nff::parse(&src))
        }
        Format::Obj | Format::Ply | Format::Gltf | Format::Glb => {
            Err(SceneError::whole(&label, "a bare mesh or a glTF scene is read from its file"))
        }
        Format::Toml => {
            let src = Source { file: &label, text };
            let t0 = Instant::now();
            let mut read = build::read(&src)?;
            // The animation's errors are reported with the rest of the file's.
            let animation = match read.file.animation.as_ref().map(|a| animation::read(&src, a)) {
                Some(Err(e)) => {
                    read.errors.extend(e.all().into_iter().cloned().map(|mut e| {
                        e.also.clear();
                        e
                    }));
                    None
                }
                other => other.transpose()?,
            };
            if !read.errors.is_empty() {
                return build_toml(
                    read,
                    &src,
                    Lines::new(text),
                    t0,
                    &TomlContext { base, files: &files, reuse: None },
                );
            }
            let def = read;
            let (frame, keyed) = match (&animation, opts.frame) {
                (None, Some(_)) => return Err(SceneError::whole("--frame", "the scene has no [animation]")),
                (None, None) => (0, Vec::new()),
                (Some(a), f) => {
                    let f = f.unwrap_or(0);
                    if f >= a.frames {
                        return Err(SceneError::whole(
                            "--frame",
                            format!("frame {f} is past the scene's last frame, {}", a.frames - 1),
                        ));
                    }
                    (f, a.sets(f, &src)?)
                }
            };
            let sets: Vec<String> =
                keyed.iter().map(|k| k.line.clone()).chain(opts.sets.iter().cloned()).collect();
            // A keyed value that breaks the scene is its key's fault, at its frame.
            let blame = |i: usize, e: &SceneError| {
                let k = keyed.get(i)?;
                Some(src.error(k.key.clone(), format!("frame {frame}: {} (`{}`)", e.message, k.line)))
            };
            // With `--set`s the file is built twice, alone and with them: one BVH serves both
            // where the geometry is the same. The caller's is taken by an animated scene (the
            // frames of a sequence); a still without `--set`s hashes no geometry.
            let own = match (&animation, &opts.reuse) {
                (Some(_), Some(r)) => Some(r.clone()),
                _ => (!sets.is_empty()).then(Reuse::default),
            };
            let at = TomlContext { base, files: &files, reuse: own.as_ref() };
            // The file alone first, so that its own errors point into it.
            let (mut scene, mut report) = build_toml(def, &src, Lines::new(text), t0, &at)?;
            if !sets.is_empty() {
                if let Some(r) = at.reuse {
                    r.keep(scene);
                }
                let (alone, alone_reused) = (report.times, report.bvh_reused);
                (scene, report) = apply_overrides(text, &label, &sets, &at, &blame)?;
                // Both builds are the load's time (the BVH is usually the first's).
                report.times.parse += alone.parse;
                report.times.build += alone.build;
                // The second build takes the first's BVH: that is an earlier load's (a previous
                // frame's) only where the first took it from there.
                report.bvh_reused &= alone_reused;
            }
            report.frames = animation.map(|a| a.frames);
            Ok((scene, report))
        }
    }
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

/// A reader's builder finished (the BVH built), timing the two phases from `t0`.
fn finish_timed(
    t0: Instant,
    read: impl FnOnce() -> Result<SceneBuilder, SceneError>,
) -> Result<(Scene, LoadReport), SceneError> {
    let mut builder = read()?;
    // Its mesh files were read inside `read`, which is all parsing here.
    builder.read_time = Duration::ZERO;
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let (scene, notes) = builder.finish();
    Ok((scene, LoadReport::new(notes, parse, t1.elapsed())))
}

/// Where a TOML scene's build finds what it needs: the folder relative paths start in, the
/// gate of its files, and where a BVH may be kept for it.
struct TomlContext<'a> {
    base: &'a Path,
    files: &'a Files,
    reuse: Option<&'a Reuse>,
}

/// A TOML scene text: parsed into the file model, then built.
fn load_toml(text: &str, label: &str, at: &TomlContext) -> Result<(Scene, LoadReport), SceneError> {
    load_toml_placed(text, Lines::new(text), label, at)
}

/// [`load_toml`] of an edited copy of a file, places told by `lines` (of the file).
fn load_toml_placed(
    text: &str,
    lines: Lines,
    label: &str,
    at: &TomlContext,
) -> Result<(Scene, LoadReport), SceneError> {
    let src = Source { file: label, text };
    let t0 = Instant::now();
    build_toml(build::read(&src)?, &src, lines, t0, at)
}

/// Builds a parsed TOML file model whose parse began at `t0`.
fn build_toml(
    def: super::toml::recover::Read,
    src: &Source,
    lines: Lines,
    t0: Instant,
    at: &TomlContext,
) -> Result<(Scene, LoadReport), SceneError> {
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let (scene, notes) = build::build(def, src, lines, at.base, at.files, at.reuse)?;
    Ok((scene, LoadReport::new(notes, parse, t1.elapsed())))
}

/// Applies overrides to a TOML scene text that already loads, checking after each one; the
/// error of the first that breaks the scene is `blame`'s for its index, where it gives one.
fn apply_overrides(
    text: &str,
    label: &str,
    sets: &[String],
    at: &TomlContext,
    blame: &dyn Fn(usize, &SceneError) -> Option<SceneError>,
) -> Result<(Scene, LoadReport), SceneError> {
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| SceneError::whole(label, format!("cannot read scene file: {e}")))?;
    let parsed = sets.iter().map(|s| overrides::parse(s)).collect::<Result<Vec<_>, _>>()?;
    // Every override at once, one build; only where that fails are they replayed one by one,
    // to blame the first that breaks the scene (a page of overrides would otherwise cost a
    // build each, on every edit).
    let mut all = doc.clone();
    for o in &parsed {
        overrides::apply(&mut all, o)?;
    }
    let text_of =
        |doc: &toml::Table| toml::to_string(doc).map_err(|e| SceneError::whole("--set", e.to_string()));
    // Written into the file's own text where they can be, so that places (`glint explain`'s
    // sources) stay the file's; else the document written anew.
    let first = match overrides::splice(text, &parsed) {
        Some((edited, splices)) => load_toml_placed(&edited, Lines::before(text, splices), label, at),
        None => load_toml(&text_of(&all)?, label, at),
    };
    if first.is_ok() || parsed.is_empty() {
        return first;
    }
    // Each override that breaks the scene is reported and left out, so that the ones after it
    // are still checked: every independent error in one run.
    let mut errors = Vec::new();
    for (i, o) in parsed.iter().enumerate() {
        let mut next = doc.clone();
        if let Err(e) = overrides::apply(&mut next, o) {
            errors.push(blame(i, &e).unwrap_or(e));
            continue;
        }
        match load_toml(&text_of(&next)?, label, at) {
            Ok(_) => doc = next,
            Err(e) => {
                // An unknown key is the path's fault: the caret goes under its last part.
                let (col, len) = if e.message.starts_with("unknown key") {
                    (o.key_col, o.path.last().map_or(1, |k| k.chars().count()))
                } else {
                    (o.value_col, o.text.chars().count().saturating_sub(o.value_col - 1))
                };
                errors.push(blame(i, &e).unwrap_or_else(|| {
                    SceneError::at(
                        "--set",
                        1,
                        col,
                        format!("{} (in {})", e.message, crate::names::quote(&o.text)),
                        &o.text,
                        len,
                    )
                }));
            }
        }
    }
    if let Some(e) = SceneError::collect_in_order(errors) {
        return Err(e);
    }
    first
}
