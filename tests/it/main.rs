//! glint's integration tests, one module a subject, in one test binary: each file of its own
//! binary linked the library again (30 links of a debug-info build were most of a fresh clone's
//! test time). What each module tests: docs/testing.md.

#[path = "common/brute.rs"]
mod brute;
mod common;
#[path = "common/rng.rs"]
mod rng;
#[path = "support/run.rs"]
mod run;
#[path = "support/server.rs"]
mod server;
#[path = "../fuzz/targets.rs"]
mod targets;

mod accel;
mod adaptive;
mod animation;
mod aov;
mod area_light;
mod bench;
mod blender;
mod browser;
mod camera;
mod cli;
mod cone;
mod edges;
mod explain;
mod fuzz_replay;
mod gltf;
mod images;
mod lens;
mod mesh;
mod model;
mod mtl;
mod nff;
mod ply;
mod polygon;
mod props;
mod region;
mod robust;
mod rough;
mod scenes;
mod serve;
mod spd;
mod texture;
