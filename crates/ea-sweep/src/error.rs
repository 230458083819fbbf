//! Errors of the sweep layer.

use ea_model::ModelError;

/// Everything that can go wrong above the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter is not physical.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A scenario file could not be read as a scenario.
    #[error("{source_name}:{line}:{column}: {message}")]
    Config {
        /// File name (or `<string>`).
        source_name: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A malformed request (empty speed list, bounds reversed…).
    #[error("invalid {field}: {message}")]
    Invalid {
        /// The argument.
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A discharge data or cell file problem.
    #[error(transparent)]
    Discharge(#[from] crate::discharge::DischargeError),
    /// The optimiser failed to converge.
    #[error("optimiser failed: {0}")]
    Optimizer(String),
}
