//! The one error type of the core. Every variant names what was wrong in words a user can act
//! on; validation errors carry the field path and the expected shape.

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
    /// A standing assumption of the theory fails (unstabilizable plant, resonance, ...).
    #[error("assumption failed: {name}: {detail}")]
    Assumption { name: String, detail: String },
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
}

pub type Result<T, E = CoreError> = std::result::Result<T, E>;
