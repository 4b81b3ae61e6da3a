//! The native backend: one worker thread, jobs over a channel, a cancel token per job.

use std::sync::mpsc::{Receiver, Sender, channel};

use sporadic_core::CancelToken;
use sporadic_core::job::Job;

use super::RunnerEvent;
use super::protocol::{FromWorker, serve};

pub struct NativeBackend {
    ctx: egui::Context,
    jobs: Sender<(u64, Job, CancelToken)>,
    events: Receiver<RunnerEvent>,
    cancel: CancelToken,
    /// Events raised here rather than by the thread (it could not take the job).
    local: Vec<RunnerEvent>,
}

impl NativeBackend {
    pub fn new(ctx: egui::Context) -> Self {
        let (jobs, events) = Self::spawn(ctx.clone());
        Self {
            ctx,
            jobs,
            events,
            cancel: CancelToken::new(),
            local: Vec::new(),
        }
    }

    fn spawn(ctx: egui::Context) -> (Sender<(u64, Job, CancelToken)>, Receiver<RunnerEvent>) {
        let (jobs, job_rx) = channel::<(u64, Job, CancelToken)>();
        let (event_tx, events) = channel();
        let spawned = std::thread::Builder::new()
            .name("sporadic-worker".into())
            .spawn(move || {
                for (id, job, cancel) in job_rx {
                    let mut send = |m: FromWorker| {
                        let event = match m {
                            FromWorker::Progress { id, progress } => {
                                RunnerEvent::Progress { id, progress }
                            }
                            FromWorker::Done { id, outcome } => RunnerEvent::Done { id, outcome },
                            FromWorker::Error { id, message } => RunnerEvent::Failed {
                                id: id.unwrap_or(0),
                                message,
                            },
                            FromWorker::Ready => return,
                        };
                        let _ = event_tx.send(event);
                        ctx.request_repaint();
                    };
                    serve(id, &job, &cancel, &mut send);
                }
            });
        if let Err(e) = spawned {
            log::error!("could not start the worker thread: {e}");
        }
        (jobs, events)
    }

    pub fn submit(&mut self, id: u64, job: Job) {
        self.cancel = CancelToken::new();
        if let Err(returned) = self.jobs.send((id, job, self.cancel.clone())) {
            // The thread is gone (it cannot panic past `serve`, but be safe): start another.
            let (jobs, events) = Self::spawn(self.ctx.clone());
            self.jobs = jobs;
            self.events = events;
            if self.jobs.send(returned.0).is_err() {
                self.local.push(RunnerEvent::Failed {
                    id,
                    message: "the worker thread could not be started".into(),
                });
            }
        }
    }

    pub fn cancel(&mut self) {
        self.cancel.cancel();
    }

    pub fn ready(&self) -> bool {
        true
    }

    pub fn drain(&mut self) -> Vec<RunnerEvent> {
        let mut out: Vec<RunnerEvent> = std::mem::take(&mut self.local);
        out.extend(self.events.try_iter());
        out
    }
}
