//! Frame numbers and lists on the command line: `--frames A-B` (or `A`) and
//! lists such as `24,48` or `1-12,24` (`render --frames`, `wedge
//! --sheet-frames`), each frame from 0 to [`MAX_FRAME`]. Shared by the
//! commands' argument definitions and the commands that read them.
//!
//! ```ignore
//! // (binary-private module)
//! assert_eq!(parse_frames("1-48"), Ok((1, 48)));
//! assert_eq!(parse_frame_list("1-12,24"), Ok(vec![(1, 12), (24, 24)]));
//! ```

/// A frame range or list the command line refuses (the user's input).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FramesError {
    /// Not "A-B" or "A" with whole numbers.
    #[error("--frames {0}: expected A-B or A with whole frame numbers, e.g. 1-48")]
    Syntax(String),
    /// "B-A" with B after A.
    #[error("--frames {0}: the last frame comes before the first")]
    Backwards(String),
    /// A frame past [`MAX_FRAME`].
    #[error("--frames {text}: frame {frame} is out of range (allowed: 0 to {MAX_FRAME})")]
    OutOfRange {
        /// The range as given.
        text: String,
        /// The frame out of range.
        frame: u32,
    },
    /// A list with an item that is not a frame or a range.
    #[error("--frames {0}: expected A-B, A or a list of them, e.g. 24,48 or 1-12,24")]
    List(String),
}

impl From<FramesError> for super::CliError {
    fn from(e: FramesError) -> Self {
        super::CliError::input(e)
    }
}

/// The last frame number `--frames` accepts (as `output.frame_end`).
pub const MAX_FRAME: u32 = 99_999;

/// Parses "A-B" or "A" into an inclusive frame range of 0 to [`MAX_FRAME`].
pub fn parse_frames(text: &str) -> Result<(u32, u32), FramesError> {
    let bad = || FramesError::Syntax(text.to_string());
    let (a, b) = match text.split_once('-') {
        Some((a, b)) => (a.trim(), b.trim()),
        None => (text.trim(), text.trim()),
    };
    let a: u32 = a.parse().map_err(|_| bad())?;
    let b: u32 = b.parse().map_err(|_| bad())?;
    if b < a {
        return Err(FramesError::Backwards(text.to_string()));
    }
    if b > MAX_FRAME {
        return Err(FramesError::OutOfRange {
            text: text.to_string(),
            frame: b,
        });
    }
    Ok((a, b))
}

/// Parses a comma-separated list of "A-B" or "A" into inclusive frame ranges.
pub fn parse_frame_list(text: &str) -> Result<Vec<(u32, u32)>, FramesError> {
    text.split(',')
        .map(|part| parse_frames(part).map_err(|_| FramesError::List(text.to_string())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges() {
        assert_eq!(parse_frames("1-48"), Ok((1, 48)));
        assert_eq!(parse_frames("7"), Ok((7, 7)));
        assert!(parse_frames("9-3").is_err());
        assert!(parse_frames("a-b").is_err());
        assert!(parse_frames("-3").is_err());
        // The count of 0-4294967295 overflowed before.
        let e = parse_frames("0-4294967295").unwrap_err().to_string();
        assert!(e.contains("out of range (allowed: 0 to 99999)"), "{e}");
        assert_eq!(parse_frames("0-99999"), Ok((0, 99_999)));
        assert!(parse_frames("100000").is_err());
        assert_eq!(parse_frame_list("24,48"), Ok(vec![(24, 24), (48, 48)]));
        assert_eq!(parse_frame_list("1-12, 24"), Ok(vec![(1, 12), (24, 24)]));
        assert_eq!(parse_frame_list("5"), Ok(vec![(5, 5)]));
        assert!(parse_frame_list("24,").is_err());
        assert!(parse_frame_list("9-3,1").is_err());
    }
}
