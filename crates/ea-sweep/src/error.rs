//! The one error type of the study layer, with the class a front end maps to its exit code or
//! exception ([`Error::kind`]): bad input (exit 2, `ValueError`), a valid request that no speed
//! can fly (exit 3, `InfeasibleMissionError`), or a bug (exit 1, `RuntimeError`).

use ea_model::ModelError;

/// What class of failure an [`Error`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The request is wrong: an argument, a file, a value out of range. Exit 2.
    BadInput,
    /// The request is valid but no cruise speed can fly the mission. Exit 3.
    Infeasible,
    /// A bug: please report it. Exit 1.
    Internal,
    /// The user stopped the work (Ctrl-C). Exit 130.
    Interrupted,
}

/// A file that could not be read as its schema, located: `file:line:column: message` (a
/// scenario file here, a fleet file in `ea_fleet`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}:{line}:{column}: {message}")]
pub struct ConfigError {
    /// File name (or `<string>`).
    pub source_name: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What is wrong and what is accepted.
    pub message: String,
}

impl ConfigError {
    /// The error at byte `offset` of the file `source_name` whose text is `text`
    /// ([`ea_io::line_col`]; line 1, column 1 without an offset).
    pub fn at(source_name: &str, text: &str, offset: Option<usize>, message: String) -> Self {
        let (line, column) = offset.map_or((1, 1), |o| ea_io::line_col(text, o));
        Self {
            source_name: source_name.to_string(),
            line,
            column,
            message,
        }
    }
}

/// Everything that can go wrong above the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter is not physical.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A scenario file could not be read as a scenario.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A malformed request (empty speed list, bounds reversed…).
    #[error("invalid {field}: {message}")]
    Invalid {
        /// The argument.
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A call that gives neither or both of two alternatives, in words (`give cell or preset,
    /// not both`): bad input.
    #[error("{0}")]
    Usage(String),
    /// A discharge data or cell file problem.
    #[error(transparent)]
    Discharge(#[from] crate::discharge::DischargeError),
    /// The optimiser failed to converge.
    #[error("optimiser failed: {0}")]
    Optimizer(String),
    /// The first flight of the mission cannot be flown on a new pack (e.g. a segment reaches
    /// the cutoff voltage): the message names the segment.
    #[error("{message}")]
    FirstFlight {
        /// What stops the first flight.
        message: String,
    },
    /// Not one of the speeds can fly the leg on a new pack within the DOD limit.
    #[error(
        "{}",
        crate::uam::no_feasible_message(
            *.min_speed_kmh,
            *.max_speed_kmh,
            *.leg_km,
            *.dod_max,
            *.shallowest_speed_kmh,
            *.shallowest_dod
        )
    )]
    NoFeasibleSpeed {
        /// Lowest speed tried, km/h.
        min_speed_kmh: f64,
        /// Highest speed tried, km/h.
        max_speed_kmh: f64,
        /// The leg, km.
        leg_km: f64,
        /// The DOD limit, fraction.
        dod_max: f64,
        /// The speed whose first flight needs the least DOD, km/h.
        shallowest_speed_kmh: f64,
        /// The DOD that first flight needs, fraction (`> dod_max`).
        shallowest_dod: f64,
    },
    /// The run was cancelled between two chunks of work (Ctrl-C).
    #[error("interrupted: stopped before the run was complete, nothing was written")]
    Interrupted,
}

impl Error {
    /// The class of this error, for exit codes and exception types.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Optimizer(_) => ErrorKind::Internal,
            Error::NoFeasibleSpeed { .. } | Error::FirstFlight { .. } => ErrorKind::Infeasible,
            Error::Interrupted => ErrorKind::Interrupted,
            _ => ErrorKind::BadInput,
        }
    }

    /// Whether this is [`Error::NoFeasibleSpeed`] (the request was valid, the mission is not
    /// flyable), as opposed to bad input.
    pub fn is_infeasible(&self) -> bool {
        self.kind() == ErrorKind::Infeasible
    }

    /// An [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
}
