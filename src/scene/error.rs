//! Scene errors that point at the place in the file: `file:line:col: message`, then the line with
//! a caret under the offending text, as compilers print them.

use std::fmt;
use std::ops::Range;

/// An error in a scene: the file, the position (1-based line and column, in characters) of the
/// offending text when there is one, what is wrong, the source line to show, and any further
/// errors found in the same file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub file: String,
    pub position: Option<(usize, usize)>,
    pub message: String,
    /// The offending line and how many characters to underline from the column.
    pub snippet: Option<Box<(String, usize)>>,
    /// Further errors, after this first one.
    pub also: Vec<SceneError>,
}

impl SceneError {
    /// An error about the file as a whole (it cannot be read, say).
    pub fn whole(file: &str, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_string(),
            position: None,
            message: message.into(),
            snippet: None,
            also: Vec::new(),
        }
    }

    /// An error at `(line, col)` of `file`, showing `line_text` with `len` characters underlined.
    pub fn at(
        file: &str,
        line: usize,
        col: usize,
        message: impl Into<String>,
        line_text: &str,
        len: usize,
    ) -> Self {
        SceneError {
            file: file.to_string(),
            position: Some((line, col)),
            message: message.into(),
            snippet: Some(Box::new((line_text.to_string(), len.max(1)))),
            also: Vec::new(),
        }
    }

    /// All of `errors` as one, in the order of their files and places in them: the first, with
    /// the rest attached. `None` when there are none.
    pub fn collect(mut errors: Vec<SceneError>) -> Option<SceneError> {
        if errors.is_empty() {
            return None;
        }
        errors.sort_by(|a, b| (&a.file, a.position).cmp(&(&b.file, b.position)));
        let mut first = errors.remove(0);
        first.also.extend(errors);
        Some(first)
    }

    /// All of `errors` as one, in the order given: the first, with the rest attached. `None`
    /// when there are none.
    pub fn collect_in_order(mut errors: Vec<SceneError>) -> Option<SceneError> {
        if errors.is_empty() {
            return None;
        }
        let mut first = errors.remove(0);
        let rest: Vec<SceneError> =
            errors.into_iter().flat_map(|e| e.all().into_iter().cloned().collect::<Vec<_>>()).collect();
        first.also.extend(rest.into_iter().map(|mut e| {
            e.also.clear();
            e
        }));
        Some(first)
    }

    /// Every error, this one first.
    pub fn all(&self) -> Vec<&SceneError> {
        let mut v = vec![self];
        v.extend(self.also.iter());
        v
    }

    fn fmt_one(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some((line, col)) => write!(f, "{}:{}:{}: {}", self.file, line, col, self.message)?,
            None => write!(f, "{}: {}", self.file, self.message)?,
        }
        if let (Some((line, col)), Some(snippet)) = (self.position, &self.snippet) {
            let (text, len) = &**snippet;
            let num = line.to_string();
            let pad = " ".repeat(num.len());
            let text = text.trim_end_matches(['\r', '\n']);
            // A long line (a minified file, 20000 brackets) is shown as a window around the column.
            const WIDTH: usize = 100;
            let chars: Vec<char> = text.chars().collect();
            let at = col.saturating_sub(1);
            let start =
                if chars.len() > WIDTH { at.saturating_sub(WIDTH / 2).min(chars.len() - WIDTH) } else { 0 };
            let end = (start + WIDTH).min(chars.len());
            let lead = if start > 0 { "…" } else { "" };
            let tail = if end < chars.len() { "…" } else { "" };
            let shown: String = chars[start..end].iter().collect();
            let caret = (*len).min(end.saturating_sub(at)).max(1);
            write!(
                f,
                "\n {pad} |\n {num} | {lead}{shown}{tail}\n {pad} | {}{}",
                " ".repeat(at - start + lead.chars().count()),
                "^".repeat(caret)
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_one(f)?;
        for e in &self.also {
            writeln!(f)?;
            e.fmt_one(f)?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// The text of a scene file and its name, to turn byte spans into `line:col`.
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl Source<'_> {
    fn boundary(&self, offset: usize) -> usize {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        offset
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = self.boundary(offset);
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before[line_start..].chars().count() + 1;
        (line, col)
    }

    /// An error at the start of `span`, underlining the span (up to the end of its line).
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let start = self.boundary(span.start);
        let (line, col) = self.line_col(start);
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = self.text[start..].find('\n').map_or(self.text.len(), |i| start + i);
        let end = self.boundary(span.end.clamp(start, line_end));
        let len = self.text[start..end].chars().count();
        SceneError::at(self.file, line, col, message, &self.text[line_start..line_end], len)
    }
}
