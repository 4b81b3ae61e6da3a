//! Runs core jobs off the UI thread: a `std::thread` natively, a Web Worker in the browser,
//! or in the calling thread for UI tests. Every back end speaks the same protocol
//! (`protocol.rs`, CBOR over `postMessage` in the browser) and reports [`RunnerEvent`]s that
//! the app drains once per frame. A job that fails, panics, cannot be sent or takes its worker
//! down becomes an event, never a crash of the UI nor a silent wait.

#[cfg(not(target_arch = "wasm32"))]
mod native;
pub mod protocol;
#[cfg(target_arch = "wasm32")]
mod web;

use sporadic_core::Progress;
use sporadic_core::job::Outcome;

pub use protocol::Request;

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
    /// The job could not finish for a reason outside the core (a panic, a dead worker, a
    /// message that could not be encoded or posted).
    Failed {
        id: u64,
        message: String,
    },
    /// The last Monte-Carlo at full resolution, as CSV (or why there is none).
    Export {
        id: u64,
        csv: Result<String, String>,
    },
}

impl RunnerEvent {
    pub fn id(&self) -> u64 {
        match self {
            RunnerEvent::Progress { id, .. }
            | RunnerEvent::Done { id, .. }
            | RunnerEvent::Failed { id, .. }
            | RunnerEvent::Export { id, .. } => *id,
        }
    }
}

/// Where jobs run: a thread, a Web Worker, or the caller's thread (tests).
pub trait Backend {
    /// Starts a job as `id`; the back end runs one job at a time and `cancel` stops it.
    fn submit(&mut self, id: u64, request: Request);
    /// Asks for the last Monte-Carlo at full resolution (answered by an `Export` event).
    fn export(&mut self, id: u64);
    /// Stops the running job, if any (its events may still arrive; the runner drops them).
    fn cancel(&mut self);
    /// The back end can take a job (in the browser: the worker has said it is ready).
    fn ready(&self) -> bool;
    /// Events since the last call.
    fn drain(&mut self) -> Vec<RunnerEvent>;
}

/// Runs each job in the calling thread when its events are drained: deterministic, no
/// threads, no polling, for UI tests (and usable anywhere a frame may block).
#[derive(Default)]
pub struct InlineBackend {
    pending: Vec<Pending>,
    state: protocol::WorkerState,
}

enum Pending {
    Run(u64, Box<Request>),
    Export(u64),
}

impl Backend for InlineBackend {
    fn submit(&mut self, id: u64, request: Request) {
        self.pending.retain(|p| matches!(p, Pending::Export(_)));
        self.pending.push(Pending::Run(id, Box::new(request)));
    }
    fn export(&mut self, id: u64) {
        self.pending.push(Pending::Export(id));
    }
    fn cancel(&mut self) {
        self.pending.retain(|p| matches!(p, Pending::Export(_)));
    }
    fn ready(&self) -> bool {
        true
    }
    fn drain(&mut self) -> Vec<RunnerEvent> {
        let mut events = Vec::new();
        for p in std::mem::take(&mut self.pending) {
            match p {
                Pending::Run(id, request) => {
                    let cancel = sporadic_core::CancelToken::new();
                    self.state.serve(id, &request, &cancel, &mut |m| {
                        events.extend(protocol::event_of(m))
                    });
                }
                Pending::Export(id) => events.extend(protocol::event_of(self.state.export(id))),
            }
        }
        events
    }
}

/// The app's handle on its background worker.
pub struct Runner {
    backend: Box<dyn Backend>,
    next_id: u64,
    current: Option<u64>,
    /// Export requests not answered yet.
    exports: Vec<u64>,
}

impl Runner {
    /// The platform's back end (a thread natively, a Web Worker in the browser); `ctx` is
    /// woken whenever an event arrives.
    pub fn new(ctx: egui::Context) -> Self {
        #[cfg(not(target_arch = "wasm32"))]
        let backend: Box<dyn Backend> = Box::new(native::NativeBackend::new(ctx));
        #[cfg(target_arch = "wasm32")]
        let backend: Box<dyn Backend> = Box::new(web::WebBackend::new(ctx));
        Self::with_backend(backend)
    }

    /// A runner over a given back end (tests: [`InlineBackend`] or a scripted one).
    pub fn with_backend(backend: Box<dyn Backend>) -> Self {
        Self {
            backend,
            next_id: 1,
            current: None,
            exports: Vec::new(),
        }
    }

    /// Runs a job, stopping the running one first. Returns the job's id.
    pub fn submit(&mut self, request: impl Into<Request>) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        if self.current.is_some() {
            self.backend.cancel();
        }
        self.current = Some(id);
        self.backend.submit(id, request.into());
        id
    }

    /// Asks for the last Monte-Carlo at full resolution; the answer is an `Export` event
    /// (delivered whatever job runs meanwhile).
    pub fn export(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        self.exports.push(id);
        self.backend.export(id);
        id
    }

    /// Cancels the running job, if any.
    pub fn cancel(&mut self) {
        if self.current.take().is_some() {
            self.backend.cancel();
        }
    }

    /// The worker is up (in the browser: it has said it is ready).
    pub fn ready(&self) -> bool {
        self.backend.ready()
    }

    /// Events since the last call. Only events of the current job (and export answers) are
    /// returned; those of superseded jobs are dropped here.
    pub fn poll(&mut self) -> Vec<RunnerEvent> {
        let current = self.current;
        let exports = std::mem::take(&mut self.exports);
        let mut answered = Vec::new();
        let events: Vec<RunnerEvent> = self
            .backend
            .drain()
            .into_iter()
            .filter(|e| {
                if exports.contains(&e.id()) {
                    answered.push(e.id());
                    true
                } else {
                    Some(e.id()) == current
                }
            })
            .collect();
        self.exports = exports
            .into_iter()
            .filter(|id| !answered.contains(id))
            .collect();
        if events.iter().any(|e| {
            Some(e.id()) == current
                && matches!(e, RunnerEvent::Done { .. } | RunnerEvent::Failed { .. })
        }) {
            self.current = None;
        }
        events
    }
}
