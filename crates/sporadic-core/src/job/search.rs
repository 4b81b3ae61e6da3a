//! The certified searches as jobs: `max-decay` (γ_max at the model's λ), `min-rate`
//! (λ_min at its γ) and `curve` (λ_min on a γ grid). The searches themselves are numerics of
//! `synthesis.rs`; this file checks the request and resolves the threads.

use crate::cancel::CancelToken;
use crate::error::{CoreError, Result};
use crate::limits::MAX_CURVE_POINTS;
use crate::progress::Progress;
use crate::scenario::{Model, positive};
use crate::synthesis::{self, CurveReport, DecayGrid, MaxDecayReport, MinRateReport};

use super::synthesize::required_decay_rate;

pub(super) fn max_decay(
    model: &Model,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<MaxDecayReport> {
    let design = super::prepare(model)?;
    synthesis::max_decay(&design, model.sampling_rate, model.margin, cancel, progress)
}

pub(super) fn min_rate(model: &Model, cancel: &CancelToken) -> Result<MinRateReport> {
    let design = super::prepare(model)?;
    let gamma = required_decay_rate(model)?;
    synthesis::min_rate(&design, gamma, model.margin, cancel)
}

/// The γ grid and threads of a curve request, as given.
pub(super) struct CurveRequest {
    pub decay_from: f64,
    pub decay_to: f64,
    pub points: usize,
    pub threads: Option<usize>,
}

impl CurveRequest {
    fn grid(&self) -> Result<DecayGrid> {
        let from = positive("curve.decay_from", self.decay_from)?;
        let to = positive("curve.decay_to", self.decay_to)?;
        if to < from {
            return Err(CoreError::invalid(
                "curve.decay_to",
                format!("must be ≥ curve.decay_from ({from}), got {to}"),
            ));
        }
        if self.points == 0 || self.points > MAX_CURVE_POINTS {
            return Err(CoreError::invalid(
                "curve.points",
                format!("must be in 1..={MAX_CURVE_POINTS}, got {}", self.points),
            ));
        }
        Ok(DecayGrid {
            from,
            to,
            points: self.points,
        })
    }
}

pub(super) fn curve(
    model: &Model,
    request: &CurveRequest,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<CurveReport> {
    let grid = request.grid()?;
    let threads = super::resolve_threads(request.threads, "threads")?;
    let design = super::prepare(model)?;
    super::cost::curve(&design, grid.points)?;
    synthesis::curve(&design, grid, model.margin, threads, cancel, progress)
}

/// The pool's share of a curve: the searches of the points `indices` (on one thread; a
/// browser worker has one). Checked and priced like the whole curve.
pub(super) fn curve_points(
    model: &Model,
    request: &CurveRequest,
    indices: &[usize],
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<synthesis::CurvePointSearch>> {
    let grid = request.grid()?;
    let design = super::prepare(model)?;
    super::cost::curve(&design, grid.points)?;
    synthesis::curve_points(&design, grid, model.margin, indices, 1, cancel, progress)
}

/// The pool's last step: the curve from every point's search.
pub(super) fn assemble_curve(
    model: &Model,
    request: &CurveRequest,
    searches: Vec<synthesis::CurvePointSearch>,
) -> Result<CurveReport> {
    let grid = request.grid()?;
    let design = super::prepare(model)?;
    synthesis::assemble_curve(&design, grid, model.margin, searches)
}
