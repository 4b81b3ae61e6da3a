//! Progress of a long computation, reported to runners between units of work.

use serde::{Deserialize, Serialize};

/// A fraction in [0, 1] and what is being done.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Progress {
    pub fraction: f64,
    pub message: String,
}

impl Progress {
    pub fn new(fraction: f64, message: impl Into<String>) -> Self {
        Self {
            fraction,
            message: message.into(),
        }
    }
}
