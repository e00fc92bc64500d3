//! Scene errors: where each is (file, line, column) and what is wrong.

use std::fmt;

/// A scene error: where it is and what is wrong, printed
/// `file:line:column: key: message` (no `:line:column` when the line is
/// unknown, no `key: ` without a key).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {}{message}", Location(*.line, *.column), KeyPrefix(.key.as_deref()))]
pub struct SceneError {
    /// File name as given (or `--set`).
    pub file: String,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
    /// `section.key`, when the error concerns one parameter.
    pub key: Option<String>,
    /// What is wrong, including the allowed range or the known keys.
    pub message: String,
}

/// `:line:column`, or nothing when the line is unknown (0).
struct Location(usize, usize);

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            0 => Ok(()),
            line => write!(f, ":{line}:{}", self.1),
        }
    }
}

/// `key: `, or nothing without a key.
struct KeyPrefix<'a>(Option<&'a str>);

impl fmt::Display for KeyPrefix<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "{k}: "),
            None => Ok(()),
        }
    }
}

/// Most scene errors printed; the rest are counted ("… and N more").
pub const MAX_REPORTED_ERRORS: usize = 20;

/// Several scene errors, reported together in file order. All of them are
/// kept; [`Display`](fmt::Display) prints the first
/// [`MAX_REPORTED_ERRORS`] and a last line "… and N more errors".
#[derive(Debug, Clone, PartialEq)]
pub struct SceneErrors(pub Vec<SceneError>);

// Written by hand, not with `thiserror`: it is a list formatter (one line
// an error, up to `MAX_REPORTED_ERRORS`, then a count of the rest).
impl fmt::Display for SceneErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().take(MAX_REPORTED_ERRORS).enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        let more = self.0.len().saturating_sub(MAX_REPORTED_ERRORS);
        if more > 0 {
            let s = if more == 1 { "" } else { "s" };
            write!(f, "\n… and {more} more error{s}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneErrors {}

impl SceneErrors {
    /// The first error (there is always at least one).
    pub fn first(&self) -> &SceneError {
        &self.0[0]
    }
}

/// Where each line of a text starts, built once so that every error's line
/// and column is a binary search (a scene with 50,000 errors used to be
/// rescanned from its start for each one).
pub(super) struct LineIndex<'a> {
    text: &'a str,
    /// Byte offset of the start of each line; the first is 0.
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        let starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Self { text, starts }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub(super) fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let col = self
            .text
            .get(start..offset)
            .map_or(0, |l| l.chars().count());
        (line, col + 1)
    }
}

/// 1-based line and column of a byte offset.
#[cfg(test)]
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    LineIndex::new(text).line_col(offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_index_finds_lines_and_character_columns() {
        let text = "ab\né=1\n\nz";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 2), (1, 3), "the newline ends its line");
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 5), (2, 2), "é is one column");
        assert_eq!(line_col(text, 8), (3, 1));
        assert_eq!(line_col(text, 9), (4, 1));
        assert_eq!(line_col(text, 99), (4, 2), "past the end: the end");
    }

    #[test]
    fn an_error_prints_its_place_and_key_only_when_known() {
        let mut e = SceneError {
            file: "s.toml".into(),
            line: 3,
            column: 7,
            key: Some("hair.length".into()),
            message: "must be positive".into(),
        };
        assert_eq!(e.to_string(), "s.toml:3:7: hair.length: must be positive");
        e.key = None;
        assert_eq!(e.to_string(), "s.toml:3:7: must be positive");
        e.line = 0;
        assert_eq!(e.to_string(), "s.toml: must be positive");
        e.key = Some("output.fps".into());
        assert_eq!(e.to_string(), "s.toml: output.fps: must be positive");
    }

    #[test]
    fn display_stops_after_the_reported_errors() {
        let e = |line| SceneError {
            file: "s.toml".into(),
            line,
            column: 1,
            key: None,
            message: "bad".into(),
        };
        let all = SceneErrors((1..=MAX_REPORTED_ERRORS + 3).map(e).collect());
        let text = all.to_string();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), MAX_REPORTED_ERRORS + 1);
        assert_eq!(lines[MAX_REPORTED_ERRORS], "… and 3 more errors");
        let one = SceneErrors((1..=MAX_REPORTED_ERRORS + 1).map(e).collect());
        assert!(one.to_string().ends_with("\n… and 1 more error"));
        let few = SceneErrors(vec![e(1), e(2)]);
        assert_eq!(few.to_string(), "s.toml:1:1: bad\ns.toml:2:1: bad");
    }
}
