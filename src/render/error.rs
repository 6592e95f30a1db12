//! Why a render gave no image, or not the whole of it: what a caller tells apart.

use crate::film::Film;
use crate::trace::RayCounts;

/// Why a render gave no image, or not the whole of it.
#[derive(Debug)]
pub enum RenderError {
    /// The film (or adaptive sampling's refinement) would not fit in memory.
    Memory(crate::limits::MemoryRefusal),
    /// Cancelled through its progress: what was done (rows not rendered are black, alpha 0).
    Cancelled(Box<(Film, RayCounts)>),
    /// Settings the scene cannot be rendered with (a window outside the image), or threads that
    /// could not start.
    Invalid(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Memory(m) => m.fmt(f),
            RenderError::Cancelled(_) => f.write_str("the render was cancelled"),
            RenderError::Invalid(why) => f.write_str(why),
        }
    }
}

impl std::error::Error for RenderError {}

impl From<crate::limits::MemoryRefusal> for RenderError {
    fn from(m: crate::limits::MemoryRefusal) -> Self {
        RenderError::Memory(m)
    }
}

impl From<RenderError> for String {
    fn from(e: RenderError) -> String {
        e.to_string()
    }
}
