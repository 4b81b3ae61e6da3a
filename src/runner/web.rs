//! The browser backend: a Web Worker (the `worker` binary, built by Trunk with a module
//! loader shim) that runs one job at a time. Messages are JSON strings. The worker says
//! `Ready` once its wasm is up, and nothing is sent before. Cancelling terminates the worker
//! and starts a fresh one, which is prompt whatever the job is doing; a worker that dies
//! (a trap in its wasm) turns the running job into a `Failed` event and is replaced.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use sporadic_core::job::Job;
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use web_sys::{ErrorEvent, MessageEvent, Worker, WorkerOptions, WorkerType};

use super::RunnerEvent;
use super::protocol::{FromWorker, ToWorker};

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
    pending: Option<(u64, Job)>,
    /// The job the worker is running.
    running: Rc<Cell<Option<u64>>>,
}

impl WebBackend {
    pub fn new(ctx: egui::Context) -> Self {
        let mut b = Self {
            ctx,
            live: None,
            ready: Rc::new(Cell::new(false)),
            dead: Rc::new(Cell::new(false)),
            inbox: Rc::new(RefCell::new(Vec::new())),
            pending: None,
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
            let Some(text) = ev.data().as_string() else {
                return;
            };
            let event = match serde_json::from_str::<FromWorker>(&text) {
                Ok(FromWorker::Ready) => {
                    log::info!("worker ready");
                    ready.set(true);
                    None
                }
                Ok(FromWorker::Progress { id, progress }) => {
                    Some(RunnerEvent::Progress { id, progress })
                }
                Ok(FromWorker::Done { id, outcome }) => {
                    running.set(None);
                    Some(RunnerEvent::Done { id, outcome })
                }
                Ok(FromWorker::Error { id, message }) => Some(RunnerEvent::Failed {
                    id: id.unwrap_or(0),
                    message,
                }),
                Err(e) => Some(RunnerEvent::Failed {
                    id: running.get().unwrap_or(0),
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
            self.live = None;
            self.spawn();
        }
        if !self.ready.get() {
            return;
        }
        let (Some(live), Some((id, job))) = (&self.live, self.pending.take()) else {
            return;
        };
        match serde_json::to_string(&ToWorker::Run {
            id,
            job: Box::new(job),
        }) {
            Ok(text) => {
                self.running.set(Some(id));
                if let Err(e) = live.worker.post_message(&JsValue::from_str(&text)) {
                    self.inbox.borrow_mut().push(RunnerEvent::Failed {
                        id,
                        message: format!("posting to the worker: {e:?}"),
                    });
                }
            }
            Err(e) => self.inbox.borrow_mut().push(RunnerEvent::Failed {
                id,
                message: format!("serializing the job: {e}"),
            }),
        }
    }

    pub fn submit(&mut self, id: u64, job: Job) {
        self.pending = Some((id, job));
        self.flush();
    }

    pub fn cancel(&mut self) {
        if let Some(live) = self.live.take() {
            live.worker.terminate();
        }
        self.running.set(None);
        self.pending = None;
        self.spawn();
    }

    pub fn ready(&self) -> bool {
        self.ready.get()
    }

    pub fn drain(&mut self) -> Vec<RunnerEvent> {
        self.flush();
        std::mem::take(&mut *self.inbox.borrow_mut())
    }
}
