//! The binary's wedge planning (`src/cli/wedge.rs`, compiled here as it
//! is) for the `wedge` fuzz target, with `src/cli/child.rs`,
//! `src/cli/error.rs` and `src/cli/frames.rs` as they are and stand-ins
//! for the two other binary modules it names: `out` (its `err_line!`
//! prints nothing) and `score` (the sheet's score label, empty: no sheet
//! is drawn).

/// Stand-in for `src/cli/out.rs`.
pub mod out {
    /// Formats its arguments and drops them.
    macro_rules! err_line {
        ($($t:tt)*) => {{
            let _ = format!($($t)*);
            true
        }};
    }
    pub(crate) use err_line;
}

/// Stand-in for `src/cli/score.rs`.
pub mod score {
    /// No score label.
    pub fn sheet_label(_file: &std::path::Path, _frame: u32) -> String {
        String::new()
    }
}

#[allow(dead_code)]
#[path = "../../../src/cli/child.rs"]
pub mod child;

#[allow(dead_code)]
#[path = "../../../src/cli/error.rs"]
pub mod error;
pub use error::CliError;

#[allow(dead_code)]
#[path = "../../../src/cli/frames.rs"]
pub mod frames;

#[allow(dead_code)]
#[path = "../../../src/cli/wedge.rs"]
pub mod wedge;
