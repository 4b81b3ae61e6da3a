//! Runs core jobs off the UI thread: a `std::thread` natively, a Web Worker in the browser.
//! Both speak the same protocol (`protocol.rs`, CBOR over `postMessage` in the browser) and report
//! [`RunnerEvent`]s that the app drains once per frame. A new job supersedes the running one;
//! a job that fails, panics, or takes its worker down becomes an event, never a crash of the UI.

pub mod protocol;

#[cfg(not(target_arch = "wasm32"))]
mod native;
#[cfg(target_arch = "wasm32")]
mod web;

use sporadic_core::Progress;
use sporadic_core::job::{Job, Outcome};

/// What the runner reports back.
#[derive(Clone, Debug)]
pub enum RunnerEvent {
    Progress {
        id: u64,
        progress: Progress,
    },
    Done {
        id: u64,
        outcome: Box<Outcome>,
    },
    /// The job could not finish for a reason outside the core (a panic, a dead worker).
    Failed {
        id: u64,
        message: String,
    },
}

/// The app's handle on its background worker.
pub struct Runner {
    #[cfg(not(target_arch = "wasm32"))]
    backend: native::NativeBackend,
    #[cfg(target_arch = "wasm32")]
    backend: web::WebBackend,
    next_id: u64,
    current: Option<u64>,
}

impl Runner {
    /// Starts the worker; `ctx` is woken whenever an event arrives.
    pub fn new(ctx: egui::Context) -> Self {
        Self {
            #[cfg(not(target_arch = "wasm32"))]
            backend: native::NativeBackend::new(ctx),
            #[cfg(target_arch = "wasm32")]
            backend: web::WebBackend::new(ctx),
            next_id: 1,
            current: None,
        }
    }

    /// Runs `job`, superseding (cancelling) the running one. Returns the job's id.
    pub fn submit(&mut self, job: Job) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        if self.current.is_some() {
            self.backend.cancel();
        }
        self.current = Some(id);
        self.backend.submit(id, job);
        id
    }

    /// Cancels the running job, if any.
    pub fn cancel(&mut self) {
        if self.current.take().is_some() {
            self.backend.cancel();
        }
    }

    /// The id of the job whose results the app is waiting for.
    pub fn current(&self) -> Option<u64> {
        self.current
    }

    /// The worker is up (in the browser: it has said it is ready).
    pub fn ready(&self) -> bool {
        self.backend.ready()
    }

    /// Events since the last call. Only events of the current job are returned; those of
    /// superseded jobs are dropped here.
    pub fn poll(&mut self) -> Vec<RunnerEvent> {
        let current = self.current;
        let events: Vec<RunnerEvent> = self
            .backend
            .drain()
            .into_iter()
            .filter(|e| {
                let id = match e {
                    RunnerEvent::Progress { id, .. }
                    | RunnerEvent::Done { id, .. }
                    | RunnerEvent::Failed { id, .. } => *id,
                };
                Some(id) == current
            })
            .collect();
        if events
            .iter()
            .any(|e| matches!(e, RunnerEvent::Done { .. } | RunnerEvent::Failed { .. }))
        {
            self.current = None;
        }
        events
    }
}
