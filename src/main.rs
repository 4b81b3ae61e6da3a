//! Entry points: a native window, or the canvas of `web/index.html` in the browser.

/// Native command-line options: `--preset KEY` and `--run-all` (check, synthesize and
/// simulate once loaded), the desktop twin of the web build's `#preset=KEY&run=all`.
#[cfg(not(target_arch = "wasm32"))]
fn fragment_from_args() -> Option<String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut parts = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--preset" => parts.push(format!("preset={}", it.next()?)),
            "--run-all" => parts.push("run=all".to_string()),
            other => {
                eprintln!("ignoring unknown argument {other:?} (known: --preset KEY, --run-all)")
            }
        }
    }
    (!parts.is_empty()).then(|| parts.join("&"))
}

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    env_logger::init();
    let fragment = fragment_from_args();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Sporadic")
            .with_inner_size([1280.0, 820.0]),
        ..Default::default()
    };
    eframe::run_native(
        "sporadic",
        options,
        Box::new(move |cc| Ok(Box::new(sporadic::SporadicApp::new(cc, fragment)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use eframe::wasm_bindgen::JsCast as _;
    eframe::WebLogger::init(log::LevelFilter::Info).ok();
    wasm_bindgen_futures::spawn_local(async {
        let Some(document) = web_sys::window().and_then(|w| w.document()) else {
            log::error!("no document");
            return;
        };
        let Some(canvas) = document
            .get_element_by_id("sporadic_canvas")
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            log::error!("no <canvas id=sporadic_canvas>");
            return;
        };
        let started = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(|cc| Ok(Box::new(sporadic::SporadicApp::new(cc, None)))),
            )
            .await;
        match started {
            Ok(()) => {
                if let Some(loading) = document.get_element_by_id("loading") {
                    loading.remove();
                }
            }
            Err(e) => {
                log::error!("failed to start eframe: {e:?}");
                if let Some(loading) = document.get_element_by_id("loading") {
                    loading.set_text_content(Some(
                        "Sporadic could not start: this browser lacks WebGL2 or WebGPU.",
                    ));
                }
            }
        }
    });
}
