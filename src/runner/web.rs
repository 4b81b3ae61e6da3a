//! The browser backend: a Web Worker (the `worker` binary, built by Trunk with a module
//! loader shim) that runs one job at a time. Messages are CBOR bytes (`protocol.rs`). The
//! worker says `Ready` once its wasm is up, and nothing is sent before. Cancelling terminates
//! the worker and starts a fresh one, which is prompt whatever the job is doing. A worker that
//! dies (a trap in its wasm, or a loader that fails before `Ready`) turns the running or
//! pending job into a `Failed` event and is replaced at the next job, not in a loop.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use web_sys::{ErrorEvent, MessageEvent, Worker, WorkerOptions, WorkerType};

use super::protocol::{FromWorker, Request, ToWorker, decode, encode, event_of};
use super::{Backend, RunnerEvent};

/// The script Trunk generates next to the worker's wasm.
const WORKER_LOADER: &str = "./worker_loader.js";

struct Live {
    worker: Worker,
    _on_message: Closure<dyn FnMut(MessageEvent)>,
    _on_error: Closure<dyn FnMut(ErrorEvent)>,
}

pub struct WebBackend {
    ctx: egui::Context,
    live: Option<Live>,
    ready: Rc<Cell<bool>>,
    dead: Rc<Cell<bool>>,
    inbox: Rc<RefCell<Vec<RunnerEvent>>>,
    /// The job waiting for `Ready`.
    pending: Option<(u64, Request)>,
    /// Export requests waiting for `Ready`.
    exports: Vec<u64>,
    /// The job the worker is running.
    running: Rc<Cell<Option<u64>>>,
}

impl WebBackend {
    pub(super) fn new(ctx: egui::Context) -> Self {
        let mut b = Self {
            ctx,
            live: None,
            ready: Rc::new(Cell::new(false)),
            dead: Rc::new(Cell::new(false)),
            inbox: Rc::new(RefCell::new(Vec::new())),
            pending: None,
            exports: Vec::new(),
            running: Rc::new(Cell::new(None)),
        };
        b.spawn();
        b
    }

    fn spawn(&mut self) {
        self.ready = Rc::new(Cell::new(false));
        self.dead = Rc::new(Cell::new(false));
        let options = WorkerOptions::new();
        options.set_type(WorkerType::Module);
        let worker = match Worker::new_with_options(WORKER_LOADER, &options) {
            Ok(w) => w,
            Err(e) => {
                log::error!("could not start the web worker: {e:?}");
                self.dead.set(true);
                return;
            }
        };
        let (ready, inbox, ctx, running) = (
            self.ready.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            self.running.clone(),
        );
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let event = match decode::<FromWorker>(&bytes) {
                Ok(FromWorker::Ready) => {
                    log::info!("worker ready");
                    ready.set(true);
                    None
                }
                Ok(FromWorker::Done { id, outcome }) => {
                    running.set(None);
                    // What a job's answer costs to ship (the live-mode budget is 200 kB).
                    log::info!("worker answer for job {id}: {} bytes", bytes.len());
                    Some(RunnerEvent::Done { id, outcome })
                }
                // An error without an id concerns the job the worker is running.
                Ok(FromWorker::Error { id, message }) => {
                    let id = id.or_else(|| running.take());
                    id.map(|id| RunnerEvent::Failed { id, message })
                }
                Ok(other) => event_of(other),
                Err(e) => running.take().map(|id| RunnerEvent::Failed {
                    id,
                    message: format!("unreadable worker message: {e}"),
                }),
            };
            if let Some(event) = event {
                inbox.borrow_mut().push(event);
            }
            ctx.request_repaint();
        });
        let (inbox, ctx, running, dead) = (
            self.inbox.clone(),
            self.ctx.clone(),
            self.running.clone(),
            self.dead.clone(),
        );
        let on_error = Closure::<dyn FnMut(ErrorEvent)>::new(move |ev: ErrorEvent| {
            let message = format!("the worker stopped: {}", ev.message());
            log::error!("{message}");
            dead.set(true);
            if let Some(id) = running.take() {
                inbox.borrow_mut().push(RunnerEvent::Failed { id, message });
            }
            ctx.request_repaint();
        });
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
        self.live = Some(Live {
            worker,
            _on_message: on_message,
            _on_error: on_error,
        });
    }

    fn flush(&mut self) {
        if self.dead.get() {
            // Not respawned here: a loader that keeps failing would be restarted every frame.
            if let Some(live) = self.live.take() {
                live.worker.terminate();
            }
            if let Some((id, _)) = self.pending.take() {
                self.inbox.borrow_mut().push(RunnerEvent::Failed {
                    id,
                    message: "the web worker could not start (see the browser console)".into(),
                });
            }
            return;
        }
        if !self.ready.get() {
            return;
        }
        let Some(live) = &self.live else {
            return;
        };
        let mut messages: Vec<(u64, bool, ToWorker)> = Vec::new();
        if let Some((id, request)) = self.pending.take() {
            messages.push((
                id,
                true,
                ToWorker::Run {
                    id,
                    request: Box::new(request),
                },
            ));
        }
        for id in std::mem::take(&mut self.exports) {
            messages.push((id, false, ToWorker::ExportSimulation { id }));
        }
        for (id, is_run, message) in messages {
            let failure = match encode(&message) {
                Ok(bytes) => {
                    if is_run {
                        self.running.set(Some(id));
                    }
                    live.worker
                        .post_message(&js_sys::Uint8Array::from(bytes.as_slice()))
                        .err()
                        .map(|e| format!("posting to the worker: {e:?}"))
                }
                Err(e) => Some(format!("encoding the request: {e}")),
            };
            if let Some(message) = failure {
                if is_run {
                    self.running.set(None);
                }
                let event = if is_run {
                    RunnerEvent::Failed { id, message }
                } else {
                    RunnerEvent::Export {
                        id,
                        csv: Err(message),
                    }
                };
                self.inbox.borrow_mut().push(event);
            }
        }
    }
}

impl Backend for WebBackend {
    fn submit(&mut self, id: u64, request: Request) {
        if self.live.is_none() || self.dead.get() {
            if let Some(live) = self.live.take() {
                live.worker.terminate();
            }
            self.spawn();
        }
        self.pending = Some((id, request));
        self.flush();
    }

    fn export(&mut self, id: u64) {
        self.exports.push(id);
        self.flush();
    }

    fn cancel(&mut self) {
        if let Some(live) = self.live.take() {
            live.worker.terminate();
        }
        self.running.set(None);
        self.pending = None;
        self.spawn();
    }

    fn ready(&self) -> bool {
        self.ready.get()
    }

    fn drain(&mut self) -> Vec<RunnerEvent> {
        self.flush();
        std::mem::take(&mut *self.inbox.borrow_mut())
    }
}
