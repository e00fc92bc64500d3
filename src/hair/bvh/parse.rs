//! The BVH text reader behind [`super::Bvh::parse`]: words with their line
//! and column, the `HIERARCHY` (joints, offsets, channels) and the
//! `MOTION` (one frame a line, one value per channel). Every error is a
//! [`BvhError`] at the word that is wrong (or the end of the file).
//!
//! ```
//! use firehair::hair::bvh::Bvh;
//! let text = "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\n\
//!             MOTION\nFrames: 2\nFrame Time: 0.1\n0\n1 2\n";
//! let e = Bvh::parse(text).unwrap_err();
//! assert_eq!((e.line, e.column), (11, 3));
//! assert!(e.to_string().starts_with("11:3: frame 2 has more than 1 values"), "{e}");
//! ```

use glam::Vec3;

use super::{Joint, CHANNEL_NAMES, MAX_DEPTH, MAX_FRAMES, MAX_JOINTS};

/// A BVH parse error: where (1-based line and column, in characters) and
/// what is wrong. [`super::Bvh::load`] puts the file in front: `m.bvh:12:5: …`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct BvhError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What is wrong, with what is allowed.
    pub message: String,
}

/// A place in the text: 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Pos {
    line: usize,
    column: usize,
}

impl Pos {
    fn err(self, message: impl Into<String>) -> BvhError {
        BvhError {
            line: self.line,
            column: self.column,
            message: message.into(),
        }
    }
}

/// A whitespace-separated word and where it starts.
#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    at: Pos,
}

/// The words of a text with their places, read lazily (a 64 MiB file is
/// never split into a list).
pub(super) struct Tokens<'a> {
    /// The unread rest of the current line.
    rest: &'a str,
    /// Its line number and the column of its first character.
    line: usize,
    column: usize,
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    peeked: Option<Option<Token<'a>>>,
}

impl<'a> Tokens<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        Tokens {
            rest: "",
            line: 0,
            column: 1,
            lines: text.lines().enumerate(),
            peeked: None,
        }
    }

    fn read(&mut self) -> Option<Token<'a>> {
        loop {
            let skip = self.rest.len() - self.rest.trim_start().len();
            self.column += self.rest[..skip].chars().count();
            self.rest = &self.rest[skip..];
            if !self.rest.is_empty() {
                break;
            }
            let (n, line) = self.lines.next()?;
            (self.rest, self.line, self.column) = (line, n + 1, 1);
        }
        let len = self
            .rest
            .find(char::is_whitespace)
            .unwrap_or(self.rest.len());
        let (text, rest) = self.rest.split_at(len);
        let at = Pos {
            line: self.line,
            column: self.column,
        };
        self.column += text.chars().count();
        self.rest = rest;
        Some(Token { text, at })
    }

    fn next(&mut self) -> Option<Token<'a>> {
        match self.peeked.take() {
            Some(t) => t,
            None => self.read(),
        }
    }

    fn peek(&mut self) -> Option<Token<'a>> {
        if self.peeked.is_none() {
            self.peeked = Some(self.read());
        }
        self.peeked.flatten()
    }

    /// Just past the last character read: the end of the text once
    /// [`Tokens::next`] gave `None` (every caller's case).
    fn end(&self) -> Pos {
        Pos {
            line: self.line.max(1),
            column: self.column,
        }
    }

    /// The next word, or an "unexpected end of file" error naming `what`.
    fn expect(&mut self, what: &str) -> Result<Token<'a>, BvhError> {
        self.next().ok_or_else(|| {
            self.end()
                .err(format!("unexpected end of file, expected {what}"))
        })
    }

    /// A finite number, or what is wrong with the word.
    fn number(&mut self, what: &str) -> Result<f32, BvhError> {
        let t = self.expect(what)?;
        match t.text.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(t
                .at
                .err(format!("{what}: `{}` is not a finite number", t.text))),
        }
    }

    /// A whole number of at most `max`, or what is wrong with the word.
    fn count(&mut self, what: &str, max: usize) -> Result<usize, BvhError> {
        let t = self.expect(what)?;
        match t.text.parse::<usize>() {
            Ok(n) if n <= max => Ok(n),
            Ok(n) => Err(t.at.err(format!("{what}: {n} is over the limit of {max}"))),
            Err(_) => Err(t
                .at
                .err(format!("{what}: `{}` is not a whole number", t.text))),
        }
    }
}

pub(super) struct Hierarchy {
    pub(super) joints: Vec<Joint>,
    pub(super) channels: usize,
}

/// The `HIERARCHY`, up to and including `MOTION`; errors at the word.
pub(super) fn hierarchy(tokens: &mut Tokens) -> Result<Hierarchy, BvhError> {
    let mut joints: Vec<Joint> = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut pending: Option<usize> = None; // the joint whose `{` comes next
    let mut channels = 0usize;
    let mut motion = None;
    while let Some(t) = tokens.next() {
        match t.text {
            "HIERARCHY" => {}
            "ROOT" | "JOINT" => {
                let name = tokens.expect("a joint's name")?.text.to_string();
                if joints.len() >= MAX_JOINTS {
                    return Err(t.at.err(format!("more than {MAX_JOINTS} joints")));
                }
                let parent = stack.last().copied().flatten();
                joints.push(Joint {
                    name,
                    parent,
                    offset: Vec3::ZERO,
                    channels: Vec::new(),
                    first: 0,
                });
                pending = Some(joints.len() - 1);
            }
            "End" => {
                tokens.next();
                pending = None;
            }
            "{" => {
                if stack.len() >= MAX_DEPTH {
                    return Err(t
                        .at
                        .err(format!("joints nested more than {MAX_DEPTH} deep")));
                }
                stack.push(pending.take());
            }
            "}" => {
                stack.pop().ok_or_else(|| t.at.err("unbalanced `}`"))?;
            }
            "OFFSET" => {
                let o = Vec3::new(
                    tokens.number("OFFSET x")?,
                    tokens.number("OFFSET y")?,
                    tokens.number("OFFSET z")?,
                );
                if let Some(Some(j)) = stack.last() {
                    joints[*j].offset = o;
                }
            }
            "CHANNELS" => {
                let j = stack
                    .last()
                    .copied()
                    .flatten()
                    .ok_or_else(|| t.at.err("CHANNELS outside a joint"))?;
                let n = tokens.count("CHANNELS count", CHANNEL_NAMES.len())?;
                let mut names = Vec::with_capacity(n);
                for _ in 0..n {
                    let c = tokens.expect("a channel name")?;
                    if !CHANNEL_NAMES.contains(&c.text) || names.iter().any(|x| x == c.text) {
                        return Err(c.at.err(format!(
                            "joint `{}`: `{}` is not one of {} (each at most once)",
                            joints[j].name,
                            c.text,
                            CHANNEL_NAMES.join(", ")
                        )));
                    }
                    names.push(c.text.to_string());
                }
                if !joints[j].channels.is_empty() {
                    return Err(t
                        .at
                        .err(format!("joint `{}` has two CHANNELS lines", joints[j].name)));
                }
                joints[j].first = channels;
                joints[j].channels = names;
                channels += n;
            }
            "MOTION" => {
                motion = Some(t.at);
                break;
            }
            other => return Err(t.at.err(format!("unexpected `{other}` in HIERARCHY"))),
        }
    }
    let at = motion.unwrap_or_else(|| tokens.end());
    if joints.is_empty() {
        return Err(at.err("no joints"));
    }
    if !stack.is_empty() {
        return Err(at.err("unbalanced `{`: a joint is not closed before MOTION"));
    }
    if channels == 0 {
        return Err(at.err("no joint has CHANNELS: the file has no motion"));
    }
    Ok(Hierarchy { joints, channels })
}

/// `Frames:` and `Frame Time:`, and where they were (for their errors).
pub(super) fn motion_header(tokens: &mut Tokens) -> Result<(usize, f32, Pos), BvhError> {
    let mut frames_n = 0usize;
    let mut frame_time = 0.0f32;
    let mut at = tokens.peek().map_or_else(|| tokens.end(), |t| t.at);
    while let Some(t) = tokens.peek() {
        match t.text {
            "Frames:" => {
                tokens.next();
                at = t.at;
                frames_n = tokens.count("Frames", MAX_FRAMES)?;
            }
            "Frame" => {
                tokens.next();
                at = t.at;
                match tokens.next() {
                    Some(w) if w.text == "Time:" => {}
                    Some(w) => return Err(w.at.err("expected `Frame Time:`")),
                    None => return Err(tokens.end().err("expected `Frame Time:`")),
                }
                frame_time = tokens.number("Frame Time")?;
            }
            _ => break,
        }
    }
    if frames_n == 0 || frame_time <= 0.0 {
        return Err(at.err(format!(
            "MOTION needs at least one frame and a positive frame time (found {frames_n} frames, frame time {frame_time})"
        )));
    }
    Ok((frames_n, frame_time, at))
}

/// The motion's values, `frames_n` lines of `channels` values each.
pub(super) fn motion_rows(
    tokens: &mut Tokens,
    frames_n: usize,
    channels: usize,
    header: Pos,
) -> Result<Vec<f32>, BvhError> {
    let needed = frames_n * channels; // ≤ MAX_FRAMES × 6 × MAX_JOINTS: no overflow
    let mut values = Vec::with_capacity(needed.min(1 << 20));
    let short = |frame: usize, n: usize, at: Pos| {
        at.err(format!(
            "frame {frame} has {n} values, the hierarchy's CHANNELS give {channels} (one value \
             each, one frame a line)"
        ))
    };
    // The current frame: its number (1-based), line, first word and values so far.
    let mut row: Option<(usize, usize, Pos, usize)> = None;
    while let Some(t) = tokens.next() {
        let (frame, line, first, n) = match row {
            Some(r) if r.1 == t.at.line => r,
            _ => {
                let frame = match row {
                    Some((frame, _, first, n)) if n < channels => {
                        return Err(short(frame, n, first))
                    }
                    Some((frame, ..)) => frame + 1,
                    None => 1,
                };
                if frame > frames_n {
                    return Err(t.at.err(format!(
                        "a frame more than the {frames_n} that `Frames:` gives (one frame a line)"
                    )));
                }
                (frame, t.at.line, t.at, 0)
            }
        };
        if n == channels {
            return Err(t.at.err(format!(
                "frame {frame} has more than {channels} values (one per channel of the \
                 hierarchy, one frame a line): `{}` is one too many",
                t.text
            )));
        }
        match t.text.parse::<f32>() {
            Ok(v) if v.is_finite() => values.push(v),
            _ => {
                return Err(t
                    .at
                    .err(format!("bad motion value `{}` (a finite number)", t.text)))
            }
        }
        row = Some((frame, line, first, n + 1));
    }
    match row {
        Some((frame, _, first, n)) if n < channels => Err(short(frame, n, first)),
        Some((frame, ..)) if frame < frames_n => Err(tokens.end().err(format!(
            "MOTION needs {frames_n} frames of {channels} values, found {frame}"
        ))),
        None => Err(header.err(format!(
            "MOTION needs {frames_n} frames of {channels} values, found none"
        ))),
        _ => Ok(values),
    }
}

#[cfg(test)]
mod tests {
    use crate::hair::bvh::Bvh;

    const TWO: &str = "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  CHANNELS 2 Xrotation Yrotation\n}\n\
                       MOTION\nFrames: 2\nFrame Time: 0.1\n";

    #[test]
    fn a_motion_row_must_hold_one_value_per_channel() {
        assert!(Bvh::parse(&format!("{TWO}1 2\n3 4\n")).is_ok());
        // Too many values in a row: accepted before (the rows slid along).
        let e = Bvh::parse(&format!("{TWO}1 2 9\n3 4\n")).unwrap_err();
        assert_eq!((e.line, e.column), (10, 5), "{e}");
        assert!(e.message.contains("frame 1 has more than 2 values"), "{e}");
        assert!(e.message.contains("`9` is one too many"), "{e}");
        // A long row made up for by a short one: accepted before.
        let e = Bvh::parse(&format!("{TWO}1 2 3\n4\n")).unwrap_err();
        assert_eq!((e.line, e.column), (10, 5), "{e}");
        let e = Bvh::parse(&format!("{TWO}1\n2 3\n")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "10:1: frame 1 has 1 values, the hierarchy's CHANNELS give 2 (one value each, \
             one frame a line)"
        );
        let e = Bvh::parse(&format!("{TWO}1 2\n")).unwrap_err();
        assert!(
            e.message.contains("needs 2 frames of 2 values, found 1"),
            "{e}"
        );
        let e = Bvh::parse(&format!("{TWO}1 2\n3 4\n5 6\n")).unwrap_err();
        assert_eq!((e.line, e.column), (12, 1), "{e}");
        assert!(
            e.message.contains("more than the 2 that `Frames:` gives"),
            "{e}"
        );
        // Windows line ends and blank lines between rows are fine.
        let crlf = format!("{TWO}1 2\n\n3 4\n").replace('\n', "\r\n");
        assert!(Bvh::parse(&crlf).is_ok());
    }

    #[test]
    fn every_error_has_its_line_and_column() {
        let cases = [
            (
                "HIERARCHY\nROOT A\n{\n  OFFSET 0 nan 0\n",
                (4, 12),
                "OFFSET y: `nan`",
            ),
            ("HIERARCHY\n  BONE A\n", (2, 3), "unexpected `BONE`"),
            ("HIERARCHY\n}\n", (2, 1), "unbalanced `}`"),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1 Wrotation\n",
                (4, 13),
                "`Wrotation`",
            ),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1",
                (4, 12),
                "unexpected end of file",
            ),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1 Xrotation\nMOTION\n",
                (5, 1),
                "not closed",
            ),
            (&format!("{TWO}1 2\nx 4\n"), (11, 1), "bad motion value `x`"),
            (
                &TWO.replace("Frames: 2", "Frames: two"),
                (8, 9),
                "Frames: `two`",
            ),
            (
                &TWO.replace("Frame Time:", "Frame Tim:"),
                (9, 7),
                "expected `Frame Time:`",
            ),
        ];
        for (text, (line, column), expect) in cases {
            let e = Bvh::parse(text).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{text:?}: {e}");
            assert!(e.message.contains(expect), "{text:?}: {e}");
        }
    }

    #[test]
    fn load_puts_the_file_before_the_line() {
        let dir = std::env::temp_dir().join(format!("fh-bvh-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.bvh");
        std::fs::write(&path, format!("{TWO}1 2 3\n3 4\n")).unwrap();
        let e = Bvh::load(&path).unwrap_err();
        let super::super::BvhFileError::Parse { error, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!((error.line, error.column), (10, 5), "{e}");
        let e = e.to_string();
        assert!(
            e.starts_with(&format!("{}:10:5: frame 1", path.display())),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
