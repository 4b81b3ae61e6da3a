//! A sequence of actions run one after the other: Run all (check, then verify a given design
//! or synthesize one, then a Monte-Carlo on the editor's own settings — what a first visit, a
//! share link with `run=all` and the R key run), or the actions of a lesson step. The
//! browser test reads Run all's summary from the page.

use std::collections::VecDeque;

use sporadic_core::job::JobOutput;

use super::commands::Action;

/// An entry of a pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Run(Action),
    /// Verify the given observer, or synthesize one when there is none.
    Design,
}

/// A running pipeline.
#[derive(Clone, Debug)]
pub struct Pipeline {
    stages: VecDeque<Stage>,
    /// The scenario has a given observer: the design stage verifies it.
    pub given_observer: bool,
    /// Report the outcome to the page (the browser test reads it).
    pub report: bool,
}

impl Pipeline {
    /// Check → design → Monte-Carlo.
    pub fn run_all(given_observer: bool) -> Self {
        Self::of(
            [
                Stage::Run(Action::Check),
                Stage::Design,
                Stage::Run(Action::Simulate),
            ],
            given_observer,
        )
    }

    pub fn of(stages: impl IntoIterator<Item = Stage>, given_observer: bool) -> Self {
        Self {
            stages: stages.into_iter().collect(),
            given_observer,
            report: false,
        }
    }

    fn action_of(&self, stage: Stage) -> Action {
        match stage {
            Stage::Run(a) => a,
            Stage::Design if self.given_observer => Action::Verify,
            Stage::Design => Action::Synthesize,
        }
    }

    /// Takes the next action off the pipeline.
    pub fn next_action(&mut self) -> Option<Action> {
        let stage = self.stages.pop_front()?;
        Some(self.action_of(stage))
    }

    /// The next action after `output`, or None when the pipeline is done — or cannot go on:
    /// a check without a regulator leaves nothing to design, and an infeasible synthesis
    /// nothing to simulate (the pipeline is then emptied, and `blocked` says so).
    pub fn advance(&mut self, output: &JobOutput) -> Option<Action> {
        if self.blocks(output) {
            self.stages.clear();
            return None;
        }
        self.next_action()
    }

    /// `output` leaves the rest of the pipeline without what it needs.
    pub fn blocks(&self, output: &JobOutput) -> bool {
        let Some(next) = self.stages.front() else {
            return false;
        };
        match output {
            JobOutput::Check(c) => c.design.is_none(),
            JobOutput::Synthesis(s) => !s.feasible && *next == Stage::Run(Action::Simulate),
            _ => false,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }
}
