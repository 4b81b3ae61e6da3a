//! Sporadic's numerical core: output regulation of a plant whose output is sampled at
//! Poisson-distributed instants (Basu, Ferrante, Fiacchini, *Output Regulation of Stochastic
//! Sampled-Data Systems with Post-processing Internal Model*, EJC 2023), with no GUI or web
//! dependency. It builds natively and for `wasm32-unknown-unknown` with the same solver path:
//! clarabel's SDP support over the project's pure-Rust `blas`/`lapack` crates (natively also
//! clarabel's supernodal LDL for the larger LMIs: ARCHITECTURE.md, "Determinism across
//! targets"). The mathematics, with the paper's equation labels, is in `docs/math.md`.
//!
//! # Data flow
//!
//! ```text
//! Scenario ─validate─▶ Model ─assumptions, design─▶ Design ─LMI (23)─▶ (Q, W)
//!                                                     │                  │
//!                                                     └─ exact moments ◀─┴─▶ Monte-Carlo
//! ```
//!
//! [`scenario`] parses the file format and validates it, with a job's overrides, into one
//! [`Model`]; [`assumptions`] checks the standing assumptions; [`design`] builds the internal
//! model, the stabilizer and the extended matrices; [`synthesis`] solves LMI (23) ([`lmi`] over
//! [`sdp`]) with certified searches for γ_max(λ) and λ_min(γ); [`moments`] gives the exact
//! mean-square rates every design is checked by; [`engine`] runs the exact Monte-Carlo of the
//! closed loop of [`closed_loop`] under the sampling processes of [`sampling`]. [`job`] is the
//! one orchestration layer on top: what the CLI and the app's worker run.
//!
//! # Example: the paper's Example 1
//!
//! Synthesize the hybrid observer at (λ, γ) = (2, 0.1) and check it by its exact rate:
//!
//! ```
//! use sporadic_core::{CancelToken, Job, JobOutput, Scenario, run};
//!
//! let text = include_str!("../../../assets/presets/example1.json");
//! let (scenario, _model) = Scenario::from_json(text)?;
//! let job = Job::Synthesize { scenario, sampling_rate: Some(2.0), decay_rate: Some(0.1) };
//! let JobOutput::Synthesis(report) = run(&job, &CancelToken::new(), &mut |_| {})? else {
//!     unreachable!("a synthesis job answers with a synthesis report")
//! };
//! assert!(report.feasible, "LMI (23) is feasible at λ = 2, γ = 0.1");
//! // A solver's "solved" is no proof: the design's exact mean-square rate confirms γ.
//! assert!(report.verified && report.ms_decay_rate.unwrap() >= 0.1);
//! # Ok::<(), sporadic_core::CoreError>(())
//! ```

pub mod assumptions;
pub mod cancel;
pub mod closed_loop;
pub mod design;
pub mod engine;
pub mod error;
pub mod finite;
mod infimum;
mod ipm;
pub mod job;
pub mod limits;
pub mod linalg;
pub mod lmi;
pub mod moments;
pub mod optimize;
pub mod parallel;
pub mod progress;
pub mod rates;
pub mod renewal;
pub mod sampling;
pub mod scenario;
pub mod sdp;
pub mod synthesis;

pub use cancel::CancelToken;
pub use error::{CoreError, ErrorKind, Result};
pub use job::{
    CheckReport, FrontEndReport, Job, JobOutput, Outcome, SimulationReport, SimulationShare,
    VerifyReport, run,
};
pub use progress::Progress;
pub use rates::{DecayRate, SamplingRate};
pub use scenario::{Model, Scenario, SimulationOverrides, parse_scenario};
pub use synthesis::{
    CurvePointSearch, CurveReport, MaxDecayReport, MinRateReport, SynthesisReport,
};

/// Version of the software, reported in every answer.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
