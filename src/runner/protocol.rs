//! Messages between the app and its worker, as serde types (JSON strings over
//! `postMessage` in the browser).

use serde::{Deserialize, Serialize};
use sporadic_core::job::{Job, Outcome};
use sporadic_core::synthesis::Progress;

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
