//! Helpers shared by the integration tests: presets, prepared designs, and jobs run through
//! the public job API.

#![allow(dead_code)]

use sporadic_core::design::Design;
use sporadic_core::job::{Job, JobOutput, prepare, run};
use sporadic_core::{
    CancelToken, CoreError, Model, Scenario, SimulationOverrides, SimulationReport,
};

pub const EXAMPLE1: &str = include_str!("../../../../assets/presets/example1.json");
pub const EXAMPLE1_PUBLISHED: &str =
    include_str!("../../../../assets/presets/example1-published.json");
pub const EXAMPLE2: &str = include_str!("../../../../assets/presets/example2.json");
pub const EXAMPLE2_PUBLISHED: &str =
    include_str!("../../../../assets/presets/example2-published.json");
pub const TWO_OUTPUT_PRESET: &str = include_str!("../../../../assets/presets/two-output.json");
pub const RAMP: &str = include_str!("../../../../assets/presets/ramp-double-integrator.json");

pub fn scenario(text: &str) -> Scenario {
    Scenario::from_json(text).expect("preset").0
}

pub fn model(text: &str) -> Model {
    Scenario::from_json(text).expect("preset is valid").1
}

/// The validated model of a preset and its regulator.
pub fn prepared(text: &str) -> (Model, Design) {
    let m = model(text);
    let d = prepare(&m).expect("design");
    (m, d)
}

/// The `simulate` job on a scenario with overrides.
pub fn simulate(s: &Scenario, o: &SimulationOverrides) -> Result<SimulationReport, CoreError> {
    simulate_cancellable(s, o, &CancelToken::new())
}

pub fn simulate_cancellable(
    s: &Scenario,
    o: &SimulationOverrides,
    cancel: &CancelToken,
) -> Result<SimulationReport, CoreError> {
    let job = Job::Simulate {
        scenario: s.clone(),
        overrides: o.clone(),
    };
    match run(&job, cancel, &mut |_| {})? {
        JobOutput::Simulation(r) => Ok(*r),
        other => panic!("a simulation job answered {other:?}"),
    }
}
