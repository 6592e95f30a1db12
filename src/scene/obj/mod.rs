//! Mesh files: Wavefront OBJ and MTL (glint's parallel OBJ reader, tobj for what it leaves, the
//! MTL statements mapped onto the model) and PLY, added to a scene (flattened or instanced).

pub mod bare;
pub(crate) mod guard;
pub mod mesh;
pub mod mtl;
mod ply;
mod ply_binary;
pub mod reader;
