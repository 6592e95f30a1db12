//! Scenes: the render model ([`Scene`]), how it is assembled ([`SceneBuilder`]), and the readers
//! of scene files that feed it, all behind one entry point, [`load`].
//!
//! The scene file model is not the render model: a file holds names, optional values and spans;
//! the render model holds ids, resolved coefficients and a built BVH.

pub mod builder;
pub mod error;
pub mod files;
pub mod gltf;
pub mod load;
pub mod model;
pub mod nff;
pub mod obj;
pub mod reuse;
pub mod settings;
pub mod sources;
pub mod toml;

pub use builder::{BuildNotes, PolygonOutcome, SceneBuilder, TriangleSink};
pub use error::{SceneError, Source};
pub use files::Files;
pub use load::{load, Format, Input, LoadOptions, LoadReport, LoadTimes, DEFAULT_SCENE, DEFAULT_SCENE_NAME};
pub use model::{InstanceInfo, MeshGeom, PrimInfo, Scene, Surface, NONE};
pub use obj::bare::auto_camera;
pub use reuse::Reuse;
pub use settings::{ImageField, ImageSettings, Sampling, Window};
pub use sources::{Lines, Origin, Place, Sources};
