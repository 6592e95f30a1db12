//! Whitted's recursion: at each hit the local model over every light (with shadow rays), plus the
//! reflected and the refracted ray, weighted by `kr_eff` and `kt_eff` ([`Tracer`]), watched by
//! recorders ([`Recorder`]: the term layers, explain's tree). From the bottom: `tree` the words
//! they share, `record` the recorders, `tracer` the tracer.

mod record;
mod tracer;
mod tree;

pub use record::{HitEvent, LightEvent, NoRecord, RayEvent, Recorder, TermRecorder};
pub use tracer::Tracer;
pub use tree::{At, Lineage, RayCounts, RayKind, Sample};
