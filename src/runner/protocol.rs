//! Messages between the app and its worker, as serde types, encoded as CBOR bytes over
//! `postMessage` in the browser: compact, typed, and exact for every f64 (the core's answers
//! carry only finite numbers, `sporadic_core::finite`). The same `serve` runs every job, on
//! the native thread, in the Web Worker and inline in tests.
//!
//! A Monte-Carlo asked for with a display resolution is sent thinned to that many grid points
//! (what the plots can draw); the worker keeps the full answer for an export.

use serde::{Deserialize, Serialize};
use sporadic_core::job::{Job, JobOutput, Outcome, SimulationPlan};
use sporadic_core::{CoreError, CurvePointSearch, Progress, SimulationReport, SimulationShare};

use super::RunnerEvent;

/// A job and how much of its answer the app will draw.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Request {
    pub job: Job,
    /// Most grid points of a simulation's time series to send back (None: all).
    #[serde(default)]
    pub display: Option<usize>,
}

impl From<Job> for Request {
    fn from(job: Job) -> Self {
        Self { job, display: None }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ToWorker {
    Run {
        id: u64,
        request: Box<Request>,
    },
    /// The last Monte-Carlo at full resolution, as CSV.
    ExportSimulation {
        id: u64,
    },
    /// A pool worker's share of a curve job: the searches of some grid points.
    CurvePart {
        id: u64,
        part: usize,
        job: Box<Job>,
        indices: Vec<usize>,
    },
    /// The curve job's answer from every point's search (sent to one worker of the pool).
    CurveAssemble {
        id: u64,
        job: Box<Job>,
        searches: Vec<CurvePointSearch>,
    },
    /// A pool worker's share of a Monte-Carlo: batches `part` of `parts` of its paths. The
    /// worker that will assemble the answer keeps its own share (`keep`) instead of sending
    /// it, which spares the largest message a round trip through the page.
    SimulationPart {
        id: u64,
        part: usize,
        parts: usize,
        job: Box<Job>,
        #[serde(default)]
        keep: bool,
    },
    /// The Monte-Carlo's answer from every share (sent to one worker of the pool), shown as
    /// the request asks and kept whole for an export. The shares are the helpers' messages as
    /// they sent them, which the page forwards without decoding ([`EncodedShare`]).
    SimulationAssemble {
        id: u64,
        request: Box<Request>,
        shares: Vec<EncodedShare>,
    },
}

/// A helper's [`FromWorker::SimulationPart`] message, as it encoded it, inside a message to
/// the worker that assembles: one CBOR byte string. A share of Example 1's Monte-Carlo with
/// 2000 paths is ~17 MB; the page only reads its head ([`share_head`]) and passes the bytes
/// on, instead of decoding every array and encoding it again for the assembly.
#[derive(Clone, Debug, PartialEq)]
pub struct EncodedShare(pub Vec<u8>);

impl Serialize for EncodedShare {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&self.0)
    }
}

impl<'de> Deserialize<'de> for EncodedShare {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Bytes;
        impl serde::de::Visitor<'_> for Bytes {
            type Value = EncodedShare;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an encoded share as a byte string")
            }
            fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<EncodedShare, E> {
                Ok(EncodedShare(v.to_vec()))
            }
            fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<EncodedShare, E> {
                Ok(EncodedShare(v))
            }
        }
        d.deserialize_byte_buf(Bytes)
    }
}

/// The fields of a worker message that say what it is, read without decoding the rest (serde
/// ignores the other fields; ciborium still reads an ignored byte string into a buffer and
/// drops it, a copy of the share's bytes, but no array of numbers is built).
#[derive(Deserialize)]
struct MessageHead {
    #[serde(rename = "type")]
    kind: String,
    id: Option<u64>,
}

/// A [`FromWorker::SimulationPart`] as the worker that assembles reads it: decoding it as a
/// `FromWorker` would link every answer's decoder into the worker (+95 kB of its gzip), and
/// the error's, +25 kB (the page reports a failed share itself: it decodes small messages).
#[derive(Deserialize)]
struct SharePart {
    #[serde(rename = "type")]
    kind: String,
    id: u64,
    share: Box<Result<Option<SimulationShare>, serde::de::IgnoredAny>>,
}

/// The job of an encoded [`FromWorker::SimulationPart`], without decoding its share; None for
/// any other message.
pub fn share_head(bytes: &[u8]) -> Option<u64> {
    let head: MessageHead = decode(bytes).ok()?;
    if head.kind == "simulation_part" {
        head.id
    } else {
        None
    }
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
    /// The answer to an export: the CSV text, or why there is none.
    Export {
        id: u64,
        csv: Result<String, String>,
    },
    /// A share of a curve: its points' searches, or why there are none.
    CurvePart {
        id: u64,
        part: usize,
        searches: Result<Vec<CurvePointSearch>, CoreError>,
    },
    /// A share of a Monte-Carlo: its batches' raw output (None: kept by the worker for the
    /// assembly), or why there is none.
    SimulationPart {
        id: u64,
        part: usize,
        share: Box<Result<Option<SimulationShare>, CoreError>>,
    },
    /// The progress of a share of a curve or a Monte-Carlo.
    PartProgress {
        id: u64,
        part: usize,
        progress: Progress,
    },
    /// A message the worker could not read, or a job that could not finish.
    Error {
        id: Option<u64>,
        message: String,
    },
}

/// The worker's memory between requests: the last full-resolution Monte-Carlo.
#[derive(Default)]
pub struct WorkerState {
    last_simulation: Option<Box<SimulationReport>>,
    /// This worker's own share of a Monte-Carlo it will assemble (the job's id), and the plan
    /// that computed it, which the assembly uses again (building it again cost the browser's
    /// assembly a synthesis of the observer).
    kept_share: Option<(u64, SimulationShare, SimulationPlan)>,
}

impl WorkerState {
    /// Runs one request as the worker does, reporting through `send`; panics become errors.
    pub fn serve(
        &mut self,
        id: u64,
        request: &Request,
        cancel: &sporadic_core::CancelToken,
        send: &mut dyn FnMut(FromWorker),
    ) {
        // Another job: a share kept for an assembly that never came is dropped.
        self.kept_share = None;
        let outcome = {
            let mut progress = |p: Progress| send(FromWorker::Progress { id, progress: p });
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                sporadic_core::job::run(&request.job, cancel, &mut progress)
            }))
        };
        match outcome {
            Ok(outcome) => self.answer(id, request.display, outcome, send),
            Err(_) => send(panicked(id)),
        }
    }

    /// Sends a job's outcome as `Done`; a Monte-Carlo is kept whole for an export and sent
    /// thinned to `display` grid points.
    fn answer(
        &mut self,
        id: u64,
        display: Option<usize>,
        outcome: Outcome,
        send: &mut dyn FnMut(FromWorker),
    ) {
        let outcome = match outcome {
            Ok(JobOutput::Simulation(full)) => {
                let shown = match display {
                    Some(points) => Box::new(full.thinned(points)),
                    None => full.clone(),
                };
                self.last_simulation = Some(full);
                Ok(JobOutput::Simulation(shown))
            }
            other => other,
        };
        send(FromWorker::Done {
            id,
            outcome: Box::new(outcome),
        });
    }

    /// A share of a Monte-Carlo ([`ToWorker::SimulationPart`]); with `keep`, the share stays
    /// here for [`Self::serve_simulation_assemble`] and the answer says so.
    #[allow(clippy::too_many_arguments)]
    pub fn serve_simulation_part(
        &mut self,
        id: u64,
        part: usize,
        parts: usize,
        job: &Job,
        keep: bool,
        cancel: &sporadic_core::CancelToken,
        send: &mut dyn FnMut(FromWorker),
    ) {
        self.kept_share = None;
        let outcome = {
            let mut progress = |p: Progress| {
                send(FromWorker::PartProgress {
                    id,
                    part,
                    progress: p,
                })
            };
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let plan = SimulationPlan::new(job, &mut progress)?;
                let share = plan.share(part, parts, cancel, &mut progress)?;
                Ok((share, plan))
            }))
        };
        match outcome {
            Ok(Ok((share, plan))) if keep => {
                self.kept_share = Some((id, share, plan));
                send(FromWorker::SimulationPart {
                    id,
                    part,
                    share: Box::new(Ok(None)),
                })
            }
            Ok(share) => send(FromWorker::SimulationPart {
                id,
                part,
                share: Box::new(share.map(|(s, _)| Some(s))),
            }),
            Err(_) => send(panicked(id)),
        }
    }

    /// The Monte-Carlo from every share ([`ToWorker::SimulationAssemble`]), answered as `Done`:
    /// the helpers' shares, decoded here, and this worker's own.
    pub fn serve_simulation_assemble(
        &mut self,
        id: u64,
        request: &Request,
        encoded: Vec<EncodedShare>,
        cancel: &sporadic_core::CancelToken,
        send: &mut dyn FnMut(FromWorker),
    ) {
        let (kept, plan) = match self.kept_share.take() {
            Some((kept_id, share, plan)) if kept_id == id => {
                (Some(share), plan.is_for(&request.job).then_some(plan))
            }
            _ => (None, None),
        };
        // Each forwarded share is dropped once decoded: a pool of 4 on 2000 paths ships ~50 MB.
        let shares = encoded
            .into_iter()
            .filter_map(|EncodedShare(bytes)| match decode::<SharePart>(&bytes) {
                Ok(m) if m.kind == "simulation_part" && m.id == id => (*m.share)
                    .map_err(|_| CoreError::Internal(format!("a share of job {id} failed")))
                    .transpose(),
                Ok(_) => Some(Err(CoreError::Internal(format!(
                    "a share forwarded for job {id} is not one of its shares"
                )))),
                Err(e) => Some(Err(CoreError::Internal(format!(
                    "a share of job {id} is unreadable: {e}"
                )))),
            })
            .chain(kept.map(Ok))
            .collect::<Result<Vec<SimulationShare>, CoreError>>();
        let shares = match shares {
            Ok(s) => s,
            Err(e) => {
                return send(FromWorker::Done {
                    id,
                    outcome: Box::new(Err(e)),
                });
            }
        };
        let outcome = {
            let mut progress = |p: Progress| send(FromWorker::Progress { id, progress: p });
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match plan {
                Some(plan) => plan.assemble(shares, cancel),
                None => sporadic_core::job::assemble_simulation(
                    &request.job,
                    shares,
                    cancel,
                    &mut progress,
                ),
            }))
        };
        match outcome {
            Ok(outcome) => self.answer(id, request.display, outcome, send),
            Err(_) => send(panicked(id)),
        }
    }

    /// A share of a curve ([`ToWorker::CurvePart`]); panics become errors like any job's.
    pub fn serve_curve_part(
        &mut self,
        id: u64,
        part: usize,
        job: &Job,
        indices: &[usize],
        cancel: &sporadic_core::CancelToken,
        send: &mut dyn FnMut(FromWorker),
    ) {
        let outcome = {
            let mut progress = |p: Progress| {
                send(FromWorker::PartProgress {
                    id,
                    part,
                    progress: p,
                })
            };
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                sporadic_core::job::curve_points(job, indices, cancel, &mut progress)
            }))
        };
        match outcome {
            Ok(searches) => send(FromWorker::CurvePart { id, part, searches }),
            Err(_) => send(panicked(id)),
        }
    }

    /// The curve from every share ([`ToWorker::CurveAssemble`]), answered as `Done`.
    pub fn serve_curve_assemble(
        &mut self,
        id: u64,
        job: &Job,
        searches: Vec<CurvePointSearch>,
        cancel: &sporadic_core::CancelToken,
        send: &mut dyn FnMut(FromWorker),
    ) {
        let outcome = {
            let mut progress = |p: Progress| send(FromWorker::Progress { id, progress: p });
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                sporadic_core::job::assemble_curve(job, searches, cancel, &mut progress)
            }))
        };
        match outcome {
            Ok(outcome) => send(FromWorker::Done {
                id,
                outcome: Box::new(outcome),
            }),
            Err(_) => send(panicked(id)),
        }
    }

    /// The answer to [`ToWorker::ExportSimulation`].
    pub fn export(&self, id: u64) -> FromWorker {
        FromWorker::Export {
            id,
            csv: self
                .last_simulation
                .as_ref()
                .map(|r| r.to_csv())
                .ok_or_else(|| "no Monte-Carlo has run yet".to_string()),
        }
    }
}

/// What a job that panicked answers (the worker lives on; the app shows it as a failure).
fn panicked(id: u64) -> FromWorker {
    FromWorker::Error {
        id: Some(id),
        message: "the computation panicked (a bug: please report it with the scenario)".into(),
    }
}

/// Runs one job as the worker does, without a memory (tests).
pub fn serve(
    id: u64,
    job: &Job,
    cancel: &sporadic_core::CancelToken,
    send: &mut dyn FnMut(FromWorker),
) {
    WorkerState::default().serve(id, &Request::from(job.clone()), cancel, send);
}

/// The event a worker message stands for (None for `Ready`).
pub fn event_of(message: FromWorker) -> Option<RunnerEvent> {
    Some(match message {
        FromWorker::Ready => return None,
        FromWorker::Progress { id, progress } => RunnerEvent::Progress { id, progress },
        FromWorker::Done { id, outcome } => RunnerEvent::Done { id, outcome },
        FromWorker::Export { id, csv } => RunnerEvent::Export { id, csv },
        FromWorker::Error { id, message } => RunnerEvent::Failed {
            id: id.unwrap_or(0),
            message,
        },
        // The pool's own messages: the web back end gathers them (`web.rs`).
        FromWorker::CurvePart { .. }
        | FromWorker::SimulationPart { .. }
        | FromWorker::PartProgress { .. } => return None,
    })
}

/// Encodes a message for `postMessage`.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    ciborium::into_writer(message, &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// The bytes of an encoded `Done` message from its `outcome` on, what the browser's log
/// hashes to compare answers: its CBOR starts `{"Done": {"id": <id>, "outcome": …}}`, so the
/// answer's encoding follows the first `"outcome"` key (the whole message when there is
/// none). Re-encoding the outcome to hash it would link every answer type's serializer into
/// the app (+12 kB).
pub fn answer_bytes(message: &[u8]) -> &[u8] {
    const KEY: &[u8] = b"\x67outcome";
    message
        .windows(KEY.len())
        .take(32)
        .position(|w| w == KEY)
        .map_or(message, |at| &message[at..])
}

/// A message's bytes in a fresh JS buffer, and the transfer list that hands that buffer to
/// `postMessage` (the receiver gets it without a structured-clone copy: a Monte-Carlo share
/// is ~17 MB, whose clone took ~20–30 ms of the sender's time).
#[cfg(target_arch = "wasm32")]
pub fn transferable(bytes: &[u8]) -> (js_sys::Uint8Array, js_sys::Array) {
    let array = js_sys::Uint8Array::from(bytes);
    let transfer = js_sys::Array::of1(&array.buffer());
    (array, transfer)
}

/// Decodes a message received from `postMessage`.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, String> {
    ciborium::from_reader(bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sporadic_core::CancelToken;
    use sporadic_core::scenario::Scenario;

    /// Every kind of outcome survives the worker's encoding.
    #[test]
    fn outcomes_round_trip_through_the_worker_encoding() {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        let jobs = [
            Job::Check {
                scenario: scenario.clone(),
            },
            // Infeasible: the solver has no objective to report.
            Job::Synthesize {
                scenario: scenario.clone(),
                sampling_rate: Some(1.0),
                decay_rate: Some(0.1),
            },
            Job::Simulate {
                scenario: scenario.clone(),
                overrides: sporadic_core::SimulationOverrides {
                    paths: Some(3),
                    horizon: Some(0.2),
                    ..Default::default()
                },
            },
            Job::Verify { scenario },
        ];
        for job in jobs {
            let mut sent = Vec::new();
            serve(7, &job, &CancelToken::new(), &mut |m| sent.push(m));
            for m in sent {
                let bytes = encode(&m).expect("encodes");
                let back: FromWorker = decode(&bytes).expect("decodes");
                assert_eq!(encode(&back).expect("encodes"), bytes);
            }
            let request = encode(&ToWorker::Run {
                id: 1,
                request: Box::new(Request::from(job)),
            })
            .expect("encodes");
            let _: ToWorker = decode(&request).expect("decodes");
        }
    }

    /// The answer's bytes of a `Done` message do not depend on its job id (the browser test
    /// compares their hash between jobs of one page), and are the outcome's own encoding.
    #[test]
    fn the_answer_bytes_of_a_done_message_are_the_same_for_any_job_id() {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        let mut sent = Vec::new();
        serve(3, &Job::Check { scenario }, &CancelToken::new(), &mut |m| {
            sent.push(m)
        });
        let Some(FromWorker::Done { outcome, .. }) = sent.pop() else {
            panic!("an answer")
        };
        let own = encode(&outcome).expect("encodes");
        let mut answers = Vec::new();
        for id in [3, 4, 23, 24, 300, 70_000, u64::MAX] {
            let message = encode(&FromWorker::Done {
                id,
                outcome: outcome.clone(),
            })
            .expect("encodes");
            let answer = answer_bytes(&message).to_vec();
            assert!(
                answer.len() < message.len(),
                "id {id}: the key was not found"
            );
            answers.push(answer);
        }
        assert!(answers.iter().all(|a| *a == answers[0]));
        // After the key comes the outcome's own encoding, the message's last bytes.
        assert!(answers[0].ends_with(&own));
        assert_eq!(answers[0].len(), own.len() + 8);
    }

    /// The encoded outcome of the `Done` among a worker's messages.
    fn done(sent: Vec<FromWorker>) -> Vec<u8> {
        sent.into_iter()
            .find_map(|m| match m {
                FromWorker::Done { outcome, .. } => encode(&outcome).ok(),
                _ => None,
            })
            .expect("an answer")
    }

    /// A curve shared between workers (any partition, through the worker encoding) is the
    /// same answer, byte for byte, as the curve run by one worker.
    #[test]
    fn a_curve_shared_by_a_pool_is_byte_identical_to_one_worker() {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        let job = Job::Curve {
            scenario,
            decay_from: 0.02,
            decay_to: 0.12,
            points: 7,
            threads: Some(1),
            optimized: false,
        };
        let mut one = Vec::new();
        serve(1, &job, &CancelToken::new(), &mut |m| one.push(m));
        let one = done(one);
        for pool in [2usize, 3, 7] {
            let mut searches = Vec::new();
            for part in 0..pool {
                let indices: Vec<usize> = (part..7).step_by(pool).collect();
                let mut sent = Vec::new();
                let mut state = WorkerState::default();
                state.serve_curve_part(1, part, &job, &indices, &CancelToken::new(), &mut |m| {
                    sent.push(encode(&m).expect("encodes"))
                });
                for bytes in sent {
                    if let FromWorker::CurvePart {
                        searches: Ok(s), ..
                    } = decode(&bytes).expect("decodes")
                    {
                        searches.extend(s);
                    }
                }
            }
            // Shares arrive in any order.
            searches.reverse();
            let mut sent = Vec::new();
            WorkerState::default().serve_curve_assemble(
                1,
                &job,
                searches,
                &CancelToken::new(),
                &mut |m| sent.push(m),
            );
            assert_eq!(done(sent), one, "a pool of {pool}");
        }
    }

    /// Example 1's Monte-Carlo with `paths` paths to `horizon`, on one thread.
    fn example1_simulation(paths: usize, horizon: f64) -> Job {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        Job::Simulate {
            scenario,
            overrides: sporadic_core::SimulationOverrides {
                paths: Some(paths),
                horizon: Some(horizon),
                threads: Some(1),
                ..Default::default()
            },
        }
    }

    /// A Monte-Carlo shared between workers (any pool, through the worker encoding, shares in
    /// any order) is the same answer, byte for byte, as one worker's, and the assembling
    /// worker keeps the full run for the export.
    #[test]
    fn a_monte_carlo_shared_by_a_pool_is_byte_identical_to_one_worker() {
        let job = example1_simulation(90, 4.0);
        let request = Request {
            job: job.clone(),
            display: Some(50),
        };
        let mut one_worker = WorkerState::default();
        let mut one = Vec::new();
        one_worker.serve(1, &request, &CancelToken::new(), &mut |m| one.push(m));
        let one = done(one);
        for pool in [2usize, 3, 4] {
            // Part 0 runs on the worker that assembles, which keeps it.
            let mut state = WorkerState::default();
            let mut shares = Vec::new();
            let mut kept = 0;
            for part in 0..pool {
                let mut sent = Vec::new();
                let mut helper = WorkerState::default();
                let worker = if part == 0 { &mut state } else { &mut helper };
                worker.serve_simulation_part(
                    1,
                    part,
                    pool,
                    &job,
                    part == 0,
                    &CancelToken::new(),
                    &mut |m| sent.push(encode(&m).expect("encodes")),
                );
                // What the page does: a share's head says its job, and its bytes are
                // forwarded as they came.
                for bytes in sent {
                    if let FromWorker::SimulationPart { share, .. } =
                        decode(&bytes).expect("decodes")
                    {
                        assert_eq!(share_head(&bytes), Some(1));
                        match (*share).expect("a share") {
                            Some(_) => shares.push(EncodedShare(bytes)),
                            None => kept += 1,
                        }
                    } else {
                        assert_eq!(share_head(&bytes), None);
                    }
                }
            }
            assert_eq!((shares.len(), kept), (pool - 1, 1));
            shares.reverse();
            // Through the assembly request's own encoding: the shares are byte strings in it.
            let request_bytes = encode(&ToWorker::SimulationAssemble {
                id: 1,
                request: Box::new(request.clone()),
                shares,
            })
            .expect("encodes");
            let Ok(ToWorker::SimulationAssemble { shares, .. }) = decode(&request_bytes) else {
                panic!("the assembly request decodes");
            };
            let mut sent = Vec::new();
            state.serve_simulation_assemble(1, &request, shares, &CancelToken::new(), &mut |m| {
                sent.push(m)
            });
            assert_eq!(done(sent), one, "a pool of {pool}");
            let csv = |m: FromWorker| match m {
                FromWorker::Export { csv, .. } => csv.expect("a csv"),
                _ => panic!("an export"),
            };
            assert_eq!(
                csv(state.export(2)),
                csv(one_worker.export(2)),
                "the export of a pool of {pool}"
            );
        }
    }

    /// A forwarded share that is unreadable, or another job's, fails the assembly with a
    /// reason instead of being dropped or panicking.
    #[test]
    fn a_monte_carlo_assembly_rejects_a_foreign_or_broken_share() {
        let job = example1_simulation(40, 2.0);
        let request = Request::from(job.clone());
        let mut helper = WorkerState::default();
        let mut sent = Vec::new();
        helper.serve_simulation_part(7, 1, 2, &job, false, &CancelToken::new(), &mut |m| {
            sent.push(encode(&m).expect("encodes"))
        });
        let share = sent
            .into_iter()
            .find(|b| share_head(b) == Some(7))
            .expect("a share of job 7");
        let broken = EncodedShare(share[..share.len() / 2].to_vec());
        for (shares, reason) in [
            (vec![EncodedShare(share.clone())], "not one of its shares"),
            (vec![broken], "unreadable"),
        ] {
            let mut state = WorkerState::default();
            let mut out = Vec::new();
            state.serve_simulation_assemble(8, &request, shares, &CancelToken::new(), &mut |m| {
                out.push(m)
            });
            let [FromWorker::Done { id: 8, outcome }] = out.as_slice() else {
                panic!("one answer for job 8");
            };
            let Err(e) = outcome.as_ref() else {
                panic!("an error");
            };
            assert!(e.to_string().contains(reason), "{e}");
        }
    }

    /// A live step's answer is what the plots draw, and the full run stays for the export.
    #[test]
    fn a_thinned_simulation_is_small_and_the_full_one_is_kept_for_export() {
        let (scenario, _) = Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset");
        let job = Job::Simulate {
            scenario,
            overrides: sporadic_core::SimulationOverrides {
                paths: Some(60),
                displayed_paths: Some(3),
                ..Default::default()
            },
        };
        let mut state = WorkerState::default();
        let mut sent = Vec::new();
        let request = Request {
            job,
            display: Some(400),
        };
        state.serve(1, &request, &CancelToken::new(), &mut |m| sent.push(m));
        let done = sent
            .iter()
            .find_map(|m| match m {
                FromWorker::Done { outcome, .. } => Some(outcome),
                _ => None,
            })
            .expect("done");
        let Ok(JobOutput::Simulation(r)) = done.as_ref() else {
            panic!("a simulation")
        };
        assert!(
            r.time.len() <= 401 && r.time.len() > 300,
            "{}",
            r.time.len()
        );
        let bytes = encode(&sent.last().expect("sent")).expect("encodes").len();
        assert!(bytes < 200_000, "a live step sends {bytes} bytes");
        let FromWorker::Export { csv: Ok(csv), .. } = state.export(2) else {
            panic!("the full run is kept")
        };
        assert_eq!(
            csv.lines().count(),
            2001 + 1,
            "full resolution: every grid time"
        );
    }
}
