//! `[animation]`: a scene's frames and the keyframes of its values. Frame `k`'s scene is the file
//! with every keyed value set as `--set` would set it: this module turns the keys into those
//! `PATH=VALUE` lines, interpolated per component between the keys of each path by the
//! `interpolation` of the key that starts the segment, held before the first key and after the
//! last.
//!
//! - `linear`: `v = v0 + (v1 - v0)·s`, `s = (f - f0)/(f1 - f0)`;
//! - `step`: `v0` until the next key;
//! - `smooth`: the cubic Hermite curve through the keys, `v = h00·v0 + h10·Δf·m0 + h01·v1 +
//!   h11·Δf·m1` (`h00 = 2s³ - 3s² + 1`, `h10 = s³ - 2s² + s`, `h01 = -2s³ + 3s²`, `h11 = s³ - s²`),
//!   with the tangents `m_k = (v[k+1] - v[k-1]) / (f[k+1] - f[k-1])` (one-sided at the ends), so
//!   that unevenly spaced keys work (Catmull-Rom's for even spacing).
//!
//! Integer values (`image.width`) take `step` only.

use super::file::AnimationDef;
use super::overrides;
use crate::scene::error::{SceneError, Source};
use std::collections::BTreeMap;
use toml::{Table, Value};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Interpolation {
    Linear,
    Step,
    Smooth,
}

/// One key of a track: its frame, its value's components, the interpolation of the segment it
/// starts, and where its value is written (for errors about the frames it governs).
struct Key {
    frame: u32,
    value: Vec<f64>,
    how: Interpolation,
    span: std::ops::Range<usize>,
}

/// One path's keys, in frame order.
struct Track {
    path: String,
    integer: bool,
    /// An array of numbers (else a number).
    array: bool,
    keys: Vec<Key>,
}

/// The scene's animation: how many frames, and each keyed path's track.
pub struct Animation {
    pub frames: u32,
    tracks: Vec<Track>,
}

/// One keyed value of a frame, as `--set` would set it (`path=value`), and where the key that
/// governs it is written (the key at the frame, or the one that starts its segment).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSet {
    pub line: String,
    pub key: std::ops::Range<usize>,
}

/// The numbers of a number or an array of numbers.
fn numbers(v: &Value) -> Option<(Vec<f64>, bool, bool)> {
    match v {
        Value::Integer(i) => Some((vec![*i as f64], false, true)),
        Value::Float(f) => Some((vec![*f], false, false)),
        Value::Array(a) => {
            let parts: Option<Vec<f64>> = a
                .iter()
                .map(|x| match x {
                    Value::Integer(i) => Some(*i as f64),
                    Value::Float(f) => Some(*f),
                    _ => None,
                })
                .collect();
            Some((parts?, true, false))
        }
        _ => None,
    }
}

/// The value at `path` in the document, where there is one.
fn lookup<'a>(doc: &'a Table, path: &[String]) -> Option<&'a Value> {
    let (first, rest) = path.split_first()?;
    let mut v = doc.get(first)?;
    let mut i = 0;
    while i < rest.len() {
        v = match v {
            Value::Table(t) => t.get(&rest[i])?,
            Value::Array(a) => a.get(rest[i].parse::<usize>().ok()?)?,
            _ => return None,
        };
        i += 1;
    }
    Some(v)
}

/// The file's `[animation]` (`def`, as the file model parsed it from `src`), its keys checked
/// against the document: each path must be one `--set` accepts whose value is a number or an
/// array of numbers of the same shape as the file's (where the file gives one).
pub fn read(src: &Source, def: &AnimationDef) -> Result<Animation, SceneError> {
    let max = crate::limits::MAX_FRAMES;
    if !(1..=max).contains(def.frames.get_ref()) {
        return Err(src.error(
            def.frames.span(),
            format!("animation frames must be between 1 and {max}, not {}", def.frames.get_ref()),
        ));
    }
    let mut doc: Table = toml::from_str(src.text).map_err(|e| src.error(0..0, e.message().to_string()))?;
    doc.remove("animation");
    let mut by_path: BTreeMap<Vec<String>, Track> = BTreeMap::new();
    let mut order: Vec<Vec<String>> = Vec::new();
    // Every key is checked, and every error reported together.
    let mut errors = Vec::new();
    for k in &def.key {
        match key(src, def, &doc, k) {
            Ok((path, interpolation, parts, integer, array)) => {
                let track = by_path.entry(path.clone()).or_insert_with(|| {
                    order.push(path.clone());
                    Track { path: k.path.get_ref().trim().to_string(), integer, array, keys: Vec::new() }
                });
                if track.array != array || track.keys.first().is_some_and(|f| f.value.len() != parts.len()) {
                    errors.push(src.error(
                        k.value.span(),
                        format!("the keys of `{}` differ in shape", k.path.get_ref()),
                    ));
                } else if track.keys.iter().any(|key| key.frame == *k.frame.get_ref()) {
                    errors.push(src.error(
                        k.frame.span(),
                        format!("`{}` has two keys at frame {}", k.path.get_ref(), k.frame.get_ref()),
                    ));
                } else {
                    let (frame, span) = (*k.frame.get_ref(), k.value.span());
                    track.keys.push(Key { frame, value: parts, how: interpolation, span });
                }
            }
            Err(e) => errors.push(e),
        }
    }
    if let Some(e) = SceneError::collect(errors) {
        return Err(e);
    }
    let mut tracks: Vec<Track> = order.into_iter().filter_map(|p| by_path.remove(&p)).collect();
    for t in &mut tracks {
        t.keys.sort_by_key(|k| k.frame);
    }
    Ok(Animation { frames: *def.frames.get_ref(), tracks })
}

/// A key as read: its path as `--set` takes it, its interpolation, its value's components, and
/// whether the value is a whole number, and whether an array.
type KeyRead = (Vec<String>, Interpolation, Vec<f64>, bool, bool);

/// One key checked against the document.
fn key(
    src: &Source,
    def: &AnimationDef,
    doc: &Table,
    k: &super::file::KeyDef,
) -> Result<KeyRead, SceneError> {
    let err = |span: std::ops::Range<usize>, msg: String| src.error(span, msg);
    let interpolation = match k.interpolation.as_ref().map(|s| s.get_ref().as_str()) {
        None | Some("linear") => Interpolation::Linear,
        Some("step") => Interpolation::Step,
        Some("smooth") => Interpolation::Smooth,
        Some(other) => {
            let span = k.interpolation.as_ref().map_or(0..0, |s| s.span());
            return Err(err(
                span,
                format!(
                    "interpolation is \"linear\", \"step\" or \"smooth\", not \"{}\"",
                    crate::names::quote(other)
                ),
            ));
        }
    };
    // The path as --set takes it, checked by setting the key's value as --set would.
    let line = format!("{}={}", k.path.get_ref(), k.value.get_ref());
    let o =
        overrides::parse(&line).map_err(|e| err(k.path.span(), format!("animation key: {}", e.message)))?;
    let mut probe = doc.clone();
    overrides::apply(&mut probe, &o)
        .map_err(|e| err(k.path.span(), format!("animation key: {}", e.message)))?;
    // A key the scene format does not know (a misspelt last part) is the key's fault; the file's
    // own errors are reported with the file's.
    if let (Ok(text), Some(last)) = (toml::to_string(&probe), o.path.last()) {
        if let Err(e) = super::build::parse(&Source { file: src.file, text: &text }) {
            let named = format!("unknown key `{}`", crate::names::quote(last));
            if let Some(e) = e.all().into_iter().find(|e| e.message.starts_with(&named)) {
                return Err(err(k.path.span(), format!("animation key: {}", e.message)));
            }
        }
    }
    let Some((parts, array, int_value)) = numbers(k.value.get_ref()) else {
        return Err(err(
            k.value.span(),
            "an animation key's value is a number or an array of numbers".into(),
        ));
    };
    if let Some(bad) = parts.iter().find(|x| !x.is_finite() || !(**x as f32).is_finite()) {
        return Err(err(k.value.span(), format!("an animation key's value must be finite, not {bad}")));
    }
    let integer = match lookup(doc, &o.path) {
        Some(c) => {
            let Some((cur, cur_array, cur_int)) = numbers(c) else {
                return Err(err(
                    k.path.span(),
                    format!("`{}` is not a number or an array of numbers in the scene", k.path.get_ref()),
                ));
            };
            if cur_array != array || cur.len() != parts.len() {
                return Err(err(
                    k.value.span(),
                    format!(
                        "the scene's `{}` has {} number(s), this key {}",
                        k.path.get_ref(),
                        cur.len(),
                        parts.len()
                    ),
                ));
            }
            cur_int && !array
        }
        None => int_value && !array,
    };
    if integer && interpolation != Interpolation::Step && k.interpolation.is_some() {
        let span = k.interpolation.as_ref().map_or(0..0, |s| s.span());
        return Err(err(
            span,
            format!("`{}` is a whole number: it takes interpolation = \"step\" only", k.path.get_ref()),
        ));
    }
    let interpolation = if integer { Interpolation::Step } else { interpolation };
    if *k.frame.get_ref() >= *def.frames.get_ref() {
        return Err(err(
            k.frame.span(),
            format!("frame {} is past the last frame, {}", k.frame.get_ref(), def.frames.get_ref() - 1),
        ));
    }
    Ok((o.path, interpolation, parts, integer, array))
}

/// The tangent at key `i` of a smooth track, per component.
fn tangent(keys: &[Key], i: usize, c: usize) -> f64 {
    let (a, b) = (i.saturating_sub(1), (i + 1).min(keys.len() - 1));
    let df = keys[b].frame as f64 - keys[a].frame as f64;
    if df == 0.0 {
        0.0
    } else {
        (keys[b].value[c] - keys[a].value[c]) / df
    }
}

/// A track's value at `frame`, and the index of the key that governs it (the key at the frame,
/// or the one that starts its segment; the first before it).
fn value_at(keys: &[Key], frame: u32) -> (Vec<f64>, usize) {
    let f = frame as f64;
    let Some(i) = keys.iter().rposition(|k| k.frame <= frame) else { return (keys[0].value.clone(), 0) };
    let Some(next) = keys.get(i + 1) else { return (keys[i].value.clone(), i) };
    let Key { frame: f0, value: v0, how, .. } = &keys[i];
    let (f1, v1) = (next.frame as f64, &next.value);
    let df = f1 - *f0 as f64;
    let s = (f - *f0 as f64) / df;
    let v = (0..v0.len())
        .map(|c| match how {
            Interpolation::Step => v0[c],
            Interpolation::Linear => v0[c] + (v1[c] - v0[c]) * s,
            Interpolation::Smooth => {
                let (s2, s3) = (s * s, s * s * s);
                let (m0, m1) = (tangent(keys, i, c), tangent(keys, i + 1, c));
                (2.0 * s3 - 3.0 * s2 + 1.0) * v0[c]
                    + (s3 - 2.0 * s2 + s) * df * m0
                    + (-2.0 * s3 + 3.0 * s2) * v1[c]
                    + (s3 - s2) * df * m1
            }
        })
        .collect();
    (v, i)
}

impl Animation {
    /// The keyed values of frame `frame`: every keyed path at its interpolated value as a `--set`
    /// line, numbers written as the f32 they become (shortest form, so that they read back the
    /// same), each with the place of the key that governs it. A value that comes out non-finite
    /// as an f32 (a smooth curve overshooting) is an error at that key, naming the frame.
    pub fn sets(&self, frame: u32, src: &Source) -> Result<Vec<FrameSet>, SceneError> {
        let mut errors = Vec::new();
        let mut out = Vec::with_capacity(self.tracks.len());
        for t in &self.tracks {
            let (v, k) = value_at(&t.keys, frame);
            let key = t.keys[k].span.clone();
            if v.iter().any(|x| !(*x as f32).is_finite()) {
                let msg = format!("frame {frame}: `{}` comes out past the largest number, 3.4e38", t.path);
                errors.push(src.error(key, msg));
                continue;
            }
            let num = |x: f64| {
                if t.integer {
                    format!("{}", x.round() as i64)
                } else {
                    format!("{:?}", x as f32)
                }
            };
            let text = if t.array {
                format!("[{}]", v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", "))
            } else {
                num(v[0])
            };
            out.push(FrameSet { line: format!("{}={text}", t.path), key });
        }
        match SceneError::collect(errors) {
            Some(e) => Err(e),
            None => Ok(out),
        }
    }
}
