//! Reading a TOML scene that has errors in it: every unknown key, value of the wrong type and
//! missing key is reported in one pass, each taken out of a copy of the text so that the rest of
//! the file is read (and its values and names checked by the build) too. What is taken out is
//! blanked, byte for byte, so that every other span of the copy is the span of the file.

use super::file::SceneFile;
use crate::scene::error::{SceneError, Source};
use std::ops::Range;
use toml_edit::{ImDocument, Item, TableLike};

/// The most errors one read reports.
const MAX_ERRORS: usize = 100;

/// The file model of what in the file could be read, and the errors of the rest.
pub struct Read {
    pub file: SceneFile,
    pub errors: Vec<SceneError>,
    /// `[camera]` was taken out for a key it lacks (the build's "missing [camera]" is then no news).
    pub camera_removed: bool,
    /// Where the tables begin that a key was taken out of: what such a table then lacks (an
    /// error the build places at the table) follows from an error reported already.
    pub taken: Vec<usize>,
}

/// Reads `src` into the file model, taking out and reporting what cannot be read. A syntax
/// error (after which nothing can be read reliably) is the one error returned.
pub fn read(src: &Source) -> Result<Read, SceneError> {
    if let Err(e) = ImDocument::parse(src.text) {
        return Err(syntax(src, e.span(), e.message()));
    }
    let mut text = src.text.to_string();
    let mut errors = Vec::new();
    // The tables a key was taken out of: the key it leaves missing is no further error.
    let mut taken: Vec<usize> = Vec::new();
    // The schema names every unknown key at once, with the closest known one.
    for (at, e) in super::schema::unknown_keys(src) {
        if let Some(region) =
            ImDocument::parse(text.as_str()).ok().and_then(|d| removable(d.as_table(), at, None))
        {
            taken.extend(region.table);
            blank(&mut text, region);
        }
        errors.push(e);
    }
    let mut camera_removed = false;
    loop {
        match toml::from_str::<SceneFile>(&text) {
            Ok(file) => return Ok(Read { file, errors, camera_removed, taken }),
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let missing = e.message().starts_with("missing field");
                if !(missing && taken.contains(&span.start)) {
                    errors.push(src.error(span.clone(), plain(e.message())));
                }
                let doc = ImDocument::parse(text.as_str()).map_err(|_| collect(&errors))?;
                let region = removable(doc.as_table(), span.start, None);
                // A table that lacks a key is the error's own span.
                let region = region.unwrap_or(Region { at: span.clone(), inline: false, table: None });
                camera_removed |= e.message().starts_with("missing field")
                    && doc.get("camera").and_then(Item::as_table).and_then(|t| t.span())
                        == Some(span.clone());
                let before = text.clone();
                taken.extend(region.table);
                blank(&mut text, region);
                if text == before || errors.len() >= MAX_ERRORS {
                    return Err(collect(&errors));
                }
            }
        }
    }
}

fn collect(errors: &[SceneError]) -> SceneError {
    SceneError::collect(errors.to_vec()).unwrap_or_else(|| SceneError::whole("scene", "cannot be read"))
}

/// A syntax error at `span`, toml's message on one line.
fn syntax(src: &Source, span: Option<Range<usize>>, message: &str) -> SceneError {
    let parts: Vec<&str> = message.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    let msg = if parts.is_empty() { "invalid scene".to_string() } else { parts.join("; ") };
    src.error(span.unwrap_or(0..0), msg)
}

/// serde's and toml's words in the user's: "expected a number, not \"forty\"", not "invalid
/// type: string \"forty\", expected f32".
pub fn plain(message: &str) -> String {
    let m = message.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
    let expected = |e: &str| -> String {
        let e = e.trim();
        match e {
            "f32" | "f64" => "a number".into(),
            "u32" | "u64" | "usize" | "u16" | "u8" => "a whole number, 0 or more".into(),
            "a boolean" => "true or false".into(),
            "a string" => "a string (in quotes)".into(),
            "a sequence" => "an array".into(),
            e if e.starts_with("struct ") || e == "a map" || e == "map" => "a table".into(),
            e if e.starts_with("an array of length ") => format!("an array of {} values", &e[19..]),
            e => e.to_string(),
        }
    };
    let found = |f: &str| -> String {
        let f = f.trim();
        let inner = |p: &str| f.strip_prefix(p).map(|v| v.trim_matches('`').to_string());
        if let Some(v) = f.strip_prefix("string ") {
            return crate::names::quote(v);
        }
        for p in ["boolean ", "integer ", "floating point ", "unsigned integer "] {
            if let Some(v) = inner(p) {
                return v;
            }
        }
        match f {
            "sequence" => "an array".into(),
            "map" => "a table".into(),
            f => f.to_string(),
        }
    };
    if let Some(rest) = m.strip_prefix("invalid type: ") {
        if let Some((f, e)) = rest.split_once(", expected ") {
            return format!("expected {}, not {}", expected(e), found(f));
        }
    }
    if let Some(rest) = m.strip_prefix("invalid value: ") {
        if let Some((f, e)) = rest.split_once(", expected ") {
            return format!("expected {}, not {}", expected(e), found(f));
        }
    }
    if let Some(rest) = m.strip_prefix("invalid length ") {
        if let Some((n, e)) = rest.split_once(", expected ") {
            return format!("expected {}, not {n} values", expected(e));
        }
    }
    m.replace("missing field", "missing key").replace("unknown field", "unknown key")
}

/// What to blank: a span of the text, whether it is an entry of an inline table (whose comma
/// goes with it), and where the table it is a key of begins.
#[derive(Clone, Debug, PartialEq)]
struct Region {
    at: Range<usize>,
    inline: bool,
    table: Option<usize>,
}

/// The innermost key and value, or table, whose text holds byte `pos`, in `table` (an inline one
/// where `inline` gives its start, else one of the file's, starting at `start`).
fn removable(table: &dyn TableLike, pos: usize, start: Option<(usize, bool)>) -> Option<Region> {
    let (table_at, inline) = (start.map(|s| s.0), start.is_some_and(|s| s.1));
    for (name, item) in table.iter() {
        let key = table.get_key_value(name).and_then(|(k, _)| k.span());
        match item {
            Item::Value(v) => {
                let (Some(k), Some(vs)) = (key, v.span()) else { continue };
                let at = k.start..vs.end;
                if !at.contains(&pos) {
                    continue;
                }
                if let Some(inner) =
                    v.as_inline_table().and_then(|t| removable(t, pos, Some((vs.start, true))))
                {
                    return Some(inner);
                }
                return Some(Region { at, inline, table: table_at });
            }
            Item::Table(t) => {
                if let Some(inner) = removable(t, pos, t.span().map(|s| (s.start, false))) {
                    return Some(inner);
                }
                if let Some(at) = t.span().filter(|s| s.contains(&pos)) {
                    return Some(Region { at, inline: false, table: None });
                }
            }
            Item::ArrayOfTables(a) => {
                for t in a.iter() {
                    if let Some(inner) = removable(t, pos, t.span().map(|s| (s.start, false))) {
                        return Some(inner);
                    }
                    if let Some(at) = t.span().filter(|s| s.contains(&pos)) {
                        return Some(Region { at, inline: false, table: None });
                    }
                }
            }
            Item::None => {}
        }
    }
    None
}

/// Blanks `region` of `text` with spaces, line breaks kept (so every other byte stays where it
/// was); an inline table's entry with the comma after it, or else the one before it.
fn blank(text: &mut String, region: Region) {
    let mut at = region.at;
    if region.inline {
        let b = text.as_bytes();
        let after = (at.end..b.len()).find(|&i| !b[i].is_ascii_whitespace());
        match after {
            Some(i) if b[i] == b',' => at.end = i + 1,
            _ => {
                if let Some(i) = (0..at.start).rev().find(|&i| !b[i].is_ascii_whitespace()) {
                    if b[i] == b',' {
                        at.start = i;
                    }
                }
            }
        }
    }
    let end = at.end.min(text.len());
    // Each character becomes as many spaces as its bytes, so that the length stays.
    let blanked: String = text[at.start..end]
        .chars()
        .map(|c| if c == '\n' { "\n".to_string() } else { " ".repeat(c.len_utf8()) })
        .collect();
    text.replace_range(at.start..end, &blanked);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(text: &str) -> Vec<String> {
        let src = Source { file: "t.toml", text };
        match read(&src) {
            Ok(r) => r.errors.iter().map(|e| e.to_string().lines().next().unwrap().to_string()).collect(),
            Err(e) => e.all().iter().map(|e| e.to_string().lines().next().unwrap().to_string()).collect(),
        }
    }

    #[test]
    fn every_unknown_key_wrong_type_and_missing_key_is_read_past() {
        let text = "[camera]\neye = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = \"forty\"\nfvo = 3\n\
                    [material.m]\nkd = [1, 2]\nchecker = { squares = \"x\", kd = [1, 1, 1], bad = 1 }\n\
                    [[sphere]]\nradius = 1.0\n[[sphere]]\ncenter = [0, 0, 0]\nradius = true\n";
        let got = errors(text);
        assert_eq!(got.len(), 7, "{got:#?}");
        for want in [
            "t.toml:4:7: expected a number",
            "t.toml:5:1: unknown key `fvo` (did you mean `fov`?)",
            "t.toml:7:6: expected an array of 3 values, not 2 values",
            "t.toml:4:7: expected a number, not \"forty\"",
            "t.toml:8:23: expected a number, not \"x\"",
            "t.toml:8:44: unknown key `bad`",
            "t.toml:9:1: missing key `center`",
            "t.toml:13:10: expected a number, not true",
        ] {
            assert!(got.iter().any(|g| g.starts_with(want) || g.contains(want)), "{want}: {got:#?}");
        }
    }

    #[test]
    fn blanking_keeps_every_other_byte_and_inline_tables_valid() {
        for (text, pos, want) in [
            ("a = { x = 1, y = 2, z = 3 }\n", 13, "a = { x = 1,        z = 3 }\n"),
            ("a = { x = 1, y = 2 }\n", 13, "a = { x = 1        }\n"),
            ("a = { x = 1, y = 2 }\n", 6, "a = {        y = 2 }\n"),
            ("[t]\nk = \"é\"\nj = 1\n", 4, "[t]\n        \nj = 1\n"),
        ] {
            let doc = ImDocument::parse(text).unwrap();
            let region = removable(doc.as_table(), pos, None).unwrap();
            let mut t = text.to_string();
            blank(&mut t, region);
            assert_eq!(t, want);
            assert_eq!(t.len(), text.len());
            assert!(ImDocument::parse(t.as_str()).is_ok(), "{t}");
        }
    }
}
