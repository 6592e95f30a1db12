//! Frame sequences of an animated scene: which frames the command line asks for, and each output
//! path with its `{frame}` or `{frame:0N}` filled in. The frames themselves come one at a time
//! (`render::run`): the scene's own frame count is known from the load of the first.

use super::args::{FrameArg, RenderArgs};
use glint::limits::MAX_FRAME_DIGITS;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

/// The batch scheduler's array index (Slurm's, or a Kubernetes Indexed Job's), for `auto`.
pub fn array_index(what: &str) -> Result<u32, String> {
    let (var, v) = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
        .iter()
        .find_map(|var| std::env::var(var).ok().map(|v| (var, v)))
        .ok_or(format!("{what} is auto but neither $SLURM_ARRAY_TASK_ID nor $JOB_COMPLETION_INDEX is set"))?;
    v.trim().parse().map_err(|_| format!("${var} is \"{}\", not a whole number", glint::names::quote(&v)))
}

/// The frame `--frame` names: its number, or for `auto` the batch scheduler's array index
/// (which `--tile auto/N` cannot take as well).
pub fn frame_asked(args: &RenderArgs) -> Result<Option<u32>, String> {
    match args.frame {
        None => Ok(None),
        Some(FrameArg(Some(k))) => Ok(Some(k)),
        Some(FrameArg(None)) if args.tile.is_some_and(|t| t.index.is_none()) => {
            Err("glint: --frame auto and --tile auto/N: one array index cannot be both".into())
        }
        Some(FrameArg(None)) => array_index("--frame").map(Some).map_err(|e| format!("glint: {e}")),
    }
}

/// The frame loaded first: `--frame K`, the first of `--frames A..B`, or `None` (a still, or
/// frame 0 of an animated scene).
pub fn first_frame(args: &RenderArgs) -> Result<Option<u32>, String> {
    Ok(frame_asked(args)?.or(args.frames.map(|[a, _]| a)))
}

/// The frames to render once the scene's frame count is known (`None`: it has no animation):
/// `None` for a still, else the frames in order, `--frame K` alone, `--frames A..B`, or every
/// frame of the scene.
pub fn plan(args: &RenderArgs, frames: Option<u32>) -> Result<Option<RangeInclusive<u32>>, String> {
    if let Some(k) = frame_asked(args)? {
        return Ok(Some(k..=k));
    }
    match (args.frames, frames) {
        (None, None) => Ok(None),
        (Some(_), None) => Err("glint: --frames: the scene has no [animation]".into()),
        (None, Some(n)) => Ok(Some(0..=n.saturating_sub(1))),
        (Some([a, b]), Some(n)) if b < n => Ok(Some(a..=b)),
        (Some([_, b]), Some(n)) => {
            Err(format!("glint: --frames: frame {b} is past the scene's last frame, {}", n.saturating_sub(1)))
        }
    }
}

/// Checks that every path of a sequence of `count` frames names its frame (a path that does not
/// would be written over by each frame in turn).
pub fn check_sequence(paths: &[&Path], count: u64) -> Result<(), String> {
    if count <= 1 {
        return Ok(());
    }
    match paths.iter().find(|p| !p.to_string_lossy().contains("{frame")) {
        Some(p) => Err(format!(
            "glint: {} would hold every one of {count} frames: name the frame in it, as in out/frame_{{frame:04}}.png",
            p.display()
        )),
        None => Ok(()),
    }
}

/// `path` with `{frame}` and `{frame:0N}` replaced by `frame` (zero-padded to N digits, N at most
/// [`MAX_FRAME_DIGITS`]).
pub fn frame_path(path: &Path, frame: u32) -> Result<PathBuf, String> {
    let text = path.to_string_lossy();
    let shown = || glint::names::quote(&text);
    let mut out = String::new();
    let mut rest = &text[..];
    while let Some(i) = rest.find("{frame") {
        out.push_str(&rest[..i]);
        let end = rest[i..].find('}').ok_or_else(|| format!("glint: {}: an unclosed {{frame", shown()))? + i;
        let spec = &rest[i + 6..end];
        let bad = || {
            format!(
                "glint: {}: {{frame{}}} is not {{frame}} or {{frame:0N}} (N from 1 to {MAX_FRAME_DIGITS})",
                shown(),
                glint::names::quote(spec)
            )
        };
        match spec.strip_prefix(":0").or(spec.strip_prefix(':')) {
            None if spec.is_empty() => out.push_str(&frame.to_string()),
            Some(w) => {
                let w: usize =
                    w.parse().ok().filter(|w| (1..=MAX_FRAME_DIGITS).contains(w)).ok_or_else(bad)?;
                out.push_str(&format!("{frame:0w$}"));
            }
            None => return Err(bad()),
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(PathBuf::from(out))
}

/// `path` as frame `frame` writes it (`None`: a still, the path as given, its `{frame}`s checked).
pub fn framed(path: &Path, frame: Option<u32>) -> Result<PathBuf, String> {
    match frame {
        Some(f) => frame_path(path, f),
        None => frame_path(path, 0).map(|_| path.to_path_buf()),
    }
}
