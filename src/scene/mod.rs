//! Scenes: the render model ([`Scene`]), how it is assembled ([`SceneBuilder`]), and the readers
//! of scene files that feed it, all behind one entry point, [`load`].
//!
//! The scene file model is not the render model: a file holds names, optional values and spans;
//! the render model holds ids, resolved coefficients and a built BVH.

pub mod builder;
pub mod error;
pub mod files;
pub mod formats;
pub mod load;
pub mod model;
pub mod options;
pub mod report;
pub mod reuse;
pub mod settings;
pub mod sources;

pub use builder::{PolygonOutcome, SceneBuilder, TriangleSink};
pub use error::{SceneError, Source};
pub use files::Files;
pub use load::{load, DEFAULT_SCENE, DEFAULT_SCENE_NAME};
pub use model::{InstanceInfo, MeshGeom, PrimInfo, Scene, Surface, NONE};
pub use options::{Doc, Format, Input, LoadOptions, Loaded};
pub use report::{LoadReport, LoadTimes};
pub use reuse::Reuse;
pub use settings::{ImageField, RenderSettings, Sampling, Window};
pub use sources::{Lines, Origin, Place, Sources};
