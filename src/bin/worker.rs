//! The Web Worker that runs Sporadic's jobs in the browser (built by Trunk as a second
//! binary, `data-type="worker"`). Natively this binary does nothing: jobs run on a thread.

#[cfg(target_arch = "wasm32")]
fn main() {
    use std::cell::RefCell;
    use std::rc::Rc;

    use sporadic::runner::protocol::{
        FromWorker, ToWorker, WorkerState, decode, encode, transferable,
    };
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::*;

    console_error_panic_hook::set_once();
    let scope: web_sys::DedicatedWorkerGlobalScope = js_sys::global().unchecked_into();
    let reply = scope.clone();
    // A message that cannot be encoded or posted is never dropped: its job fails with the
    // reason; if even that cannot be sent, the worker throws, and the app's error handler
    // fails the running job and replaces the worker.
    let post = move |m: FromWorker| {
        let id = match &m {
            FromWorker::Progress { id, .. }
            | FromWorker::Done { id, .. }
            | FromWorker::Export { id, .. }
            | FromWorker::CurvePart { id, .. }
            | FromWorker::SimulationPart { id, .. }
            | FromWorker::PartProgress { id, .. } => Some(*id),
            FromWorker::Error { id, .. } => *id,
            FromWorker::Ready => None,
        };
        let sent = encode(&m)
            .map_err(|e| format!("the worker could not encode its answer: {e}"))
            .and_then(|bytes| {
                let (array, transfer) = transferable(&bytes);
                reply
                    .post_message_with_transfer(&array, &transfer)
                    .map_err(|e| format!("the worker could not post its answer: {e:?}"))
            });
        if let Err(message) = sent {
            let fallback = encode(&FromWorker::Error {
                id,
                message: message.clone(),
            })
            .ok()
            .and_then(|b| {
                reply
                    .post_message(&js_sys::Uint8Array::from(b.as_slice()))
                    .ok()
            });
            if fallback.is_none() {
                wasm_bindgen::throw_str(&message);
            }
        }
    };
    let state = Rc::new(RefCell::new(WorkerState::default()));
    let post_for_jobs = post.clone();
    let on_message =
        Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |ev: web_sys::MessageEvent| {
            let mut send = post_for_jobs.clone();
            let started = web_time::Instant::now();
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            let request = decode::<ToWorker>(&bytes);
            // What each message cost this worker, for the console: a pool's shares and their
            // assembly are timed apart from the app's whole-job time.
            let what = match &request {
                Ok(ToWorker::Run { id, .. }) => format!("job {id}"),
                Ok(ToWorker::ExportSimulation { id }) => format!("export of job {id}"),
                Ok(ToWorker::CurvePart { id, part, .. }) => format!("curve job {id}, share {part}"),
                Ok(ToWorker::CurveAssemble { id, .. }) => format!("curve job {id}, assembly"),
                Ok(ToWorker::SimulationPart { id, part, .. }) => {
                    format!("simulate job {id}, share {part}")
                }
                Ok(ToWorker::SimulationAssemble { id, .. }) => {
                    format!("simulate job {id}, assembly")
                }
                Err(_) => "an unreadable request".to_string(),
            };
            let read = started.elapsed();
            match request {
                // Cancelling terminates this worker, so the token is never set here.
                Ok(ToWorker::Run { id, request }) => state.borrow_mut().serve(
                    id,
                    &request,
                    &sporadic_core::CancelToken::new(),
                    &mut send,
                ),
                Ok(ToWorker::ExportSimulation { id }) => send(state.borrow().export(id)),
                Ok(ToWorker::CurvePart {
                    id,
                    part,
                    job,
                    indices,
                }) => state.borrow_mut().serve_curve_part(
                    id,
                    part,
                    &job,
                    &indices,
                    &sporadic_core::CancelToken::new(),
                    &mut send,
                ),
                Ok(ToWorker::CurveAssemble { id, job, searches }) => {
                    state.borrow_mut().serve_curve_assemble(
                        id,
                        &job,
                        searches,
                        &sporadic_core::CancelToken::new(),
                        &mut send,
                    )
                }
                Ok(ToWorker::SimulationPart {
                    id,
                    part,
                    parts,
                    job,
                    keep,
                }) => state.borrow_mut().serve_simulation_part(
                    id,
                    part,
                    parts,
                    &job,
                    keep,
                    &sporadic_core::CancelToken::new(),
                    &mut send,
                ),
                Ok(ToWorker::SimulationAssemble {
                    id,
                    request,
                    shares,
                }) => state.borrow_mut().serve_simulation_assemble(
                    id,
                    &request,
                    shares,
                    &sporadic_core::CancelToken::new(),
                    &mut send,
                ),
                Err(e) => send(FromWorker::Error {
                    id: None,
                    message: format!("unreadable request: {e}"),
                }),
            }
            web_sys::console::log_1(
                &format!(
                    "worker: {what} took {:.0} ms ({} request bytes read in {:.0} ms)",
                    started.elapsed().as_secs_f64() * 1e3,
                    bytes.len(),
                    read.as_secs_f64() * 1e3
                )
                .into(),
            );
        });
    scope.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
    on_message.forget();
    post(FromWorker::Ready);
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    eprintln!(
        "the worker binary is for the browser build; natively jobs run on a thread of `sporadic`"
    );
}
