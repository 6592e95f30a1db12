//! glTF 2.0 scenes (`.gltf` with its buffers and images, or binary `.glb`), read by the gltf
//! crate: [`file`] the document, its buffers and images through the scene's file gate, every
//! accessor checked to fit its buffer; [`nodes`] the node hierarchy onto the builder (meshes,
//! instances, the camera, the lights); [`materials`] `pbrMetallicRoughness` onto the model.

mod file;
mod materials;
mod nodes;

pub use nodes::{bare, read, Found, GltfOptions};
