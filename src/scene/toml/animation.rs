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

/// One path's keys, in frame order: frame, value's components, interpolation.
struct Track {
    path: String,
    integer: bool,
    /// An array of numbers (else a number).
    array: bool,
    keys: Vec<(u32, Vec<f64>, Interpolation)>,
}

/// The scene's animation: how many frames, and each keyed path's track.
pub struct Animation {
    pub frames: u32,
    tracks: Vec<Track>,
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
    if *def.frames.get_ref() == 0 {
        return Err(src.error(def.frames.span(), "animation frames must be at least 1"));
    }
    let mut doc: Table = toml::from_str(src.text).map_err(|e| src.error(0..0, e.message().to_string()))?;
    doc.remove("animation");
    let mut by_path: BTreeMap<Vec<String>, Track> = BTreeMap::new();
    let mut order: Vec<Vec<String>> = Vec::new();
    for k in &def.key {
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
        let o = overrides::parse(&line)
            .map_err(|e| err(k.path.span(), format!("animation key: {}", e.message)))?;
        let mut probe = doc.clone();
        overrides::apply(&mut probe, &o)
            .map_err(|e| err(k.path.span(), format!("animation key: {}", e.message)))?;
        // A key the scene format does not know (a misspelt last part) is the key's fault.
        if let Ok(text) = toml::to_string(&probe) {
            if let Err(e) = super::build::parse(&Source { file: src.file, text: &text }) {
                if e.message.starts_with("unknown key") || e.message.starts_with("unknown field") {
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
        let current = lookup(&doc, &o.path);
        let integer = match current {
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
        let track = by_path.entry(o.path.clone()).or_insert_with(|| {
            order.push(o.path.clone());
            Track { path: k.path.get_ref().trim().to_string(), integer, array, keys: Vec::new() }
        });
        if track.array != array || track.keys.first().is_some_and(|f| f.1.len() != parts.len()) {
            return Err(err(k.value.span(), format!("the keys of `{}` differ in shape", k.path.get_ref())));
        }
        if track.keys.iter().any(|(f, _, _)| f == k.frame.get_ref()) {
            return Err(err(
                k.frame.span(),
                format!("`{}` has two keys at frame {}", k.path.get_ref(), k.frame.get_ref()),
            ));
        }
        track.keys.push((*k.frame.get_ref(), parts, interpolation));
    }
    let mut tracks: Vec<Track> = order.into_iter().filter_map(|p| by_path.remove(&p)).collect();
    for t in &mut tracks {
        t.keys.sort_by_key(|k| k.0);
    }
    Ok(Animation { frames: *def.frames.get_ref(), tracks })
}

/// The tangent at key `i` of a smooth track, per component.
fn tangent(keys: &[(u32, Vec<f64>, Interpolation)], i: usize, c: usize) -> f64 {
    let (a, b) = (i.saturating_sub(1), (i + 1).min(keys.len() - 1));
    let df = keys[b].0 as f64 - keys[a].0 as f64;
    if df == 0.0 {
        0.0
    } else {
        (keys[b].1[c] - keys[a].1[c]) / df
    }
}

fn value_at(keys: &[(u32, Vec<f64>, Interpolation)], frame: u32) -> Vec<f64> {
    let f = frame as f64;
    let Some(i) = keys.iter().rposition(|k| k.0 <= frame) else { return keys[0].1.clone() };
    let Some(next) = keys.get(i + 1) else { return keys[i].1.clone() };
    let (f0, v0, how) = &keys[i];
    let (f1, v1) = (next.0 as f64, &next.1);
    let df = f1 - *f0 as f64;
    let s = (f - *f0 as f64) / df;
    (0..v0.len())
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
        .collect()
}

impl Animation {
    /// The `--set` lines of frame `frame`: every keyed path at its interpolated value, numbers
    /// written as the f32 they become (shortest form, so that they read back the same).
    pub fn sets(&self, frame: u32) -> Vec<String> {
        self.tracks
            .iter()
            .map(|t| {
                let v = value_at(&t.keys, frame);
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
                format!("{}={text}", t.path)
            })
            .collect()
    }
}
