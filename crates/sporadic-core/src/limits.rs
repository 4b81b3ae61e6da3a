//! Every documented limit in one place (docs/scenario.md, "Limits"): sizes of the scenario,
//! of a Monte-Carlo run and of a curve. Inputs beyond a limit are refused with an error that
//! names the field and the limit; nothing is clamped.

use serde::{Deserialize, Serialize};

/// Size bounds that keep every job interactive. The exact second-moment operator of χ̃ has
/// dimension (n+p)(n+p+1)/2 and its eigenvalues cost the cube of that, so the bound on the
/// regulator's state n is the binding one.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Limits {
    /// n_p, plant states.
    pub plant_states: usize,
    /// m, inputs.
    pub inputs: usize,
    /// p, regulated outputs.
    pub outputs: usize,
    /// q, exosystem states.
    pub exosystem_states: usize,
    /// n = n_p + n_ζ + n_z, the state of the extended closed loop 𝔄_c.
    pub closed_loop_states: usize,
}

/// The documented size limits.
pub const LIMITS: Limits = Limits {
    plant_states: 12,
    inputs: 4,
    outputs: 4,
    exosystem_states: 6,
    closed_loop_states: 24,
};

/// Largest magnitude of a scenario's entries: beyond it every product of the design (gains
/// times matrices, the moment operators) leaves the range where double precision means
/// anything.
pub const MAX_ENTRY: f64 = 1e12;

/// Most paths of a Monte-Carlo run.
pub const MAX_PATHS: usize = 100_000;
/// Most grid steps (horizon / step) of a run or of the exact trajectories.
pub const MAX_STEPS: usize = 200_000;
/// Most stored e_p values, paths × (steps + 1) × p.
pub const MAX_STORED_VALUES: usize = 20_000_000;
/// Most paths whose full trajectories are returned.
pub const MAX_DISPLAYED_PATHS: usize = 16;
/// Displayed paths when the request does not say (at most the number of paths).
pub const DEFAULT_DISPLAYED_PATHS: usize = 5;
/// Operations an optimization (`optimize`, each point of `curve --optimized`) or a
/// robustness study may take, by the cost model of `job/optimize.rs` (10 D³ per rate
/// evaluation, D = (n+p)(n+p+1)/2): calibrated to about 15 s on this 2-core machine.
pub const MAX_OPTIMIZE_WORK: f64 = 3e10;
/// Most rates of a robustness study (each at five processes).
pub const MAX_ROBUSTNESS_POINTS: usize = 200;
/// Most points of a λ(γ) curve.
pub const MAX_CURVE_POINTS: usize = 400;
/// Largest Erlang shape k.
pub const MAX_ERLANG_SHAPE: u32 = 1000;
/// Most sample instants drawn over all paths of a run (counted while drawing).
pub const MAX_SAMPLES: usize = 5_000_000;
/// Most samples of one path within one grid step (counted while drawing): the grid must
/// resolve the sampling.
pub const MAX_SAMPLES_PER_STEP: usize = 64;
/// Largest mean number of samples per grid step, λ·h (checked before drawing).
pub const MAX_MEAN_SAMPLES_PER_STEP: f64 = 8.0;
/// Most values of the displayed paths' full trajectories, displayed × (steps + 1) ×
/// (2p + m + n_p).
pub const MAX_DISPLAYED_VALUES: usize = 8_000_000;
/// Most multiply-adds of the Monte-Carlo engine, paths × steps × dim(s)² × front ends.
pub const MAX_ENGINE_WORK: f64 = 4e10;
/// Most work of an exact second-moment trajectory, (steps + 5 D) × D² multiply-adds with D
/// the half-vectorized dimension of the state (a matrix exponential of order D costs about
/// 5 D³ in matrix–vector equivalents): about 30 s natively. Beyond it, the trajectory of
/// the full error state (D up to 1378) is left out with a note; that of χ̃ always fits.
pub const MAX_MOMENT_WORK: f64 = 1e11;
/// The work of a search (γ_max, λ_min) in solves of LMI (23) weighted by size
/// (`lmi::solve_weight`; one unit is a solve of the paper's Example 1, 20 interior-point
/// iterations, about 4 ms here) and priced by the iterations each solve took: about 53 s on
/// one core. A search that reaches it stops and says so, with its bracket as it stands.
pub const MAX_SEARCH_WORK: f64 = 13_000.0;
/// The same for a whole λ(γ) curve, shared equally by its points so that the answer does not
/// depend on the number of threads: about 53 s on one core whatever the size (the soak run
/// measured 77 s at 20 000 units and 61 s at 15 000 for n = 24).
pub const MAX_CURVE_WORK: f64 = 13_000.0;
/// Solves a curve point typically needs: a curve whose points × this × weight exceeds
/// [`MAX_CURVE_WORK`] is refused before it starts (25 points of `two-output` fit, as the
/// app's default curve needs).
pub const TYPICAL_SOLVES_PER_POINT: f64 = 20.0;
