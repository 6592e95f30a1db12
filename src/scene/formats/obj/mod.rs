//! Wavefront OBJ and MTL: glint's parallel OBJ reader (tobj for what it leaves) and the MTL
//! statements mapped onto the model.

pub mod mtl;
pub mod reader;
