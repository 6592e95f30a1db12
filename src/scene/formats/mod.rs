//! Every format glint reads, each a reader of one signature ([`Reader`]): the document, with the
//! load's options, to the render model, the file's render settings and the report. `scene::load`
//! takes the reader from [`reader`] (`readers.rs`, the table) by the format its file's extension
//! names.
//!
//! `toml/` glint's own scenes; `nff.rs` Eric Haines' Neutral File Format; `gltf/` glTF 2.0;
//! `obj/` Wavefront OBJ and MTL, `ply/` PLY, both read into one mesh form that `mesh.rs` adds to
//! a scene (flattened or instanced); `bare.rs` a bare mesh as a scene (framed and lit, as glTF
//! files without a camera or lights are too); `guard.rs` the net under other crates' readers.

pub mod bare;
pub mod gltf;
pub(crate) mod guard;
pub mod mesh;
pub mod nff;
pub mod obj;
pub mod ply;
pub mod readers;
pub mod toml;

pub use readers::{reader, Reader};
