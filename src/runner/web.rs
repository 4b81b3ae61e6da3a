//! The browser backend: a Web Worker (the `worker` binary, built by Trunk with a module
//! loader shim) that runs one job at a time. Messages are CBOR bytes (`protocol.rs`). The
//! worker says `Ready` once its wasm is up, and nothing is sent before. Cancelling terminates
//! the worker and starts a fresh one, which is prompt whatever the job is doing. A worker that
//! dies (a trap in its wasm, or a loader that fails before `Ready`) turns the running or
//! pending job into a `Failed` event and is replaced at the next job, not in a loop.
//!
//! A λ(γ) curve and a Monte-Carlo use every core: a curve's grid points are handed out in
//! chunks as workers finish theirs ([`Dispatch`]), a Monte-Carlo's batches of paths in
//! contiguous ranges, between the worker and a pool of helper workers (as many as
//! `navigator.hardwareConcurrency`, at most [`MAX_POOL`]; `?workers=N` in the page's URL
//! sets it), each computing its share exactly as
//! one worker would; the worker then assembles the answer from every share (the curve from
//! every point's search, the Monte-Carlo's statistics from every batch, summed in batch
//! order), so the answer is the same, byte for byte, whatever the pool's size. Cancelling
//! stops them all. The helpers start when the worker is first idle (after the job a visit
//! starts with), so the first curve does not wait for their wasm to load.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use web_sys::{ErrorEvent, MessageEvent, Worker, WorkerOptions, WorkerType};

use sporadic_core::job::Job;
use sporadic_core::{CurvePointSearch, Progress, SimulationShare};

use super::protocol::{FromWorker, Request, ToWorker, decode, encode, event_of, transferable};
use super::{Backend, RunnerEvent};

/// The script Trunk generates next to the worker's wasm.
const WORKER_LOADER: &str = "./worker_loader.js";

/// Workers that share a curve at most (each holds the solver's wasm, ~1 MB, and its memory).
const MAX_POOL: usize = 4;

/// How many workers share a curve: `?workers=N` in the URL, else the browser's cores.
fn pool_size() -> usize {
    let Some(window) = web_sys::window() else {
        return 1;
    };
    let asked = window.location().search().ok().and_then(|q| {
        q.trim_start_matches('?')
            .split('&')
            .find_map(|kv| kv.strip_prefix("workers="))
            .and_then(|v| v.parse::<usize>().ok())
    });
    let cores = window.navigator().hardware_concurrency() as usize;
    asked.unwrap_or(cores).clamp(1, MAX_POOL)
}

/// A helper worker of the pool: it only ever runs shares of curves and Monte-Carlos.
struct Helper {
    live: Option<Live>,
    ready: Rc<Cell<bool>>,
    dead: Rc<Cell<bool>>,
    /// The share waiting for `Ready`.
    pending: Option<Vec<u8>>,
    /// The job whose share it runs (for an error event without an id).
    running: Rc<Cell<Option<u64>>>,
}

/// A job being computed by the pool.
struct Shared {
    id: u64,
    parts: usize,
    arrived: usize,
    fractions: Vec<f64>,
    pieces: Pieces,
}

/// The grid points of a shared curve not yet handed to a worker. A worker that sends back its
/// chunk gets the next one at once, from its message handler (not at the next frame of the
/// page, which under load came 50–130 ms later): points cost very different numbers of
/// solves (`two-output`'s 25-point curve: 19–31), so a fixed split left one worker idle while
/// the other finished. Chunks shrink as the curve nears its end (⌈left / (2 × workers)⌉
/// points: 7, 5, 4, 3, 2, 1, 1, 1, 1 for 25 points on 2 workers), so few messages are spent
/// early and the last ones balance the load. Which
/// worker computes which point does not change the answer: every point's search is
/// independent of the others, and the assembly orders them by index.
struct Dispatch {
    id: u64,
    job: Box<Job>,
    points: usize,
    workers: usize,
    next: usize,
    /// The size of each chunk handed out, by chunk number (the `part` of its messages).
    chunks: Vec<usize>,
}

impl Dispatch {
    /// The next chunk of job `id` as a worker message, or None when every point is out (or
    /// `id` is not the job being dispatched).
    fn next_chunk(&mut self, id: u64) -> Option<Result<Vec<u8>, String>> {
        if id != self.id || self.next >= self.points {
            return None;
        }
        let left = self.points - self.next;
        let size = left.div_ceil(2 * self.workers).max(1);
        let indices: Vec<usize> = (self.next..self.next + size).collect();
        self.next += size;
        let part = self.chunks.len();
        self.chunks.push(size);
        Some(
            encode(&ToWorker::CurvePart {
                id,
                part,
                job: self.job.clone(),
                indices,
            })
            .map_err(|e| format!("encoding the request: {e}")),
        )
    }
}

/// The number of grid points of a curve job.
fn curve_points(job: &Job) -> Option<usize> {
    match job {
        Job::Curve { points, .. } => Some(*points),
        _ => None,
    }
}

/// Hands `worker`, which just sent back a chunk of curve job `id`, the next one.
fn dispatch_next(
    id: u64,
    dispatch: &RefCell<Option<Dispatch>>,
    worker: &Worker,
    running: &Cell<Option<u64>>,
    inbox: &RefCell<Vec<RunnerEvent>>,
) {
    let Some(next) = dispatch
        .borrow_mut()
        .as_mut()
        .and_then(|d| d.next_chunk(id))
    else {
        return;
    };
    let posted = next.and_then(|bytes| {
        let (array, transfer) = transferable(&bytes);
        worker
            .post_message_with_transfer(&array, &transfer)
            .map_err(|e| format!("posting to a pool worker: {e:?}"))
    });
    match posted {
        Ok(()) => running.set(Some(id)),
        Err(message) => inbox.borrow_mut().push(RunnerEvent::Failed { id, message }),
    }
}

/// The shares that have arrived, by kind of job.
enum Pieces {
    Curve {
        job: Box<Job>,
        searches: Vec<CurvePointSearch>,
    },
    Simulation {
        request: Box<Request>,
        shares: Vec<SimulationShare>,
    },
}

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
    /// Messages for the worker waiting for `Ready` (a share of a curve, its assembly).
    pending_raw: Vec<(u64, Vec<u8>)>,
    /// The pool's helpers (started once the worker is first idle, or at the first shared job,
    /// and kept for the next).
    helpers: Vec<Helper>,
    /// The helpers were started ahead of a shared job once ([`Self::warm_pool`]).
    pool_warmed: bool,
    /// Shares and their progress, from the worker and the helpers.
    pool_inbox: Rc<RefCell<Vec<FromWorker>>>,
    shared: Option<Shared>,
    /// The curve whose points are being handed out (shared with the message handlers).
    dispatch: Rc<RefCell<Option<Dispatch>>>,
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
            pending_raw: Vec::new(),
            helpers: Vec::new(),
            pool_warmed: false,
            pool_inbox: Rc::new(RefCell::new(Vec::new())),
            shared: None,
            dispatch: Rc::new(RefCell::new(None)),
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
        let (ready, inbox, ctx, running, pool_inbox, dispatch, me) = (
            self.ready.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            self.running.clone(),
            self.pool_inbox.clone(),
            self.dispatch.clone(),
            worker.clone(),
        );
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let event = match decode::<FromWorker>(&bytes) {
                Ok(
                    m @ (FromWorker::CurvePart { .. }
                    | FromWorker::SimulationPart { .. }
                    | FromWorker::PartProgress { .. }),
                ) => {
                    if let Some(id) = to_pool(m, &running, &pool_inbox) {
                        dispatch_next(id, &dispatch, &me, &running, &inbox);
                    }
                    None
                }
                Ok(FromWorker::Ready) => {
                    log::info!("worker ready");
                    ready.set(true);
                    None
                }
                Ok(FromWorker::Done { id, outcome }) => {
                    running.set(None);
                    // What a job's answer costs to ship (the live-mode budget is 200 kB), and
                    // a hash of the answer alone: the message also carries the job's id, which
                    // depends on how many jobs the page ran before, not on the answer.
                    let hash = fnv(super::protocol::answer_bytes(&bytes));
                    log::info!(
                        "worker answer for job {id}: {} bytes, fnv {hash:016x}",
                        bytes.len(),
                    );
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
            let waiting = self.pending.take().map(|(id, _)| id).into_iter().chain(
                std::mem::take(&mut self.pending_raw)
                    .into_iter()
                    .map(|(id, _)| id),
            );
            for id in waiting {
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
        for (id, bytes) in std::mem::take(&mut self.pending_raw) {
            self.running.set(Some(id));
            let (array, transfer) = transferable(&bytes);
            if let Err(e) = live.worker.post_message_with_transfer(&array, &transfer) {
                self.running.set(None);
                self.inbox.borrow_mut().push(RunnerEvent::Failed {
                    id,
                    message: format!("posting to the worker: {e:?}"),
                });
            }
        }
        for (id, is_run, message) in messages {
            let failure = match encode(&message) {
                Ok(bytes) => {
                    if is_run {
                        self.running.set(Some(id));
                    }
                    let (array, transfer) = transferable(&bytes);
                    live.worker
                        .post_message_with_transfer(&array, &transfer)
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

impl WebBackend {
    fn spawn_helper(&self) -> Helper {
        let ready = Rc::new(Cell::new(false));
        let dead = Rc::new(Cell::new(false));
        let running: Rc<Cell<Option<u64>>> = Rc::new(Cell::new(None));
        let options = WorkerOptions::new();
        options.set_type(WorkerType::Module);
        let worker = match Worker::new_with_options(WORKER_LOADER, &options) {
            Ok(w) => w,
            Err(e) => {
                log::error!("could not start a pool worker: {e:?}");
                dead.set(true);
                return Helper {
                    live: None,
                    ready,
                    dead,
                    pending: None,
                    running,
                };
            }
        };
        let (r, pool_inbox, inbox, ctx, run, dispatch, me) = (
            ready.clone(),
            self.pool_inbox.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            running.clone(),
            self.dispatch.clone(),
            worker.clone(),
        );
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
            let started = web_time::Instant::now();
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let message = decode::<FromWorker>(&bytes);
            if bytes.len() > 1 << 20 {
                log::info!(
                    "a pool worker's share: {} bytes read in {:.0} ms",
                    bytes.len(),
                    started.elapsed().as_secs_f64() * 1e3
                );
            }
            match message {
                Ok(FromWorker::Ready) => r.set(true),
                Ok(
                    m @ (FromWorker::CurvePart { .. }
                    | FromWorker::SimulationPart { .. }
                    | FromWorker::PartProgress { .. }),
                ) => {
                    if let Some(id) = to_pool(m, &run, &pool_inbox) {
                        dispatch_next(id, &dispatch, &me, &run, &inbox);
                    }
                }
                Ok(FromWorker::Error { id, message }) => {
                    if let Some(id) = id.or_else(|| run.take()) {
                        inbox.borrow_mut().push(RunnerEvent::Failed { id, message });
                    }
                }
                Ok(_) => {}
                Err(e) => {
                    if let Some(id) = run.take() {
                        inbox.borrow_mut().push(RunnerEvent::Failed {
                            id,
                            message: format!("unreadable pool worker message: {e}"),
                        });
                    }
                }
            }
            ctx.request_repaint();
        });
        let (d, inbox, ctx, run) = (
            dead.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            running.clone(),
        );
        let on_error = Closure::<dyn FnMut(ErrorEvent)>::new(move |ev: ErrorEvent| {
            let message = format!("a pool worker stopped: {}", ev.message());
            log::error!("{message}");
            d.set(true);
            if let Some(id) = run.take() {
                inbox.borrow_mut().push(RunnerEvent::Failed { id, message });
            }
            ctx.request_repaint();
        });
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
        Helper {
            live: Some(Live {
                worker,
                _on_message: on_message,
                _on_error: on_error,
            }),
            ready,
            dead,
            pending: None,
            running,
        }
    }

    /// Starts the pool's helpers the first time the worker is ready and idle (after the
    /// job a visit starts with), so that the first curve or Monte-Carlo does not wait for
    /// their wasm to load: that wait made Example 1's curve slower on the pool than on one
    /// worker. Once only: after a cancel, the next shared job starts them, as before.
    fn warm_pool(&mut self) {
        let idle = self.ready.get()
            && self.running.get().is_none()
            && self.pending.is_none()
            && self.shared.is_none();
        if self.pool_warmed || !idle {
            return;
        }
        self.pool_warmed = true;
        while self.helpers.len() + 1 < pool_size() {
            let h = self.spawn_helper();
            self.helpers.push(h);
        }
    }

    fn stop_helpers(&mut self) {
        for h in self.helpers.drain(..) {
            if let Some(live) = h.live {
                live.worker.terminate();
            }
        }
        self.shared = None;
        *self.dispatch.borrow_mut() = None;
        self.pool_inbox.borrow_mut().clear();
    }

    /// Posts the shares waiting for their helper's `Ready`.
    fn flush_helpers(&mut self) {
        for h in &mut self.helpers {
            if !h.ready.get() {
                continue;
            }
            let (Some(live), Some(bytes)) = (&h.live, h.pending.take()) else {
                continue;
            };
            let (array, transfer) = transferable(&bytes);
            if let Err(e) = live.worker.post_message_with_transfer(&array, &transfer)
                && let Some(id) = h.running.take()
            {
                self.inbox.borrow_mut().push(RunnerEvent::Failed {
                    id,
                    message: format!("posting to a pool worker: {e:?}"),
                });
            }
        }
    }

    /// Shares a curve or a Monte-Carlo between the worker and the helpers; false when it
    /// runs as one job (another kind of job, or nothing to share).
    fn share(&mut self, id: u64, request: &Request) -> bool {
        let parts = match &request.job {
            Job::Curve { points, .. } => pool_size().min(*points),
            job @ Job::Simulate { .. } => {
                pool_size().min(sporadic_core::job::simulation_shares(job))
            }
            _ => 1,
        };
        if parts < 2 {
            return false;
        }
        while self.helpers.len() < parts - 1 {
            let h = self.spawn_helper();
            self.helpers.push(h);
        }
        for k in 0..parts - 1 {
            if self.helpers[k].dead.get() || self.helpers[k].live.is_none() {
                if let Some(live) = self.helpers[k].live.take() {
                    live.worker.terminate();
                }
                self.helpers[k] = self.spawn_helper();
            }
        }
        // A helper the browser would not start: the job runs on the worker alone.
        if self.helpers[..parts - 1].iter().any(|h| h.live.is_none()) {
            log::warn!("job {id}: a pool worker could not start; it runs on one worker");
            return false;
        }
        let job = Box::new(request.job.clone());
        if let Job::Curve { points, .. } = &request.job {
            *self.dispatch.borrow_mut() = Some(Dispatch {
                id,
                job: job.clone(),
                points: *points,
                workers: parts,
                next: 0,
                chunks: Vec::new(),
            });
        }
        for part in 0..parts {
            let encoded = match &request.job {
                // Every worker's first chunk; the rest as they finish ([`Dispatch`]).
                Job::Curve { .. } => self
                    .dispatch
                    .borrow_mut()
                    .as_mut()
                    .and_then(|d| d.next_chunk(id))
                    .unwrap_or_else(|| Err("a curve with no points to share".into())),
                // Part 0 runs on the worker, which assembles: it keeps its share.
                _ => encode(&ToWorker::SimulationPart {
                    id,
                    part,
                    parts,
                    job: job.clone(),
                    keep: part == 0,
                })
                .map_err(|e| format!("encoding the request: {e}")),
            };
            let bytes = match encoded {
                Ok(b) => b,
                Err(message) => {
                    self.inbox
                        .borrow_mut()
                        .push(RunnerEvent::Failed { id, message });
                    return true;
                }
            };
            if part == 0 {
                self.pending_raw.push((id, bytes));
            } else {
                let h = &mut self.helpers[part - 1];
                h.running.set(Some(id));
                h.pending = Some(bytes);
            }
        }
        let pieces = match &request.job {
            Job::Curve { points, .. } => {
                log::info!("curve job {id}: {parts} workers share its {points} points");
                Pieces::Curve {
                    job,
                    searches: Vec::new(),
                }
            }
            _ => {
                log::info!("simulate job {id}: {parts} workers share its batches of paths");
                Pieces::Simulation {
                    request: Box::new(request.clone()),
                    shares: Vec::new(),
                }
            }
        };
        self.shared = Some(Shared {
            id,
            parts,
            arrived: 0,
            fractions: vec![0.0; parts],
            pieces,
        });
        true
    }

    /// Stops every worker of a shared job that failed (as a cancel does) and starts a fresh
    /// worker for the next job; the failure itself is already in the inbox.
    fn abandon_shared(&mut self) {
        Backend::cancel(self);
    }

    /// Gathers the shares; when all have arrived, the worker assembles the answer.
    fn gather(&mut self) {
        let messages = std::mem::take(&mut *self.pool_inbox.borrow_mut());
        for m in messages {
            let Some(shared) = self.shared.as_mut() else {
                continue;
            };
            let failed = match (m, &mut shared.pieces) {
                (FromWorker::PartProgress { id, part, progress }, pieces) if id == shared.id => {
                    if shared.fractions.len() <= part {
                        shared.fractions.resize(part + 1, 0.0);
                    }
                    shared.fractions[part] = progress.fraction;
                    let mean = match pieces {
                        // Chunks of a curve weighed by their points ([`Dispatch`]).
                        Pieces::Curve { job, .. } => {
                            let sizes = self
                                .dispatch
                                .borrow()
                                .as_ref()
                                .map(|d| d.chunks.clone())
                                .unwrap_or_default();
                            let points = curve_points(job).unwrap_or(1).max(1);
                            let done: f64 = sizes
                                .iter()
                                .zip(&shared.fractions)
                                .map(|(n, f)| *n as f64 * f)
                                .sum();
                            done / points as f64
                        }
                        Pieces::Simulation { .. } => {
                            shared.fractions.iter().sum::<f64>() / shared.parts as f64
                        }
                    };
                    self.inbox.borrow_mut().push(RunnerEvent::Progress {
                        id,
                        progress: Progress::new(
                            mean,
                            format!("{} ({} workers)", progress.message, shared.parts),
                        ),
                    });
                    None
                }
                (
                    FromWorker::CurvePart { id, searches, .. },
                    Pieces::Curve { searches: all, .. },
                ) if id == shared.id => match searches {
                    Ok(s) => {
                        all.extend(s);
                        shared.arrived += 1;
                        None
                    }
                    Err(e) => Some(e),
                },
                (
                    FromWorker::SimulationPart { id, share, .. },
                    Pieces::Simulation { shares, .. },
                ) if id == shared.id => match *share {
                    Ok(s) => {
                        shares.extend(s);
                        shared.arrived += 1;
                        None
                    }
                    Err(e) => Some(e),
                },
                _ => None,
            };
            if let Some(e) = failed {
                self.inbox.borrow_mut().push(RunnerEvent::Done {
                    id: shared.id,
                    outcome: Box::new(Err(e)),
                });
                self.abandon_shared();
            }
        }
        let complete = self.shared.as_ref().is_some_and(|s| match &s.pieces {
            Pieces::Curve { job, searches } => Some(searches.len()) == curve_points(job),
            Pieces::Simulation { .. } => s.arrived == s.parts,
        });
        if complete && let Some(shared) = self.shared.take() {
            *self.dispatch.borrow_mut() = None;
            let id = shared.id;
            let started = web_time::Instant::now();
            let message = match shared.pieces {
                Pieces::Curve { job, searches } => ToWorker::CurveAssemble { id, job, searches },
                Pieces::Simulation { request, shares } => ToWorker::SimulationAssemble {
                    id,
                    request,
                    shares,
                },
            };
            match encode(&message) {
                Ok(bytes) => {
                    log::info!(
                        "job {id}: every share arrived; the assembly's request ({} bytes) encoded in {:.0} ms",
                        bytes.len(),
                        started.elapsed().as_secs_f64() * 1e3
                    );
                    self.pending_raw.push((id, bytes))
                }
                Err(e) => self.inbox.borrow_mut().push(RunnerEvent::Failed {
                    id,
                    message: format!("encoding the shares: {e}"),
                }),
            }
        }
    }
}

/// A share or its progress, from the worker or a helper, for [`WebBackend::gather`]. A
/// finished share ends the sender's running job only when it is that job's: a late share of
/// an abandoned job must not clear the next job's. Returns the job's id when `m` is a chunk of
/// a curve coming back, which earns its sender the next chunk ([`dispatch_next`]).
fn to_pool(
    m: FromWorker,
    running: &Cell<Option<u64>>,
    pool_inbox: &RefCell<Vec<FromWorker>>,
) -> Option<u64> {
    let (finished, curve_chunk) = match &m {
        FromWorker::CurvePart { id, .. } => (Some(*id), Some(*id)),
        FromWorker::SimulationPart { id, .. } => (Some(*id), None),
        _ => (None, None),
    };
    if finished.is_some() && finished == running.get() {
        running.set(None);
    }
    pool_inbox.borrow_mut().push(m);
    curve_chunk
}

/// FNV-1a of an answer's bytes: the log line that lets a test compare answers across pools.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Backend for WebBackend {
    fn submit(&mut self, id: u64, request: Request) {
        if self.live.is_none() || self.dead.get() {
            if let Some(live) = self.live.take() {
                live.worker.terminate();
            }
            self.spawn();
        }
        self.shared = None;
        *self.dispatch.borrow_mut() = None;
        if !self.share(id, &request) {
            self.pending = Some((id, request));
        }
        self.flush();
        self.flush_helpers();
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
        self.pending_raw.clear();
        // The helpers are stopped too (a share in progress cannot be interrupted otherwise);
        // the next curve starts new ones.
        self.stop_helpers();
        self.spawn();
    }

    fn ready(&self) -> bool {
        self.ready.get()
    }

    fn drain(&mut self) -> Vec<RunnerEvent> {
        self.gather();
        // A worker of a shared job failed (it died, panicked or could not post): the job is
        // over, so the others stop too instead of computing shares nobody will read.
        let failed = self.shared.as_ref().is_some_and(|s| {
            self.inbox
                .borrow()
                .iter()
                .any(|e| matches!(e, RunnerEvent::Failed { id, .. } if *id == s.id))
        });
        if failed {
            self.abandon_shared();
        }
        self.flush();
        self.flush_helpers();
        self.warm_pool();
        std::mem::take(&mut *self.inbox.borrow_mut())
    }
}
