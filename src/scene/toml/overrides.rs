//! `--set PATH=VALUE`: overriding values of a TOML scene from the command line, VALUE in TOML
//! syntax (`material.red.kd=[1,0,0]`, `image.width=1920`, `point_light.0.intensity=[2,2,2]`).
//!
//! The file is first read and checked alone, so that its own errors point into it. The overrides
//! are then applied one by one to the parsed document, each followed by a full check, so that an
//! error they cause is reported against the override that caused it:
//! `--set:1:COL: message (in PATH=VALUE)`, the column counting within PATH=VALUE.

use crate::names::closest_name;
use crate::scene::error::SceneError;
use toml::{Table, Value};

fn set_error(set: &str, col: usize, msg: impl std::fmt::Display) -> SceneError {
    SceneError::at("--set", 1, col, format!("{msg} (in {set})"), set, 1)
}

/// One parsed override: the key path and the value.
pub struct Override {
    pub text: String,
    pub path: Vec<String>,
    pub value: Value,
    /// Column of the value within `text` (1-based).
    pub value_col: usize,
    /// Column of the path's last part within `text` (1-based).
    pub key_col: usize,
}

/// Parses `PATH=VALUE`.
pub fn parse(set: &str) -> Result<Override, SceneError> {
    let Some((path, value)) = set.split_once('=') else {
        return Err(set_error(set, 1, "expected PATH=VALUE"));
    };
    let path: Vec<String> = path.trim().split('.').map(str::to_string).collect();
    if path.iter().any(|p| p.is_empty()) {
        return Err(set_error(set, 1, "the path has an empty part"));
    }
    let value_col = set.find('=').map_or(1, |i| i + 2);
    let path_text = &set[..value_col - 2];
    let key_col = path_text.rfind('.').map_or(path_text.len() - path_text.trim_start().len(), |i| i + 1) + 1;
    let doc: Table = toml::from_str(&format!("v = {value}")).map_err(|e| {
        let col = e.span().map_or(value_col, |s| value_col + s.start.saturating_sub(4));
        set_error(set, col, format!("invalid value: {}", e.message().lines().next().unwrap_or("")))
    })?;
    let value = doc.get("v").cloned().ok_or_else(|| set_error(set, value_col, "missing value"))?;
    Ok(Override { text: set.to_string(), path, value, value_col, key_col })
}

/// Applies one override to a parsed scene document.
pub fn apply(doc: &mut Table, o: &Override) -> Result<(), SceneError> {
    let err = |msg: String| set_error(&o.text, 1, msg);
    let mut table = doc;
    let (last, parents) = o.path.split_last().ok_or_else(|| err("empty path".into()))?;
    let mut i = 0;
    while i < parents.len() {
        let key = &parents[i];
        // A section the scene may leave out is created; any other table must exist, so that a
        // misspelt material or section is an error instead of a new, unused table.
        if !table.contains_key(key) {
            if i == 0 && ["image", "camera", "ambient"].contains(&key.as_str()) {
                table.insert(key.clone(), Value::Table(Table::new()));
            } else {
                let known: Vec<&str> = table.keys().map(String::as_str).collect();
                let mut msg = format!("no `{}` in the scene", o.path[..=i].join("."));
                if let Some(best) = closest_name(key, known.into_iter()) {
                    msg.push_str(&format!(" (did you mean `{best}`?)"));
                }
                return Err(err(msg));
            }
        }
        let Some(entry) = table.get_mut(key) else { return Err(err(format!("no `{key}`"))) };
        match entry {
            Value::Table(t) => {
                table = t;
                i += 1;
            }
            Value::Array(items) => {
                // `point_light.0`: an element of an array of tables, 0-based.
                let idx: usize = parents
                    .get(i + 1)
                    .and_then(|s| s.parse().ok())
                    .or_else(|| (i + 1 == parents.len()).then(|| last.parse().ok()).flatten())
                    .ok_or_else(|| err(format!("`{key}` is a list: give an index, as in {key}.0")))?;
                let len = items.len();
                let Some(Value::Table(t)) = items.get_mut(idx) else {
                    return Err(err(format!("no `{key}.{idx}` in the scene ({len} given, numbered from 0)")));
                };
                table = t;
                i += 2;
                if i > parents.len() {
                    return Err(err(format!("`{key}.{idx}` is a table: name a key in it")));
                }
            }
            _ => return Err(err(format!("`{}` is a value, not a table", o.path[..=i].join(".")))),
        }
    }
    table.insert(last.clone(), o.value.clone());
    Ok(())
}
