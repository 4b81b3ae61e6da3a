//! "Run all": check, then verify a given design or synthesize one, then a Monte-Carlo on the
//! editor's own settings (paths, horizon, process) — what a first visit, a share link with
//! `run=all` and the R key run. The browser test reads its summary from the page.

use sporadic_core::job::JobOutput;

use super::commands::Action;

/// A step of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Check,
    Design,
    Simulate,
}

/// A running pipeline.
#[derive(Clone, Debug)]
pub struct Pipeline {
    pub stage: Stage,
    /// The scenario has a given observer: the design step verifies it.
    pub given_observer: bool,
    /// Paths and horizon of the Monte-Carlo when asked for explicitly (a link's
    /// `paths=`, `horizon=`); otherwise the editor's.
    pub paths: Option<usize>,
    pub horizon: Option<f64>,
    /// Report the outcome to the page (the browser test reads it).
    pub report: bool,
}

impl Pipeline {
    pub fn new(given_observer: bool) -> Self {
        Self {
            stage: Stage::Check,
            given_observer,
            paths: None,
            horizon: None,
            report: false,
        }
    }

    /// The action of the current stage.
    pub fn action(&self) -> Action {
        match self.stage {
            Stage::Check => Action::Check,
            Stage::Design if self.given_observer => Action::Verify,
            Stage::Design => Action::Synthesize,
            Stage::Simulate => Action::Simulate,
        }
    }

    /// The next stage after `output`, or None when the pipeline is done (or cannot go on: an
    /// infeasible synthesis leaves nothing to simulate).
    pub fn advance(&mut self, output: &JobOutput) -> Option<Action> {
        self.stage = match (self.stage, output) {
            (Stage::Check, JobOutput::Check(c)) if c.design.is_some() => Stage::Design,
            (Stage::Design, JobOutput::Synthesis(s)) if s.feasible => Stage::Simulate,
            (Stage::Design, JobOutput::Verify(_)) => Stage::Simulate,
            _ => return None,
        };
        Some(self.action())
    }
}
