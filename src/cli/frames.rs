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

/// The last frame number `--frames` accepts (as `output.frame_end`).
pub const MAX_FRAME: u32 = 99_999;

/// Parses "A-B" or "A" into an inclusive frame range of 0 to [`MAX_FRAME`].
pub fn parse_frames(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--frames {text}: expected A-B or A with whole frame numbers, e.g. 1-48");
    let (a, b) = match text.split_once('-') {
        Some((a, b)) => (a.trim(), b.trim()),
        None => (text.trim(), text.trim()),
    };
    let a: u32 = a.parse().map_err(|_| bad())?;
    let b: u32 = b.parse().map_err(|_| bad())?;
    if b < a {
        return Err(format!(
            "--frames {text}: the last frame comes before the first"
        ));
    }
    if b > MAX_FRAME {
        return Err(format!(
            "--frames {text}: frame {b} is out of range (allowed: 0 to {MAX_FRAME})"
        ));
    }
    Ok((a, b))
}

/// Parses a comma-separated list of "A-B" or "A" into inclusive frame ranges.
pub fn parse_frame_list(text: &str) -> Result<Vec<(u32, u32)>, String> {
    text.split(',')
        .map(|part| {
            parse_frames(part).map_err(|_| {
                format!("--frames {text}: expected A-B, A or a list of them, e.g. 24,48 or 1-12,24")
            })
        })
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
        let e = parse_frames("0-4294967295").unwrap_err();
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
