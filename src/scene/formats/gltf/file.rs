//! A glTF document with its data: the JSON (or GLB) parsed and validated by the gltf crate, each
//! buffer from the GLB's binary chunk, a `data:` URI or a file beside it (read through the gate,
//! so `--restrict-paths` confines them as it does OBJ files), held to its declared length; and
//! every accessor a primitive uses checked to lie inside its buffer before it is read.

use crate::scene::files::Files;
use base64::Engine;
use std::path::Path;

/// The document and its buffers' bytes, by buffer index.
pub struct Doc {
    pub doc: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
    /// The folder its URIs are relative to.
    pub base: std::path::PathBuf,
}

/// The bytes of a `data:` URI (base64 only, as glTF writes them), or of a file relative to `base`.
pub fn uri_bytes(uri: &str, base: &Path, files: &Files) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest.split_once(";base64,").ok_or("a data: URI that is not base64")?;
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| format!("a bad base64 data: URI: {e}"));
    }
    let path = files.resolve(base, &crate::names::percent_decode(uri, false))?;
    files.read(&path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads and validates the document at `path` and its buffers.
pub fn open(path: &Path, files: &Files) -> Result<Doc, String> {
    let bytes = files.read(path)?;
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(describe)?;
    let base = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let mut blob = gltf.blob;
    let mut buffers = Vec::new();
    for buffer in gltf.document.buffers() {
        let at = format!("buffers[{}]", buffer.index());
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                blob.take().ok_or_else(|| format!("{at}: the GLB has no binary chunk"))?
            }
            gltf::buffer::Source::Uri(uri) => {
                uri_bytes(uri, &base, files).map_err(|e| format!("{at}: {e}"))?
            }
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "{at}: holds {} bytes, fewer than its byteLength {}",
                data.len(),
                buffer.length()
            ));
        }
        buffers.push(data);
    }
    Ok(Doc { doc: gltf.document, buffers, base })
}

/// The crate's error, its JSON paths kept: `meshes[0].primitives[0].indices: Index out of range`.
fn describe(e: gltf::Error) -> String {
    match e {
        gltf::Error::Validation(list) => {
            let all: Vec<String> = list.iter().map(|(path, err)| format!("{path}: {err}")).collect();
            format!("invalid glTF: {}", all.join("; "))
        }
        other => format!("not a glTF file glint can read: {other}"),
    }
}

/// Checks that accessor `a` lies inside its buffer view and the view inside its buffer, so that
/// reading it cannot run past the data; sparse accessors are refused (no exporter glint meets
/// writes them for geometry).
pub fn check_accessor(a: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<(), String> {
    let at = format!("accessors[{}]", a.index());
    if a.sparse().is_some() {
        return Err(format!("{at}: sparse accessors are not read"));
    }
    let Some(view) = a.view() else { return Err(format!("{at}: has no bufferView")) };
    let data = buffers.get(view.buffer().index()).ok_or_else(|| format!("{at}: its buffer is missing"))?;
    let view_end = view.offset().checked_add(view.length()).filter(|&e| e <= data.len());
    let view_end =
        view_end.ok_or_else(|| format!("bufferViews[{}]: runs past the end of its buffer", view.index()))?;
    let stride = view.stride().unwrap_or(a.size());
    if stride < a.size() {
        return Err(format!(
            "bufferViews[{}].byteStride: {stride} is smaller than an element of {at}, {} bytes",
            view.index(),
            a.size()
        ));
    }
    let need = match a.count() {
        0 => Some(0),
        n => (n - 1).checked_mul(stride).and_then(|v| v.checked_add(a.size())),
    }
    .and_then(|v| v.checked_add(a.offset()))
    .and_then(|v| v.checked_add(view.offset()));
    match need {
        Some(end) if end <= view_end => Ok(()),
        _ => Err(format!(
            "{at}: {} elements of {} bytes run past the end of bufferViews[{}]",
            a.count(),
            a.size(),
            view.index()
        )),
    }
}
