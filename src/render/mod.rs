//! The render loop: eye rays placed as the sampling mode asks, traced in parallel over a rayon
//! pool of the render's own (the other parallel passes, the BVH build's, the OBJ reader's and the
//! PNG conversion's, are rayon iterators where they run): [`run`] starts it and picks the mode,
//! [`rows`] is centre and stratified sampling, [`corners`] the SPD's corner grid, [`adaptive`]
//! Whitted's refinement of it; [`worker`] holds what their tasks share.
//!
//! Every pixel depends only on its coordinates (its samples are seeded from the pixel and sample
//! index, never from a thread), and work items are gathered in order, so the image and the ray
//! counts are bit-for-bit the same whatever the number of threads.

mod adaptive;
mod corners;
mod error;
mod pixel;
mod rows;
mod run;
mod view;
mod worker;

pub use error::RenderError;
pub use pixel::{pixel_samples, EyeSample, PixelSamples};
pub use rows::render_pixel;
pub use run::{pool, render, use_threads};
pub use view::{eye_point, View};
pub use worker::{Progress, Worker};
