//! What the jobs have produced, each answer stamped with the editor's revision of the scenario
//! it was computed on: a result whose revision is not the editor's current one is stale, and
//! the panels mark it as such (a lookup, not a guess). Loading another scenario clears them.

use sporadic_core::job::{CheckReport, JobOutput, OptimizeReport, RobustnessReport, VerifyReport};
use sporadic_core::{
    CurveReport, MaxDecayReport, MinRateReport, SimulationReport, SynthesisReport,
};

/// An answer and what it was computed on.
#[derive(Clone, Debug)]
pub struct Stamped<T> {
    pub report: T,
    pub revision: u64,
    /// What was asked, for people ("λ = 2, γ = 0.1").
    pub label: String,
    /// When it was stored: [`Results::generation`] counts every answer stored.
    pub generation: u64,
}

#[derive(Default)]
pub struct Results {
    pub check: Option<Stamped<CheckReport>>,
    pub synthesis: Option<Stamped<SynthesisReport>>,
    pub max_decay: Option<Stamped<MaxDecayReport>>,
    pub min_rate: Option<Stamped<MinRateReport>>,
    pub curve: Option<Stamped<CurveReport>>,
    pub verify: Option<Stamped<VerifyReport>>,
    pub simulation: Option<Stamped<SimulationReport>>,
    pub optimize: Option<Stamped<OptimizeReport>>,
    pub robustness: Option<Stamped<RobustnessReport>>,
    /// How many answers have been stored (a lesson step reads only answers newer than its
    /// start).
    pub generation: u64,
}

impl Results {
    /// Keeps a job's output under the revision it ran on.
    pub fn store(&mut self, output: JobOutput, revision: u64, label: String) {
        self.generation += 1;
        let generation = self.generation;
        let stamp = |label: String| (revision, label, generation);
        fn put<T>(
            report: T,
            (revision, label, generation): (u64, String, u64),
        ) -> Option<Stamped<T>> {
            Some(Stamped {
                report,
                revision,
                label,
                generation,
            })
        }
        match output {
            JobOutput::Check(c) => self.check = put(*c, stamp(label)),
            JobOutput::Synthesis(s) => self.synthesis = put(*s, stamp(label)),
            JobOutput::MaxDecay(m) => self.max_decay = put(*m, stamp(label)),
            JobOutput::MinRate(m) => self.min_rate = put(*m, stamp(label)),
            JobOutput::Curve(c) => self.curve = put(*c, stamp(label)),
            JobOutput::Verify(v) => self.verify = put(*v, stamp(label)),
            JobOutput::Simulation(s) => self.simulation = put(*s, stamp(label)),
            JobOutput::Optimize(o) => self.optimize = put(*o, stamp(label)),
            JobOutput::Robustness(r) => self.robustness = put(*r, stamp(label)),
        }
    }

    /// Forgets every answer (another scenario), keeping the generation count.
    pub fn clear(&mut self) {
        *self = Results {
            generation: self.generation,
            ..Default::default()
        };
    }

    /// Some answer was computed on another revision than `revision`.
    pub fn any_stale(&self, revision: u64) -> bool {
        let r = |x: Option<u64>| x.is_some_and(|v| v != revision);
        r(self.check.as_ref().map(|s| s.revision))
            || r(self.synthesis.as_ref().map(|s| s.revision))
            || r(self.max_decay.as_ref().map(|s| s.revision))
            || r(self.min_rate.as_ref().map(|s| s.revision))
            || r(self.curve.as_ref().map(|s| s.revision))
            || r(self.verify.as_ref().map(|s| s.revision))
            || r(self.simulation.as_ref().map(|s| s.revision))
            || r(self.optimize.as_ref().map(|s| s.revision))
            || r(self.robustness.as_ref().map(|s| s.revision))
    }

    pub fn is_empty(&self) -> bool {
        self.check.is_none()
            && self.synthesis.is_none()
            && self.max_decay.is_none()
            && self.min_rate.is_none()
            && self.curve.is_none()
            && self.verify.is_none()
            && self.simulation.is_none()
            && self.optimize.is_none()
            && self.robustness.is_none()
    }
}
