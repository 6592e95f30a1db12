//! glint's own TOML scene files: `file` mirrors the text (serde structs with spans), `build`
//! checks it and resolves names to ids, `overrides` applies `--set PATH=VALUE`, `controls`
//! lists what a live page may override.

pub mod animation;
pub mod build;
mod check;
mod context;
pub mod controls;
pub mod file;
pub mod load;
pub mod overrides;
pub mod recover;
mod schema;
mod shapes;
mod view;
