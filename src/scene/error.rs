//! Scene errors that point at the place in the file: `file:line:col: message`.

use std::fmt;
use std::ops::Range;

/// An error in a scene: the file, the position (1-based line and column, in characters) of the
/// offending text when there is one, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub file: String,
    pub position: Option<(usize, usize)>,
    pub message: String,
}

impl SceneError {
    /// An error about the file as a whole (it cannot be read, say).
    pub fn whole(file: &str, message: impl Into<String>) -> Self {
        SceneError { file: file.to_string(), position: None, message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some((line, col)) => write!(f, "{}:{}:{}: {}", self.file, line, col, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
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
    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before[line_start..].chars().count() + 1;
        (line, col)
    }

    /// An error at the start of `span`.
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError {
            file: self.file.to_string(),
            position: Some(self.line_col(span.start)),
            message: message.into(),
        }
    }
}
