//! What loading a scene did besides building it: the reader's warnings and summary, what it read
//! and how long that took. One struct, filled by the builder as the readers work and handed over
//! with the scene.

use std::time::Duration;

/// How long reading took, split as the statistics report it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadTimes {
    pub parse: Duration,
    pub build: Duration,
}

/// What loading a scene did besides building it.
#[derive(Clone, Debug, Default)]
pub struct LoadReport {
    /// Things the reader accepted but the user should hear about.
    pub warnings: Vec<String>,
    /// What the file holds, in words, for `glint check` (glTF's nodes, instances, cameras).
    pub summary: Vec<String>,
    /// An animated scene's number of frames.
    pub frames: Option<u32>,
    /// How many mesh files were read (each once, however many entries use it).
    pub meshes_read: usize,
    /// The scene names its sampling (the `sampling` key): `--samples` then keeps it, and is held
    /// to the same rule as the file's own `samples`. Otherwise `--samples` picks the sampling
    /// (the pixel centre for 1, stratified for more), replacing a default such as NFF's corners.
    pub sampling_given: bool,
    /// The BVH was kept from an earlier load of the same geometry (`LoadOptions::reuse`).
    pub bvh_reused: bool,
    pub times: LoadTimes,
    /// The time spent reading mesh files while the scene was built, which the statistics count
    /// as parsing.
    pub read_time: Duration,
}

impl LoadReport {
    /// The report with the times of the two phases: reading (the mesh files a scene file names,
    /// read while it is built, are reading too) and building.
    pub fn timed(mut self, parse: Duration, build: Duration) -> LoadReport {
        self.times = LoadTimes { parse: parse + self.read_time, build: build.saturating_sub(self.read_time) };
        self
    }
}
