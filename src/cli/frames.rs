//! Frame sequences of an animated scene: which frames the command line asks for, each output
//! path with its `{frame}` or `{frame:0N}` filled in, and the frames rendered one after another,
//! each written as soon as it is done.

use super::args::{Frame, RenderArgs};
use glint::scene::{self, Format, Reuse};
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
        Some(Frame(Some(k))) => Ok(Some(k)),
        Some(Frame(None)) if args.tile.is_some_and(|t| t.index.is_none()) => {
            Err("glint: --frame auto and --tile auto/N: one array index cannot be both".into())
        }
        Some(Frame(None)) => array_index("--frame").map(Some).map_err(|e| format!("glint: {e}")),
    }
}

/// The frames to render: `None` for a still (a scene without `[animation]` and no frame asked
/// for); else the list (`--frame K` alone, `--frames A..B`, or every frame of the scene).
pub fn plan(args: &RenderArgs) -> Result<Option<Vec<u32>>, String> {
    if let Some(k) = frame_asked(args)? {
        return Ok(Some(vec![k]));
    }
    // A file that cannot be read, or whose animation is in error, is left to the load, which
    // says so in its own words. A file that never says "animation" has none: stills are not
    // parsed an extra time to learn it.
    let frames = match &args.scene {
        Some(p) if Format::of(p) == Some(Format::Toml) => std::fs::read_to_string(p).ok().and_then(|text| {
            if !text.contains("animation") {
                return None;
            }
            let src = scene::Source { file: &p.display().to_string(), text: &text };
            let def = scene::toml::build::parse(&src).ok()?.animation?;
            scene::toml::animation::read(&src, &def).ok().map(|a| a.frames)
        }),
        _ => None,
    };
    match (args.frames, frames) {
        (None, None) => Ok(None),
        (Some(_), None) => Err("glint: --frames: the scene has no [animation]".into()),
        (None, Some(n)) => Ok(Some((0..n).collect())),
        (Some([a, b]), Some(n)) if b < n => Ok(Some((a..=b).collect())),
        (Some([_, b]), Some(n)) => {
            Err(format!("glint: --frames: frame {b} is past the scene's last frame, {}", n - 1))
        }
    }
}

/// `path` with `{frame}` and `{frame:0N}` replaced by `frame` (zero-padded to N digits).
pub fn frame_path(path: &Path, frame: u32) -> Result<PathBuf, String> {
    let text = path.to_string_lossy();
    let mut out = String::new();
    let mut rest = &text[..];
    while let Some(i) = rest.find("{frame") {
        out.push_str(&rest[..i]);
        let end =
            rest[i..].find('}').ok_or_else(|| format!("glint: {}: an unclosed {{frame", path.display()))? + i;
        let spec = &rest[i + 6..end];
        match spec.strip_prefix(":0").or(spec.strip_prefix(':')) {
            None if spec.is_empty() => out.push_str(&frame.to_string()),
            Some(w) => {
                let w: usize = w.parse().map_err(|_| {
                    format!("glint: {}: {{frame{spec}}} is not {{frame}} or {{frame:0N}}", path.display())
                })?;
                out.push_str(&format!("{frame:0w$}"));
            }
            None => {
                return Err(format!(
                    "glint: {}: {{frame{spec}}} is not {{frame}} or {{frame:0N}}",
                    path.display()
                ))
            }
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(PathBuf::from(out))
}

/// Renders `frames` one by one with `one`, each frame's outputs named by it; the BVH of one
/// frame serves the next where the geometry is the same.
pub fn render_frames(
    args: &RenderArgs,
    frames: &[u32],
    one: fn(&RenderArgs, Option<&Reuse>) -> Result<(), String>,
) -> Result<(), String> {
    let reuse = Reuse::default();
    let mut outputs = args.outputs.clone();
    if outputs.is_empty() {
        let stem = args
            .scene
            .as_deref()
            .and_then(Path::file_stem)
            .map_or("glint".into(), |s| s.to_string_lossy().into_owned());
        outputs.push(PathBuf::from(format!("{stem}_{{frame:04}}.png")));
    }
    if frames.len() > 1 {
        if let Some(p) = outputs.iter().find(|p| !p.to_string_lossy().contains("{frame")) {
            return Err(format!(
                "glint: {} would hold every one of {} frames: name the frame in it, as in out/frame_{{frame:04}}.png",
                p.display(),
                frames.len()
            ));
        }
    }
    if let Some(s) = &args.stats_json {
        if frames.len() > 1 && !s.to_string_lossy().contains("{frame") {
            return Err(format!(
                "glint: --stats-json {}: name the frame in it, as the outputs do",
                s.display()
            ));
        }
    }
    for &f in frames {
        let mut a = args.clone();
        a.frame = Some(Frame(Some(f)));
        a.outputs = outputs.iter().map(|p| frame_path(p, f)).collect::<Result<_, _>>()?;
        a.stats_json = args.stats_json.as_deref().map(|p| frame_path(p, f)).transpose()?;
        one(&a, Some(&reuse))?;
    }
    Ok(())
}
