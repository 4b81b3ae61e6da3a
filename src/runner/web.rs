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
use sporadic_core::{CurvePointSearch, Progress};

use super::protocol::{
    EncodedShare, FromWorker, Request, ToWorker, decode, encode, event_of, share_head, transferable,
};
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
    dispatch: &mut Option<Dispatch>,
    worker: &Worker,
    running: &Cell<Option<u64>>,
    inbox: &RefCell<Vec<RunnerEvent>>,
) {
    let Some(next) = dispatch.as_mut().and_then(|d| d.next_chunk(id)) else {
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
        shares: Vec<EncodedShare>,
    },
}

/// A message of a shared job, for [`receive`].
enum PoolMessage {
    /// A chunk of a curve, a share without data (the worker that assembles keeps its own, or
    /// it failed) or a share's progress, read on the page.
    Read(FromWorker),
    /// A Monte-Carlo share as its sender encoded it, for the worker that assembles.
    Share { id: u64, bytes: Vec<u8> },
}

/// A worker's message as the page reads it.
enum Incoming {
    Pool(PoolMessage),
    /// Anything else, with its bytes (a `Done`'s log line hashes them).
    Other(FromWorker, Vec<u8>),
}

/// Messages above this size are read for their head only when they are Monte-Carlo shares
/// (the smaller ones are decoded, so that a share's error ends the job at once).
const FORWARDED_SHARE_BYTES: usize = 1 << 16;

/// Reads a worker's message. A Monte-Carlo share keeps the bytes its sender encoded, and a
/// large one from a helper (`helper`: the backend's worker keeps its own share, and its large
/// messages are answers) is not decoded on the page at all (Example 1 with 2000 paths: 17 MB,
/// which the page used to decode and encode again for the assembly).
fn read_message(bytes: Vec<u8>, helper: bool) -> Result<Incoming, String> {
    if helper
        && bytes.len() > FORWARDED_SHARE_BYTES
        && let Some(id) = share_head(&bytes)
    {
        return Ok(Incoming::Pool(PoolMessage::Share { id, bytes }));
    }
    Ok(match decode::<FromWorker>(&bytes)? {
        FromWorker::SimulationPart { id, share, .. } if matches!(*share, Ok(Some(_))) => {
            Incoming::Pool(PoolMessage::Share { id, bytes })
        }
        m @ (FromWorker::CurvePart { .. }
        | FromWorker::SimulationPart { .. }
        | FromWorker::PartProgress { .. }) => Incoming::Pool(PoolMessage::Read(m)),
        m => Incoming::Other(m, bytes),
    })
}

/// The worker that assembles a shared job's answer, as the message handlers see it.
struct Assembler {
    worker: Worker,
    ready: Rc<Cell<bool>>,
}

/// What the backend shares with every worker's message handler: the shares of a pool's job
/// are gathered, the next chunk of a curve handed out and the assembly posted from the
/// handler that receives the message, not at the page's next frame (which under load came
/// 90–330 ms after a Monte-Carlo's last share).
#[derive(Default)]
struct Pool {
    shared: Option<Shared>,
    /// The curve whose points are being handed out.
    dispatch: Option<Dispatch>,
    /// The assembly's request, from when every share has arrived until it is posted.
    assembly: Option<(u64, Vec<u8>)>,
    /// A share failed: the backend stops the pool at its next frame (a handler cannot).
    abandon: bool,
    /// The backend's worker (None while it is being replaced).
    assembler: Option<Assembler>,
}

impl Pool {
    /// Forgets the job being shared.
    fn clear(&mut self) {
        self.shared = None;
        self.dispatch = None;
        self.assembly = None;
        self.abandon = false;
    }
}

/// What a message handler needs to pass a pool's message on.
#[derive(Clone)]
struct PoolLink {
    pool: Rc<RefCell<Pool>>,
    inbox: Rc<RefCell<Vec<RunnerEvent>>>,
    /// The job the backend's own worker runs.
    running: Rc<Cell<Option<u64>>>,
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
    /// Messages for the worker waiting for `Ready` (its first chunk of a curve or its share of a
    /// Monte-Carlo; the assembly waits in `Pool::assembly`).
    pending_raw: Vec<(u64, Vec<u8>)>,
    /// The pool's helpers (started once the worker is first idle, or at the first shared job,
    /// and kept for the next).
    helpers: Vec<Helper>,
    /// The helpers were started ahead of a shared job once ([`Self::warm_pool`]).
    pool_warmed: bool,
    /// The shared job, with the message handlers.
    pool: Rc<RefCell<Pool>>,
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
            pool: Rc::new(RefCell::new(Pool::default())),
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
        self.pool.borrow_mut().assembler = Some(Assembler {
            worker: worker.clone(),
            ready: self.ready.clone(),
        });
        let (ready, inbox, ctx, running, me) = (
            self.ready.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            self.running.clone(),
            worker.clone(),
        );
        let link = self.pool_link();
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let event = match read_message(bytes, false) {
                Ok(Incoming::Pool(m)) => {
                    receive(m, &me, &running, &link);
                    None
                }
                Ok(Incoming::Other(FromWorker::Ready, _)) => {
                    log::info!("worker ready");
                    ready.set(true);
                    // An assembly that waited for this worker.
                    post_assembly(&mut link.pool.borrow_mut(), &running, &inbox);
                    None
                }
                Ok(Incoming::Other(FromWorker::Done { id, outcome }, bytes)) => {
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
                Ok(Incoming::Other(FromWorker::Error { id, message }, _)) => {
                    let id = id.or_else(|| running.take());
                    id.map(|id| RunnerEvent::Failed { id, message })
                }
                Ok(Incoming::Other(other, _)) => event_of(other),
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
            let assembly = {
                let mut pool = self.pool.borrow_mut();
                pool.assembler = None;
                pool.assembly.take().map(|(id, _)| id)
            };
            let waiting = self
                .pending
                .take()
                .map(|(id, _)| id)
                .into_iter()
                .chain(
                    std::mem::take(&mut self.pending_raw)
                        .into_iter()
                        .map(|(id, _)| id),
                )
                .chain(assembly);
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
        post_assembly(&mut self.pool.borrow_mut(), &self.running, &self.inbox);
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
    /// What a message handler passes a pool's messages on with.
    fn pool_link(&self) -> PoolLink {
        PoolLink {
            pool: self.pool.clone(),
            inbox: self.inbox.clone(),
            running: self.running.clone(),
        }
    }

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
        let (r, inbox, ctx, run, me) = (
            ready.clone(),
            self.inbox.clone(),
            self.ctx.clone(),
            running.clone(),
            worker.clone(),
        );
        let link = self.pool_link();
        let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |ev: MessageEvent| {
            let started = web_time::Instant::now();
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let size = bytes.len();
            let message = read_message(bytes, true);
            if size > 1 << 20 {
                log::info!(
                    "a pool worker's share: {size} bytes read in {:.0} ms",
                    started.elapsed().as_secs_f64() * 1e3
                );
            }
            match message {
                Ok(Incoming::Other(FromWorker::Ready, _)) => r.set(true),
                Ok(Incoming::Pool(m)) => receive(m, &me, &run, &link),
                Ok(Incoming::Other(FromWorker::Error { id, message }, _)) => {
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
            && self.pool.borrow().shared.is_none();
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
        self.pool.borrow_mut().clear();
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
            self.pool.borrow_mut().dispatch = Some(Dispatch {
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
                    .pool
                    .borrow_mut()
                    .dispatch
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
        self.pool.borrow_mut().shared = Some(Shared {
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
}

/// A share or its progress, from the worker or a helper (`sender`, whose running job is
/// `sender_running`), in the sender's message handler. A finished share ends the sender's
/// running job only when it is that job's: a late share of an abandoned job must not clear the
/// next job's. A chunk of a curve earns its sender the next one ([`dispatch_next`]), and the
/// last share makes the assembly's request, posted at once ([`post_assembly`]).
fn receive(m: PoolMessage, sender: &Worker, sender_running: &Cell<Option<u64>>, link: &PoolLink) {
    let (finished, curve_chunk) = match &m {
        PoolMessage::Read(FromWorker::CurvePart { id, .. }) => (Some(*id), Some(*id)),
        PoolMessage::Read(FromWorker::SimulationPart { id, .. })
        | PoolMessage::Share { id, .. } => (Some(*id), None),
        PoolMessage::Read(_) => (None, None),
    };
    if finished.is_some() && finished == sender_running.get() {
        sender_running.set(None);
    }
    let mut pool = link.pool.borrow_mut();
    if let Some(id) = curve_chunk {
        dispatch_next(id, &mut pool.dispatch, sender, sender_running, &link.inbox);
    }
    gather(&mut pool, m, &link.inbox);
    post_assembly(&mut pool, &link.running, &link.inbox);
}

/// Adds a message to the shared job's shares (or its progress to the job's); when every share
/// has arrived, the assembly's request is ready ([`Pool::assembly`]). A failed share ends the
/// job, and the backend stops the pool.
fn gather(pool: &mut Pool, m: PoolMessage, inbox: &RefCell<Vec<RunnerEvent>>) {
    let Pool {
        shared: Some(shared),
        dispatch,
        ..
    } = pool
    else {
        return;
    };
    let failed = match (m, &mut shared.pieces) {
        (PoolMessage::Read(FromWorker::PartProgress { id, part, progress }), pieces)
            if id == shared.id =>
        {
            if shared.fractions.len() <= part {
                shared.fractions.resize(part + 1, 0.0);
            }
            shared.fractions[part] = progress.fraction;
            let mean = match pieces {
                // Chunks of a curve weighed by their points ([`Dispatch`]).
                Pieces::Curve { job, .. } => {
                    let sizes = dispatch
                        .as_ref()
                        .map(|d| d.chunks.as_slice())
                        .unwrap_or(&[]);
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
            inbox.borrow_mut().push(RunnerEvent::Progress {
                id,
                progress: Progress::new(
                    mean,
                    format!("{} ({} workers)", progress.message, shared.parts),
                ),
            });
            None
        }
        (
            PoolMessage::Read(FromWorker::CurvePart { id, searches, .. }),
            Pieces::Curve { searches: all, .. },
        ) if id == shared.id => match searches {
            Ok(s) => {
                all.extend(s);
                shared.arrived += 1;
                None
            }
            Err(e) => Some(e),
        },
        // The worker that assembles kept its share.
        (
            PoolMessage::Read(FromWorker::SimulationPart { id, share, .. }),
            Pieces::Simulation { .. },
        ) if id == shared.id => match *share {
            Ok(_) => {
                shared.arrived += 1;
                None
            }
            Err(e) => Some(e),
        },
        (PoolMessage::Share { id, bytes }, Pieces::Simulation { shares, .. })
            if id == shared.id =>
        {
            shares.push(EncodedShare(bytes));
            shared.arrived += 1;
            None
        }
        _ => None,
    };
    if let Some(e) = failed {
        inbox.borrow_mut().push(RunnerEvent::Done {
            id: shared.id,
            outcome: Box::new(Err(e)),
        });
        pool.clear();
        pool.abandon = true;
        return;
    }
    let complete = match &shared.pieces {
        Pieces::Curve { job, searches } => Some(searches.len()) == curve_points(job),
        Pieces::Simulation { .. } => shared.arrived == shared.parts,
    };
    if !complete {
        return;
    }
    let Some(shared) = pool.shared.take() else {
        return;
    };
    pool.dispatch = None;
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
            pool.assembly = Some((id, bytes));
        }
        Err(e) => inbox.borrow_mut().push(RunnerEvent::Failed {
            id,
            message: format!("encoding the shares: {e}"),
        }),
    }
}

/// Posts the assembly's request to the backend's worker once it is ready (until then, the
/// next flush tries again).
fn post_assembly(pool: &mut Pool, running: &Cell<Option<u64>>, inbox: &RefCell<Vec<RunnerEvent>>) {
    let Some(assembler) = pool.assembler.as_ref().filter(|a| a.ready.get()) else {
        return;
    };
    let Some((id, bytes)) = pool.assembly.take() else {
        return;
    };
    running.set(Some(id));
    let (array, transfer) = transferable(&bytes);
    if let Err(e) = assembler
        .worker
        .post_message_with_transfer(&array, &transfer)
    {
        running.set(None);
        inbox.borrow_mut().push(RunnerEvent::Failed {
            id,
            message: format!("posting to the worker: {e:?}"),
        });
    }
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
        self.pool.borrow_mut().clear();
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
        self.pool.borrow_mut().assembler = None;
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
        // A worker of a shared job failed (it died, panicked or could not post, or its share
        // is an error): the job is over, so the others stop too instead of computing shares
        // nobody will read.
        let failed = {
            let pool = self.pool.borrow();
            pool.abandon
                || pool.shared.as_ref().is_some_and(|s| {
                    self.inbox
                        .borrow()
                        .iter()
                        .any(|e| matches!(e, RunnerEvent::Failed { id, .. } if *id == s.id))
                })
        };
        if failed {
            self.abandon_shared();
        }
        self.flush();
        self.flush_helpers();
        self.warm_pool();
        std::mem::take(&mut *self.inbox.borrow_mut())
    }
}
