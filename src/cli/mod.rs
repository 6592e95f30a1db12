//! The binary's own modules: the command line, one module a subcommand, the progress display
//! (the only indicatif importer) and the statistics a render prints and writes.

pub mod args;
pub mod bench;
pub mod check;
pub mod explain;
pub mod frames;
pub mod load;
pub mod merge;
pub mod progress;
pub mod render;
pub mod serve;
pub mod stats;
