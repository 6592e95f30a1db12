//! `--set PATH=VALUE`: overriding values of a TOML scene from the command line, VALUE in TOML
//! syntax (`material.red.kd=[1,0,0]`, `image.width=1920`, `point_light.0.intensity=[2,2,2]`).
//!
//! The file is first read and checked alone, so that its own errors point into it. The overrides
//! are then applied to the parsed document and checked together; where that fails they are
//! replayed one by one, each followed by a full check, so that the error is reported against
//! the first override that causes it:
//! `--set:1:COL: message (in PATH=VALUE)`, the column counting within PATH=VALUE.

use crate::names::closest_name;
use crate::scene::error::SceneError;
use crate::scene::sources::Splice;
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

/// The parts of a `--set` path and the column (1-based, within the path) of the last: parts
/// split at dots, a part in double or single quotes taken whole as TOML's quoted keys are
/// (`material."Material.001".kd`).
fn split_path(path: &str) -> Result<(Vec<String>, usize), String> {
    let mut parts = Vec::new();
    let mut last_col;
    let mut rest = path;
    let mut at = 0;
    loop {
        last_col = at + 1;
        let (part, used) = match rest.chars().next() {
            Some(q @ ('"' | '\'')) => {
                let end = rest[1..]
                    .find(q)
                    .ok_or_else(|| format!("the quoted part at column {} has no closing {q}", at + 1))?;
                (rest[1..1 + end].to_string(), end + 2)
            }
            _ => {
                let end = rest.find('.').unwrap_or(rest.len());
                (rest[..end].trim().to_string(), end)
            }
        };
        parts.push(part);
        at += used;
        rest = &rest[used..];
        match rest.strip_prefix('.') {
            Some(r) => {
                rest = r;
                at += 1;
            }
            None if rest.trim().is_empty() => break,
            None => return Err(format!("expected a dot after the part ending at column {at}")),
        }
    }
    Ok((parts, last_col))
}

/// Parses `PATH=VALUE`.
pub fn parse(set: &str) -> Result<Override, SceneError> {
    // The path ends at the first `=` outside quotes.
    let mut quote: Option<char> = None;
    let eq = set.char_indices().find_map(|(i, c)| {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '=') => return Some(i),
            _ => {}
        }
        None
    });
    let Some(eq) = eq else {
        return Err(set_error(set, 1, "expected PATH=VALUE"));
    };
    let (path_text, value) = (&set[..eq], &set[eq + 1..]);
    let lead = path_text.len() - path_text.trim_start().len();
    let (path, last) = split_path(path_text.trim()).map_err(|e| set_error(set, 1, e))?;
    if path.iter().any(|p| p.is_empty()) {
        return Err(set_error(set, 1, "the path has an empty part"));
    }
    let value_col = eq + 2;
    let key_col = lead + last;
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
    // Switching the camera's projection drops the other projection's extent, so that a scene's
    // camera can be switched from the command line (the file's `fov` would conflict).
    if o.path == ["camera", "projection"] {
        let drop: &[&str] = match o.value.as_str() {
            Some("orthographic") => &["fov", "angle"],
            Some("perspective") => &["ortho_height"],
            _ => &[],
        };
        for k in drop {
            table.remove(*k);
        }
    }
    Ok(())
}

/// The scene text with the overrides written into it in place, each value where the file had
/// it (a key the file lacks on a line of its own after its table's last key; a section it
/// lacks at the end), so that everything else keeps its place; and the edits, to map places
/// back. `None` where an override reaches somewhere this cannot write (an inline table, a
/// table the file never names): the caller then writes the document anew.
pub fn splice(text: &str, sets: &[Override]) -> Option<(String, Vec<Splice>)> {
    let mut text = text.to_string();
    let mut splices = Vec::with_capacity(sets.len());
    // A switch of projection takes keys out as well ([`apply`]): not an edit in place.
    if sets.iter().any(|o| o.path == ["camera", "projection"]) {
        return None;
    }
    for o in sets {
        let (start, end, insert) = {
            let doc = toml_edit::ImDocument::parse(text.as_str()).ok()?;
            place_of(doc.as_table(), text.len(), &o.path, &o.value)?
        };
        text.replace_range(start..end, &insert);
        splices.push(Splice { start, old: end - start, new: insert.len() });
    }
    Some((text, splices))
}

/// Where an override goes: the byte range it replaces and the text to put there.
fn place_of(
    root: &toml_edit::Table,
    len: usize,
    path: &[String],
    value: &Value,
) -> Option<(usize, usize, String)> {
    use toml_edit::Item;
    let (last, parents) = path.split_last()?;
    let mut table = root;
    let mut i = 0;
    while i < parents.len() {
        match table.get(&parents[i]) {
            Some(Item::Table(t)) => {
                table = t;
                i += 1;
            }
            Some(Item::ArrayOfTables(a)) => {
                table = a.get(parents.get(i + 1).or(Some(last)).and_then(|s| s.parse().ok())?)?;
                i += 2;
            }
            // A section the file leaves out: written at the end, which TOML allows for a table
            // named nowhere else.
            None if i == 0 && parents.len() == 1 => {
                return Some((len, len, format!("\n[{}]\n{last} = {value}\n", parents[0])));
            }
            _ => return None,
        }
    }
    if i > parents.len() {
        return None;
    }
    match table.get(last) {
        Some(item @ Item::Value(_)) => {
            let span = item.span()?;
            Some((span.start, span.end, value.to_string()))
        }
        None => {
            // After the table's last value, or its header where it has none.
            let end = table.iter().filter_map(|(_, item)| item.as_value()?.span()).map(|s| s.end).max();
            let at = end.or_else(|| table.span().map(|s| s.end))?;
            Some((at, at, format!("\n{last} = {value}")))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::sources::original_offset;

    const TEXT: &str = "# a scene\n[material.a]\nkd = [0.5, 0.5, 0.5]\n\n[[sphere]]\nradius = 1.0\n\n[[sphere]]\nradius = 2.0 # two\n";

    fn sets(lines: &[&str]) -> Vec<Override> {
        lines.iter().map(|s| parse(s).unwrap()).collect()
    }

    #[test]
    fn spliced_text_is_the_document_with_the_overrides() {
        let o = sets(&["material.a.kd=[1,0,0]", "material.a.ks=0.5", "sphere.1.radius=3", "image.width=8"]);
        let (edited, splices) = splice(TEXT, &o).unwrap();
        let mut doc: Table = toml::from_str(TEXT).unwrap();
        for o in &o {
            apply(&mut doc, o).unwrap();
        }
        assert_eq!(toml::from_str::<Table>(&edited).unwrap(), doc);
        // What was not edited keeps its place: the second sphere's `radius` key, after an
        // inserted line.
        let at = edited.rfind("radius").unwrap();
        assert_eq!(original_offset(&splices, at), TEXT.rfind("radius").unwrap());
        // An edited value maps to where the file's value began.
        let at = edited.find("[1, 0, 0]").unwrap();
        assert_eq!(original_offset(&splices, at + 3), TEXT.find("[0.5").unwrap());
    }

    #[test]
    fn quoted_parts_keep_their_dots() {
        let o = parse("material.\"Material.001\".kd=[1, 0, 0]").unwrap();
        assert_eq!(o.path, ["material", "Material.001", "kd"]);
        assert_eq!((o.key_col, o.value_col), (25, 28));
        let o = parse(" point_light.0.intensity = [2, 2, 2]").unwrap();
        assert_eq!(o.path, ["point_light", "0", "intensity"]);
        assert_eq!(o.key_col, 16);
        assert!(parse("material.\"open.kd=1").is_err());
        assert!(parse("a..b=1").is_err());
    }

    #[test]
    fn an_inline_table_is_left_to_the_rewrite() {
        let text = "[material.a]\nchecker = { squares = 2 }\n";
        assert!(splice(text, &sets(&["material.a.checker.squares=4"])).is_none());
    }
}
