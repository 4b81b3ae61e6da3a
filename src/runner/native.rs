//! The native back end: one worker thread, requests over a channel, a cancel token per job.

use std::sync::mpsc::{Receiver, Sender, channel};

use sporadic_core::CancelToken;

use super::protocol::{FromWorker, Request, WorkerState, event_of};
use super::{Backend, RunnerEvent};

enum Message {
    Run(u64, Box<Request>, CancelToken),
    Export(u64),
}

pub struct NativeBackend {
    ctx: egui::Context,
    requests: Sender<Message>,
    events: Receiver<RunnerEvent>,
    cancel: CancelToken,
    /// Events raised here rather than by the thread (it could not take the request).
    local: Vec<RunnerEvent>,
}

impl NativeBackend {
    pub fn new(ctx: egui::Context) -> Self {
        let (requests, events) = Self::spawn(ctx.clone());
        Self {
            ctx,
            requests,
            events,
            cancel: CancelToken::new(),
            local: Vec::new(),
        }
    }

    fn spawn(ctx: egui::Context) -> (Sender<Message>, Receiver<RunnerEvent>) {
        let (requests, request_rx) = channel::<Message>();
        let (event_tx, events) = channel();
        let spawned = std::thread::Builder::new()
            .name("sporadic-worker".into())
            .spawn(move || {
                let mut state = WorkerState::default();
                let mut send = |m: FromWorker| {
                    if let Some(event) = event_of(m) {
                        let _ = event_tx.send(event);
                        ctx.request_repaint();
                    }
                };
                for message in request_rx {
                    match message {
                        Message::Run(id, request, cancel) => {
                            state.serve(id, &request, &cancel, &mut send)
                        }
                        Message::Export(id) => send(state.export(id)),
                    }
                }
            });
        if let Err(e) = spawned {
            log::error!("could not start the worker thread: {e}");
        }
        (requests, events)
    }

    /// Sends a message, starting a new thread if the old one is gone.
    fn send(&mut self, id: u64, message: Message) {
        if let Err(returned) = self.requests.send(message) {
            // The thread is gone (it cannot panic past `serve`, but be safe): start another.
            let (requests, events) = Self::spawn(self.ctx.clone());
            self.requests = requests;
            self.events = events;
            if self.requests.send(returned.0).is_err() {
                self.local.push(RunnerEvent::Failed {
                    id,
                    message: "the worker thread could not be started".into(),
                });
            }
        }
    }
}

impl Backend for NativeBackend {
    fn submit(&mut self, id: u64, request: Request) {
        self.cancel = CancelToken::new();
        let cancel = self.cancel.clone();
        self.send(id, Message::Run(id, Box::new(request), cancel));
    }

    fn export(&mut self, id: u64) {
        self.send(id, Message::Export(id));
    }

    fn cancel(&mut self) {
        self.cancel.cancel();
    }

    fn ready(&self) -> bool {
        true
    }

    fn drain(&mut self) -> Vec<RunnerEvent> {
        let mut out: Vec<RunnerEvent> = std::mem::take(&mut self.local);
        out.extend(self.events.try_iter());
        out
    }
}
