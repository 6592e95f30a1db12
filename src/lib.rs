//! # glint
//!
//! A Whitted-style ray tracer for the classic local illumination model, term by term:
//! `I = ka·Ia + Σ_i S_i·Ip_i/d'_i·(kd (N·L_i) + ks (R_i·V)^n) + kr·I_r + kt·I_t`,
//! with shadow rays, recursive reflection and refraction, and the Fresnel equation as the exact
//! alternative to constant coefficients.
//!
//! Layers, bottom up: [`color`] and [`limits`]; [`geometry`] (shapes and their intersections);
//! [`camera`], [`shade`] (the model, pure), [`texture`], [`aov`]; [`light`], [`material`],
//! [`film`]; [`accel`] (the one BVH: obvhs builds it, an 8-wide tree of its own traverses it with
//! AVX, a 4-wide one where the CPU has no AVX); [`output`] (EXR and PNG); [`scene`] (the render
//! model and its readers, behind [`scene::load`]); [`trace`] (the recursion, watched by
//! recorders); [`render`] (the parallel loop, given a [`scene::RenderSettings`] beside the scene);
//! [`explain`] (one pixel's ray tree, every term the tracer's own). The library is the renderer:
//! the command line and its tools (`glint serve`, the progress bar, the bench's chart) are the
//! binary's, behind the default `cli` feature.
//!
//! ```no_run
//! use glint::{output, render, scene};
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let input = scene::Input::Path("scenes/whitted.toml".as_ref());
//!     // What is rendered, how the file says to render it, and what loading it did.
//!     let (scene, settings, _report) = scene::load(input, &scene::LoadOptions::default())?;
//!     // How is the caller's to change: a smaller image, say.
//!     let settings = scene::RenderSettings { width: 320, height: 240, ..settings };
//!     let (film, counts) = render::render(&scene, &settings, None)?;
//!     output::write(&film, "whitted.exr".as_ref(), output::Format::Exr)?;
//!     println!("{} rays", counts.total());
//!     Ok(())
//! }
//! ```

// Input must never panic the renderer: no unwrap/expect outside tests.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod accel;
pub mod aov;
pub mod camera;
pub mod color;
pub mod explain;
pub mod film;
pub mod geometry;
pub mod light;
pub mod limits;
pub mod material;
pub mod names;
pub mod output;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shade;
#[cfg(test)]
mod test_rng;
pub mod texture;
pub mod trace;

pub use color::Rgb;
pub use film::Film;
pub use scene::{Scene, SceneError};
