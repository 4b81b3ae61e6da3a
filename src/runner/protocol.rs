//! Messages between the app and its worker, as serde types, encoded as CBOR bytes over
//! `postMessage` in the browser: compact, typed, and exact for every f64 (the core's answers
//! carry only finite numbers, `sporadic_core::finite`).

use serde::{Deserialize, Serialize};
use sporadic_core::Progress;
use sporadic_core::job::{Job, Outcome};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ToWorker {
    Run { id: u64, job: Box<Job> },
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum FromWorker {
    /// Sent once the worker's wasm is initialized; nothing is sent to it before.
    Ready,
    Progress {
        id: u64,
        progress: Progress,
    },
    Done {
        id: u64,
        outcome: Box<Outcome>,
    },
    /// A message the worker could not read.
    Error {
        id: Option<u64>,
        message: String,
    },
}

/// Runs one job as the worker does, reporting through `send`; panics become errors.
pub fn serve(
    id: u64,
    job: &Job,
    cancel: &sporadic_core::CancelToken,
    send: &mut dyn FnMut(FromWorker),
) {
    let outcome = {
        let mut progress = |p: Progress| send(FromWorker::Progress { id, progress: p });
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            sporadic_core::job::run(job, cancel, &mut progress)
        }))
    };
    match outcome {
        Ok(outcome) => send(FromWorker::Done {
            id,
            outcome: Box::new(outcome),
        }),
        Err(_) => send(FromWorker::Error {
            id: Some(id),
            message: "the computation panicked".into(),
        }),
    }
}

/// Encodes a message for `postMessage`.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    ciborium::into_writer(message, &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// Decodes a message received from `postMessage`.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, String> {
    ciborium::from_reader(bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sporadic_core::CancelToken;
    use sporadic_core::scenario::Scenario;

    /// Every kind of outcome survives the worker's encoding, NaN and ∞ included.
    #[test]
    fn outcomes_round_trip_through_the_worker_encoding() {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        let jobs = [
            Job::Check {
                scenario: scenario.clone(),
            },
            // Infeasible: clarabel reports a NaN objective.
            Job::Synthesize {
                scenario: scenario.clone(),
                sampling_rate: Some(1.0),
                decay_rate: Some(0.1),
            },
            Job::Simulate {
                scenario: scenario.clone(),
                overrides: sporadic_core::SimulationOverrides {
                    paths: Some(3),
                    horizon: Some(0.2),
                    ..Default::default()
                },
            },
            Job::Verify { scenario },
        ];
        for job in jobs {
            let mut sent = Vec::new();
            serve(7, &job, &CancelToken::new(), &mut |m| sent.push(m));
            for m in sent {
                let bytes = encode(&m).expect("encodes");
                let back: FromWorker = decode(&bytes).expect("decodes");
                // NaN ≠ NaN, so compare the re-encoded bytes.
                assert_eq!(encode(&back).expect("encodes"), bytes);
            }
            let request = encode(&ToWorker::Run {
                id: 1,
                job: Box::new(job),
            })
            .expect("encodes");
            let _: ToWorker = decode(&request).expect("decodes");
        }
    }
}
