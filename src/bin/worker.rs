//! The Web Worker that runs Sporadic's jobs in the browser (built by Trunk as a second
//! binary, `data-type="worker"`). Natively this binary does nothing: jobs run on a thread.

#[cfg(target_arch = "wasm32")]
fn main() {
    use sporadic::runner::protocol::{FromWorker, ToWorker, decode, encode, serve};
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::*;

    console_error_panic_hook::set_once();
    let scope: web_sys::DedicatedWorkerGlobalScope = js_sys::global().unchecked_into();
    let reply = scope.clone();
    let post = move |m: FromWorker| {
        if let Ok(bytes) = encode(&m) {
            let _ = reply.post_message(&js_sys::Uint8Array::from(bytes.as_slice()));
        }
    };
    let post_for_jobs = post.clone();
    let on_message =
        Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |ev: web_sys::MessageEvent| {
            let mut send = post_for_jobs.clone();
            let bytes = js_sys::Uint8Array::new(&ev.data()).to_vec();
            match decode::<ToWorker>(&bytes) {
                // Cancelling terminates this worker, so the token is never set here.
                Ok(ToWorker::Run { id, job }) => {
                    serve(id, &job, &sporadic_core::CancelToken::new(), &mut send)
                }
                Err(e) => send(FromWorker::Error {
                    id: None,
                    message: format!("unreadable job: {e}"),
                }),
            }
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
