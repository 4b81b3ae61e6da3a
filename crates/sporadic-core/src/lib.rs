//! Sporadic's numerical core: output regulation of a plant whose output is sampled at
//! Poisson-distributed instants (Basu, Ferrante, Fiacchini, EJC 2023), with no GUI or web
//! dependency. It builds natively and for `wasm32-unknown-unknown` with the same solver path:
//! clarabel's SDP support over the project's pure-Rust `blas`/`lapack` crates.
//!
//! Data flow: [`scenario`] (parse, validate) → [`assumptions`] → [`design`] → [`synthesis`]
//! (LMI of [`lmi`] over [`sdp`]) → [`moments`] (exact verification) → simulation; [`job`]
//! wraps each step for runners that work off the UI thread.

pub mod assumptions;
pub mod cancel;
pub mod closed_loop;
pub mod design;
pub mod error;
pub mod job;
pub mod linalg;
pub mod lmi;
pub mod moments;
pub mod parallel;
pub mod sampling;
pub mod scenario;
pub mod sdp;
pub mod simulate;
pub mod synthesis;

pub use cancel::CancelToken;
pub use error::{CoreError, Result};

/// Version of the software, reported in every answer.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
