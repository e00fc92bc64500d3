//! The command line's one error type: every command returns a [`CliError`],
//! whose [`Kind`] decides the exit code in one place ([`Kind::exit_code`]):
//! 2 for the user's input, 1 for a run failure, 128 + n for a stop by signal
//! n (130 for SIGINT, 143 for SIGTERM). `main` prints it and exits with it.

use firehair::signals;

/// Whose the failure is, which decides the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The user's input (scene, flags, files) is wrong: exit 2.
    Input,
    /// The run itself failed (I/O, a numerical blow-up, a child process): exit 1.
    Run,
    /// The run stopped on a signal (SIGINT, SIGTERM): exit 128 + its number.
    Stopped(i32),
}

impl Kind {
    /// The process's exit code for a failure of this kind.
    pub fn exit_code(self) -> u8 {
        match self {
            Kind::Input => 2,
            Kind::Run => 1,
            Kind::Stopped(signal) => signals::exit_code(signal),
        }
    }
}

/// A failed command: what to print, and whose the failure is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct CliError {
    /// Whose the failure is (the exit code).
    pub kind: Kind,
    /// What to print (one line or several).
    pub message: String,
}

impl CliError {
    /// Bad input from the user (scene, flags, files): exit code 2.
    pub fn input(message: impl ToString) -> Self {
        Self {
            kind: Kind::Input,
            message: message.to_string(),
        }
    }

    /// The run itself failed (I/O, numerical blow-up): exit code 1.
    pub fn run(message: impl ToString) -> Self {
        Self {
            kind: Kind::Run,
            message: message.to_string(),
        }
    }

    /// Stopped by `signal`, with the line that says how to go on.
    pub fn stopped(signal: i32, message: impl ToString) -> Self {
        Self {
            kind: Kind::Stopped(signal),
            message: message.to_string(),
        }
    }

    /// The exit code of this failure ([`Kind::exit_code`]).
    pub fn exit_code(&self) -> u8 {
        self.kind.exit_code()
    }

    /// The lines `main` prints on stderr: a stop by signal as one plain
    /// line that says how to go on, anything else as `error: ` lines.
    pub fn lines(&self) -> Vec<String> {
        match self.kind {
            Kind::Stopped(_) => vec![self.message.clone()],
            Kind::Input | Kind::Run => self
                .message
                .lines()
                .map(|l| format!("error: {l}"))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_has_its_exit_code() {
        assert_eq!(Kind::Input.exit_code(), 2);
        assert_eq!(Kind::Run.exit_code(), 1);
        assert_eq!(Kind::Stopped(signals::SIGINT).exit_code(), 130);
        assert_eq!(Kind::Stopped(signals::SIGTERM).exit_code(), 143);
        assert_eq!(CliError::input("x").exit_code(), 2);
        assert_eq!(CliError::run("x").exit_code(), 1);
        assert_eq!(CliError::stopped(signals::SIGTERM, "x").exit_code(), 143);
    }

    #[test]
    fn a_stop_prints_one_plain_line_an_error_prefixes_each_line() {
        let e = CliError::run("2 task(s) failed:\na\nb");
        assert_eq!(
            e.lines(),
            ["error: 2 task(s) failed:", "error: a", "error: b"]
        );
        let s = CliError::stopped(signals::SIGINT, "interrupted by SIGINT; resume with: x");
        assert_eq!(s.lines(), ["interrupted by SIGINT; resume with: x"]);
    }
}
