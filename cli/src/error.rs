//! CLI errors and exit codes.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success (also when stdout is closed early, e.g. `eaplan … \| head`) |
//! | 1 | internal error (a bug: please report it) |
//! | 2 | bad input: arguments, scenario files, data files, unwritable output paths |
//! | 3 | the request is valid but no cruise speed can fly the mission |
//! | 130 | interrupted (Ctrl-C) during a Monte Carlo run |

/// An error with its exit code and a one-line message.
#[derive(Debug, Clone, PartialEq)]
pub struct CliError {
    /// Process exit code.
    pub code: i32,
    /// One-line message, printed after `error: `.
    pub message: String,
}

/// Exit code for bad input.
pub const EXIT_USAGE: i32 = 2;
/// Exit code when the user interrupts a run (Ctrl-C: 128 + SIGINT).
pub const EXIT_INTERRUPTED: i32 = 130;
/// Exit code when no speed is feasible for the mission.
pub const EXIT_INFEASIBLE: i32 = 3;

impl CliError {
    /// Bad input (exit 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self {
            code: EXIT_USAGE,
            message: message.into(),
        }
    }
    /// A bug (exit 1).
    pub fn internal(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }
}

/// The exit code of a library error class.
pub fn exit_code(kind: ea_sweep::ErrorKind) -> i32 {
    match kind {
        ea_sweep::ErrorKind::BadInput => EXIT_USAGE,
        ea_sweep::ErrorKind::Infeasible => EXIT_INFEASIBLE,
        ea_sweep::ErrorKind::Internal => 1,
        ea_sweep::ErrorKind::Interrupted => EXIT_INTERRUPTED,
    }
}

impl From<ea_sweep::Error> for CliError {
    /// The exit code comes from the library's error class, not from the message.
    fn from(e: ea_sweep::Error) -> Self {
        Self {
            code: exit_code(e.kind()),
            message: e.to_string(),
        }
    }
}

impl From<ea_fleet::Error> for CliError {
    /// As for [`ea_sweep::Error`]: the code from [`ea_fleet::Error::kind`], the library's words.
    fn from(e: ea_fleet::Error) -> Self {
        Self {
            code: exit_code(e.kind()),
            message: e.to_string(),
        }
    }
}

impl From<ea_model::ModelError> for CliError {
    fn from(e: ea_model::ModelError) -> Self {
        CliError::usage(e.to_string())
    }
}
