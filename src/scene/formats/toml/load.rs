//! A TOML scene loaded: its file model read, its animation's keys for the frame asked for and
//! the command line's `--set`s applied (each that breaks the scene blamed on itself, a keyed one
//! on its key), built, the BVH shared by the file alone and the file with its overrides.

use super::{animation, build, overrides};
use crate::scene::error::{SceneError, Source};
use crate::scene::files::Files;
use crate::scene::options::{Doc, LoadOptions, Loaded};
use crate::scene::reuse::Reuse;
use crate::scene::sources::Lines;
use std::path::Path;
use std::time::Instant;

/// Reads and builds the TOML scene `doc` with the load's options.
pub fn read(doc: &Doc, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let (label, text, base, files) = (doc.label, doc.text, doc.base, doc.files);
    let src = Source { file: label, text };
    let t0 = Instant::now();
    let mut read = build::read(&src)?;
    // The animation's errors are reported with the rest of the file's.
    let animation = match read.file.animation.as_ref().map(|a| animation::read(&src, a)) {
        Some(Err(e)) => {
            read.errors.extend(e.all().into_iter().cloned().map(|mut e| {
                e.also.clear();
                e
            }));
            None
        }
        other => other.transpose()?,
    };
    if !read.errors.is_empty() {
        return build_toml(read, &src, Lines::new(text), t0, &TomlContext { base, files, reuse: None });
    }
    let def = read;
    let (frame, keyed) = match (&animation, opts.frame) {
        (None, Some(_)) => return Err(SceneError::whole("--frame", "the scene has no [animation]")),
        (None, None) => (0, Vec::new()),
        (Some(a), f) => {
            let f = f.unwrap_or(0);
            if f >= a.frames {
                return Err(SceneError::whole(
                    "--frame",
                    format!("frame {f} is past the scene's last frame, {}", a.frames - 1),
                ));
            }
            (f, a.sets(f, &src)?)
        }
    };
    let sets: Vec<String> = keyed.iter().map(|k| k.line.clone()).chain(opts.sets.iter().cloned()).collect();
    // A keyed value that breaks the scene is its key's fault, at its frame.
    let blame = |i: usize, e: &SceneError| {
        let k = keyed.get(i)?;
        Some(src.error(k.key.clone(), format!("frame {frame}: {} (`{}`)", e.message, k.line)))
    };
    // With `--set`s the file is built twice, alone and with them: one BVH serves both
    // where the geometry is the same. The caller's is taken by an animated scene (the
    // frames of a sequence); a still without `--set`s hashes no geometry.
    let own = match (&animation, &opts.reuse) {
        (Some(_), Some(r)) => Some(r.clone()),
        _ => (!sets.is_empty()).then(Reuse::default),
    };
    let at = TomlContext { base, files, reuse: own.as_ref() };
    // The file alone first, so that its own errors point into it.
    let (mut scene, mut settings, mut report) = build_toml(def, &src, Lines::new(text), t0, &at)?;
    if !sets.is_empty() {
        if let Some(r) = at.reuse {
            r.keep(scene);
        }
        let (alone, alone_reused) = (report.times, report.bvh_reused);
        (scene, settings, report) = apply_overrides(text, label, &sets, &at, &blame)?;
        // Both builds are the load's time (the BVH is usually the first's).
        report.times.parse += alone.parse;
        report.times.build += alone.build;
        // The second build takes the first's BVH: that is an earlier load's (a previous
        // frame's) only where the first took it from there.
        report.bvh_reused &= alone_reused;
    }
    report.frames = animation.map(|a| a.frames);
    Ok((scene, settings, report))
}

/// Where a TOML scene's build finds what it needs: the folder relative paths start in, the
/// gate of its files, and where a BVH may be kept for it.
struct TomlContext<'a> {
    base: &'a Path,
    files: &'a Files,
    reuse: Option<&'a Reuse>,
}

/// A TOML scene text: parsed into the file model, then built.
fn load_toml(text: &str, label: &str, at: &TomlContext) -> Result<Loaded, SceneError> {
    load_toml_placed(text, Lines::new(text), label, at)
}

/// [`load_toml`] of an edited copy of a file, places told by `lines` (of the file).
fn load_toml_placed(text: &str, lines: Lines, label: &str, at: &TomlContext) -> Result<Loaded, SceneError> {
    let src = Source { file: label, text };
    let t0 = Instant::now();
    build_toml(build::read(&src)?, &src, lines, t0, at)
}

/// Builds a parsed TOML file model whose parse began at `t0`.
fn build_toml(
    def: super::recover::Read,
    src: &Source,
    lines: Lines,
    t0: Instant,
    at: &TomlContext,
) -> Result<Loaded, SceneError> {
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let (scene, settings, report) = build::build(def, src, lines, at.base, at.files, at.reuse)?;
    Ok((scene, settings, report.timed(parse, t1.elapsed())))
}

/// Applies overrides to a TOML scene text that already loads, checking after each one; the
/// error of the first that breaks the scene is `blame`'s for its index, where it gives one.
fn apply_overrides(
    text: &str,
    label: &str,
    sets: &[String],
    at: &TomlContext,
    blame: &dyn Fn(usize, &SceneError) -> Option<SceneError>,
) -> Result<Loaded, SceneError> {
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| SceneError::whole(label, format!("cannot read scene file: {e}")))?;
    let parsed = sets.iter().map(|s| overrides::parse(s)).collect::<Result<Vec<_>, _>>()?;
    // Every override at once, one build; only where that fails are they replayed one by one,
    // to blame the first that breaks the scene (a page of overrides would otherwise cost a
    // build each, on every edit).
    let mut all = doc.clone();
    for o in &parsed {
        overrides::apply(&mut all, o)?;
    }
    let text_of =
        |doc: &toml::Table| toml::to_string(doc).map_err(|e| SceneError::whole("--set", e.to_string()));
    // Written into the file's own text where they can be, so that places (`glint explain`'s
    // sources) stay the file's; else the document written anew.
    let first = match overrides::splice(text, &parsed) {
        Some((edited, splices)) => load_toml_placed(&edited, Lines::before(text, splices), label, at),
        None => load_toml(&text_of(&all)?, label, at),
    };
    if first.is_ok() || parsed.is_empty() {
        return first;
    }
    // Each override that breaks the scene is reported and left out, so that the ones after it
    // are still checked: every independent error in one run.
    let mut errors = Vec::new();
    for (i, o) in parsed.iter().enumerate() {
        let mut next = doc.clone();
        if let Err(e) = overrides::apply(&mut next, o) {
            errors.push(blame(i, &e).unwrap_or(e));
            continue;
        }
        match load_toml(&text_of(&next)?, label, at) {
            Ok(_) => doc = next,
            Err(e) => {
                // An unknown key is the path's fault: the caret goes under its last part.
                let (col, len) = if e.message.starts_with("unknown key") {
                    (o.key_col, o.path.last().map_or(1, |k| k.chars().count()))
                } else {
                    (o.value_col, o.text.chars().count().saturating_sub(o.value_col - 1))
                };
                errors.push(blame(i, &e).unwrap_or_else(|| {
                    SceneError::at(
                        "--set",
                        1,
                        col,
                        format!("{} (in {})", e.message, crate::names::quote(&o.text)),
                        &o.text,
                        len,
                    )
                }));
            }
        }
    }
    if let Some(e) = SceneError::collect_in_order(errors) {
        return Err(e);
    }
    first
}
