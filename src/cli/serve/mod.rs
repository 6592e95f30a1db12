//! `glint serve`: a local web page for working on a scene. The scene is rendered whenever it or
//! a file it reads changes, or the page changes an override; the page shows the frames as they
//! come (a coarse preview first), any layer, and why a clicked pixel has its colour.
//!
//! From the bottom: [`live`] is the state the threads share, [`http`] the framing of requests
//! and answers; [`renderer`] the render loop, [`watch`] the file watcher, [`routes`] the routes;
//! [`server`] starts them all and takes the connections (a thread each, so that event streams
//! held open do not hold up the rest); [`command`] is the subcommand, the scene loaded as
//! `glint render` with the same options would load it.

mod command;
mod http;
mod live;
mod renderer;
mod routes;
mod server;
mod watch;

pub use command::run;
