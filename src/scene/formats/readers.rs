//! The table of readers: the reader of each format, each of one signature ([`Reader`]): the
//! document, with the load's options, to the render model, the file's render settings and the
//! report.

use super::{bare, gltf, nff, toml};
use crate::scene::builder::SceneBuilder;
use crate::scene::error::{SceneError, Source};
use crate::scene::options::{Doc, Format, LoadOptions, Loaded};
use std::time::{Duration, Instant};

/// A reader: a document of its format, with the load's options, to the render model.
pub type Reader = fn(&Doc, &LoadOptions) -> Result<Loaded, SceneError>;

/// The reader of `format`, and whether it reads the document's text (TOML, NFF) or its file
/// (meshes and glTF read their bytes through the gate themselves).
pub fn reader(format: Format) -> (Reader, bool) {
    match format {
        Format::Toml => (toml::load::read, true),
        Format::Nff => (read_nff, true),
        Format::Obj | Format::Ply => (read_bare, false),
        Format::Gltf | Format::Glb => (read_gltf, false),
    }
}

fn read_nff(doc: &Doc, _: &LoadOptions) -> Result<Loaded, SceneError> {
    finished(Instant::now(), || nff::parse(&Source { file: doc.label, text: doc.text }))
}

fn read_bare(doc: &Doc, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let path = file_of(doc)?;
    if let Some(mtl) = &opts.mtl {
        doc.files.given(mtl).map_err(|e| SceneError::whole("--mtl", e))?;
    }
    finished(Instant::now(), || bare::read(path, opts.mtl.as_deref(), doc.files))
}

fn read_gltf(doc: &Doc, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let path = file_of(doc)?;
    finished(Instant::now(), || gltf::bare(path, doc.files, &opts.gltf))
}

/// The file a format read from its file is in.
fn file_of<'a>(doc: &Doc<'a>) -> Result<&'a std::path::Path, SceneError> {
    doc.path.ok_or_else(|| SceneError::whole(doc.label, "a bare mesh or a glTF scene is read from its file"))
}

/// A reader's builder finished (the BVH built), timing the two phases from `t0`.
fn finished(
    t0: Instant,
    read: impl FnOnce() -> Result<SceneBuilder, SceneError>,
) -> Result<Loaded, SceneError> {
    let builder = read()?;
    // Its mesh files were read inside `read`, which is all reading here.
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let (scene, settings, mut report) = builder.finish();
    report.read_time = Duration::ZERO;
    Ok((scene, settings, report.timed(parse, t1.elapsed())))
}
