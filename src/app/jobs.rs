//! Job control: what runs, what waits, and what finished. One job runs at a time; an action
//! asked for while one runs waits in a single queue slot (a newer one replaces it, and the
//! status line says so) instead of silently cancelling the running one. Live mode coalesces
//! the same way: while a live step runs, the next one waits.

use sporadic_core::Progress;
use sporadic_core::job::JobOutput;

use super::commands::Action;
use crate::runner::{Request, Runner, RunnerEvent};

/// A job the app asked for, with what it was asked on.
#[derive(Clone, Debug)]
pub struct Ticket {
    pub action: Action,
    /// The editor's revision of the scenario the job runs on.
    pub revision: u64,
    /// What it is, for people ("synthesis at λ = 2, γ = 0.1").
    pub label: String,
    /// A step of Run all (the pipeline goes on when it ends).
    pub from_pipeline: bool,
}

/// The running job.
pub struct Running {
    pub id: u64,
    pub ticket: Ticket,
    pub progress: f32,
    pub message: String,
    started: web_time::Instant,
}

/// A job that ended.
pub struct Finished {
    pub ticket: Ticket,
    /// The output, or the error in words.
    pub outcome: Result<JobOutput, String>,
    /// Wall time from submission to the answer, in seconds.
    pub seconds: f64,
}

/// What `start` did.
#[derive(Debug)]
pub enum Started {
    Now,
    /// It waits for the running job; `replaced` is the waiting job it displaced.
    Queued {
        notice: String,
        replaced: Option<Ticket>,
    },
}

pub struct Jobs {
    runner: Runner,
    running: Option<Running>,
    queued: Option<(Ticket, Request)>,
}

/// What happened in one poll.
#[derive(Default)]
pub struct Polled {
    pub finished: Vec<Finished>,
    /// Answers to export requests.
    pub exports: Vec<Result<String, String>>,
}

impl Jobs {
    pub fn new(runner: Runner) -> Self {
        Self {
            runner,
            running: None,
            queued: None,
        }
    }

    pub fn running(&self) -> Option<&Running> {
        self.running.as_ref()
    }

    pub fn queued(&self) -> Option<&Ticket> {
        self.queued.as_ref().map(|(t, _)| t)
    }

    pub fn is_busy(&self) -> bool {
        self.running.is_some()
    }

    /// The worker is up (in the browser: it has said it is ready).
    pub fn ready(&self) -> bool {
        self.runner.ready()
    }

    /// Runs a job now, or after the running one (in the one waiting slot, replacing what
    /// waited there).
    pub fn start(&mut self, ticket: Ticket, request: Request) -> Started {
        if let Some(running) = &self.running {
            let replaced = self.queued.take().map(|(t, _)| t);
            let notice = match &replaced {
                Some(old) => format!(
                    "{} will run after {} (instead of {})",
                    ticket.label, running.ticket.label, old.label
                ),
                None => format!("{} will run after {}", ticket.label, running.ticket.label),
            };
            self.queued = Some((ticket, request));
            return Started::Queued { notice, replaced };
        }
        let id = self.runner.submit(request);
        self.running = Some(Running {
            id,
            ticket,
            progress: 0.0,
            message: String::new(),
            started: web_time::Instant::now(),
        });
        Started::Now
    }

    /// Stops the running job and forgets the waiting one; returns what was stopped.
    pub fn cancel(&mut self) -> Option<String> {
        let queued = self.queued.take().map(|(t, _)| t.label);
        self.runner.cancel();
        match (self.running.take().map(|r| r.ticket.label), queued) {
            (Some(r), Some(q)) => Some(format!("{r} (and {q}, which was waiting)")),
            (r, q) => r.or(q),
        }
    }

    /// Drops the waiting job, if any (live mode dropping a stale step).
    pub fn drop_queued(&mut self) {
        self.queued = None;
    }

    /// Asks the worker for the last Monte-Carlo at full resolution.
    pub fn export(&mut self) {
        self.runner.export();
    }

    /// Events since the last call: progress is applied here, finished jobs returned; the
    /// waiting job starts when the running one ends.
    pub fn poll(&mut self) -> Polled {
        let mut out = Polled::default();
        for event in self.runner.poll() {
            match event {
                RunnerEvent::Progress { progress, .. } => self.progress(progress),
                RunnerEvent::Export { csv, .. } => out.exports.push(csv),
                RunnerEvent::Done { id, outcome } => {
                    if let Some((ticket, seconds)) = self.end(id) {
                        out.finished.push(Finished {
                            ticket,
                            outcome: (*outcome).map_err(|e| e.to_string()),
                            seconds,
                        });
                    }
                }
                RunnerEvent::Failed { id, message } => {
                    if let Some((ticket, seconds)) = self.end(id) {
                        out.finished.push(Finished {
                            ticket,
                            outcome: Err(message),
                            seconds,
                        });
                    }
                }
            }
        }
        if self.running.is_none()
            && let Some((ticket, request)) = self.queued.take()
        {
            self.start(ticket, request);
        }
        out
    }

    fn progress(&mut self, p: Progress) {
        if let Some(r) = self.running.as_mut() {
            r.progress = p.fraction as f32;
            r.message = p.message;
        }
    }

    fn end(&mut self, id: u64) -> Option<(Ticket, f64)> {
        match &self.running {
            Some(r) if r.id == id => self
                .running
                .take()
                .map(|r| (r.ticket, r.started.elapsed().as_secs_f64())),
            _ => None,
        }
    }
}
