//! The one error type of the core. Every variant names what was wrong in words a user can act
//! on; validation errors carry the scenario field and the expected shape. [`CoreError::kind`]
//! says whose problem it is (the input's, or the software's), which the CLI turns into its
//! exit status and the app into how it presents the error.

use serde::{Deserialize, Serialize};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error, Serialize, Deserialize)]
pub enum CoreError {
    /// A matrix or vector has the wrong dimensions.
    #[error("{field}: expected {expected}, got {got}")]
    Shape {
        field: String,
        expected: String,
        got: String,
    },
    /// A value is out of its allowed range, not finite, or otherwise unusable.
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
    /// A standing assumption of the theory fails (unstabilizable plant, resonance, ...); the
    /// fields are the scenario's matrices it concerns.
    #[error("assumption failed: {name} [{}]: {detail}", fields.join(", "))]
    Assumption {
        name: String,
        fields: Vec<String>,
        detail: String,
    },
    /// The design cannot be completed as asked (placement, a non-Hurwitz 𝔄_c, ...).
    #[error("design: {0}")]
    Design(String),
    /// The job was cancelled before it finished.
    #[error("cancelled")]
    Cancelled,
    /// A numerical routine could not produce a trustworthy answer.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The SDP solver could not be set up or run.
    #[error("solver: {0}")]
    Solver(String),
    /// The pieces of a job shared between workers do not fit together (a bug).
    #[error("internal: {0}")]
    Internal(String),
}

/// Whose problem an error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ErrorKind {
    /// The input cannot be used as given: the user can fix it (CLI exit status 2).
    Input,
    /// The software failed on a valid input (CLI exit status 1): a bug or a numerical limit.
    Internal,
    /// The caller cancelled the job.
    Cancelled,
}

impl CoreError {
    pub fn kind(&self) -> ErrorKind {
        match self {
            CoreError::Shape { .. }
            | CoreError::Invalid { .. }
            | CoreError::Assumption { .. }
            | CoreError::Design(_) => ErrorKind::Input,
            CoreError::Numerical(_) | CoreError::Solver(_) | CoreError::Internal(_) => {
                ErrorKind::Internal
            }
            CoreError::Cancelled => ErrorKind::Cancelled,
        }
    }

    /// The scenario field the error is about, when it names one.
    pub fn field(&self) -> Option<&str> {
        match self {
            CoreError::Shape { field, .. } | CoreError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }

    /// An invalid value of a field.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        CoreError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// A numerical routine's failure.
    pub fn numerical(message: impl Into<String>) -> Self {
        CoreError::Numerical(message.into())
    }
}

pub type Result<T, E = CoreError> = std::result::Result<T, E>;
