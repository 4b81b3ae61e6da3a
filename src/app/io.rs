//! Getting data in and out: file dialogs natively, downloads and file pickers in the
//! browser, PNG encoding of a screenshot, the share-link fragment, and the hooks the browser
//! smoke test reads (a console line and a `data-` attribute on the page).

use std::sync::{Arc, Mutex};

use base64::Engine as _;

/// Files picked by the user (name, text), filled synchronously natively and asynchronously in
/// the browser; the app drains it every frame.
pub type FileInbox = Arc<Mutex<Vec<(String, String)>>>;

/// Asks for a scenario file to open.
pub fn pick_file(inbox: &FileInbox) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        if let Some(path) = rfd::FileDialog::new()
            .add_filter("scenario", &["json"])
            .pick_file()
        {
            match std::fs::read_to_string(&path) {
                Ok(text) => push(inbox, path.display().to_string(), text),
                Err(e) => push(
                    inbox,
                    path.display().to_string(),
                    format!("\u{0}cannot read: {e}"),
                ),
            }
        }
    }
    #[cfg(target_arch = "wasm32")]
    if let Err(e) = pick_file_web(inbox) {
        push(
            inbox,
            "file picker".into(),
            format!("\u{0}cannot open the file picker: {e:?}"),
        );
    }
}

/// A hidden `<input type=file>`: clicking it opens the browser's picker; the chosen file's
/// text arrives asynchronously.
#[cfg(target_arch = "wasm32")]
fn pick_file_web(inbox: &FileInbox) -> Result<(), wasm_bindgen::JsValue> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::Closure;
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let input: web_sys::HtmlInputElement = document.create_element("input")?.dyn_into()?;
    input.set_type("file");
    input.set_accept(".json,application/json");
    let inbox = inbox.clone();
    let element = input.clone();
    let on_change = Closure::<dyn FnMut()>::new(move || {
        let Some(file) = element.files().and_then(|f| f.get(0)) else {
            return;
        };
        let inbox = inbox.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let text = match wasm_bindgen_futures::JsFuture::from(file.text()).await {
                Ok(t) => t.as_string().unwrap_or_default(),
                Err(e) => format!("\u{0}cannot read: {e:?}"),
            };
            push(&inbox, file.name(), text);
        });
    });
    input.set_onchange(Some(on_change.as_ref().unchecked_ref()));
    on_change.forget();
    input.click();
    Ok(())
}

fn push(inbox: &FileInbox, name: String, text: String) {
    if let Ok(mut v) = inbox.lock() {
        v.push((name, text));
    }
}

/// Reads a dropped file into the inbox (asynchronously in the browser).
pub fn read_dropped(file: std::sync::Arc<dyn egui::DroppedFile + Send + Sync>, inbox: &FileInbox) {
    let name = file.path().display().to_string();
    #[cfg(not(target_arch = "wasm32"))]
    {
        let text = match file.bytes() {
            Ok(b) => String::from_utf8_lossy(&b).into_owned(),
            Err(e) => format!("\u{0}cannot read: {e}"),
        };
        push(inbox, name, text);
    }
    #[cfg(target_arch = "wasm32")]
    {
        let inbox = inbox.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let text = match file.bytes_async().await {
                Ok(b) => String::from_utf8_lossy(&b).into_owned(),
                Err(e) => format!("\u{0}cannot read: {e}"),
            };
            push(&inbox, name, text);
        });
    }
}

pub fn drain(inbox: &FileInbox) -> Vec<(String, String)> {
    inbox
        .lock()
        .map(|mut v| std::mem::take(&mut *v))
        .unwrap_or_default()
}

/// Saves bytes under a suggested file name: a save dialog natively, a download in the
/// browser. Returns a message for the status line.
pub fn save_bytes(name: &str, mime: &str, bytes: &[u8]) -> Result<String, String> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let _ = mime;
        let Some(path) = rfd::FileDialog::new().set_file_name(name).save_file() else {
            return Ok("save cancelled".into());
        };
        std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(format!("saved {}", path.display()))
    }
    #[cfg(target_arch = "wasm32")]
    {
        download(name, mime, bytes).map_err(|e| format!("download failed: {e:?}"))?;
        Ok(format!("downloaded {name}"))
    }
}

#[cfg(target_arch = "wasm32")]
fn download(name: &str, mime: &str, bytes: &[u8]) -> Result<(), wasm_bindgen::JsValue> {
    use wasm_bindgen::JsCast as _;
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob)?;
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let a: web_sys::HtmlAnchorElement = document.create_element("a")?.dyn_into()?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    web_sys::Url::revoke_object_url(&url)
}

/// PNG bytes of a screenshot.
pub fn png(image: &egui::ColorImage) -> Result<Vec<u8>, String> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|c| c.to_srgba_unmultiplied())
        .collect();
    let buffer = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or("screenshot has the wrong size")?;
    let mut out = std::io::Cursor::new(Vec::new());
    buffer
        .write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// The fragment that carries a scenario in a share link: `scenario=<base64url JSON>`.
pub fn share_fragment(scenario_json: &str) -> String {
    format!(
        "scenario={}",
        base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(scenario_json)
    )
}

/// What a URL fragment asks for.
#[derive(Debug, Default, PartialEq)]
pub struct FragmentRequest {
    pub scenario_json: Option<String>,
    /// The fragment had a `scenario=` part (whether or not it decoded).
    pub has_scenario: bool,
    pub preset: Option<String>,
    /// `run=all`: check, synthesize and simulate once loaded (the browser smoke test).
    pub run_all: bool,
    /// `paths=N`: paths of that Monte-Carlo.
    pub paths: Option<usize>,
    /// `horizon=T`: its horizon in seconds.
    pub horizon: Option<f64>,
    /// `lesson=tour` (the built-in tour) or `lesson=<base64url JSON>`: the lesson's text, or
    /// `Err` when it does not decode.
    pub lesson: Option<Result<String, String>>,
}

pub fn parse_fragment(fragment: &str) -> FragmentRequest {
    let mut r = FragmentRequest::default();
    for part in fragment.trim_start_matches('#').split('&') {
        let (k, v) = part.split_once('=').unwrap_or((part, ""));
        match k {
            "scenario" => {
                r.has_scenario = true;
                r.scenario_json = base64::engine::general_purpose::URL_SAFE_NO_PAD
                    .decode(v.trim_end_matches('='))
                    .ok()
                    .and_then(|b| String::from_utf8(b).ok())
            }
            "preset" => r.preset = Some(v.to_string()),
            "run" => r.run_all = v == "all",
            "paths" => r.paths = v.parse().ok(),
            "lesson" if v == "tour" => r.lesson = Some(Ok(super::lesson::TOUR.to_string())),
            "lesson" => {
                r.lesson = Some(
                    base64::engine::general_purpose::URL_SAFE_NO_PAD
                        .decode(v.trim_end_matches('='))
                        .ok()
                        .and_then(|b| String::from_utf8(b).ok())
                        .ok_or_else(|| "the lesson in the link is not valid base64url JSON".into()),
                )
            }
            "horizon" => r.horizon = v.parse().ok(),
            _ => {}
        }
    }
    r
}

/// The page's URL fragment (browser only).
pub fn current_fragment() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        web_sys::window().and_then(|w| w.location().hash().ok())
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        None
    }
}

/// Puts a fragment in the address bar without reloading (browser only).
pub fn set_fragment(fragment: &str) {
    #[cfg(target_arch = "wasm32")]
    if let Some(history) = web_sys::window().and_then(|w| w.history().ok()) {
        let _ = history.replace_state_with_url(
            &wasm_bindgen::JsValue::NULL,
            "",
            Some(&format!("#{fragment}")),
        );
    }
    #[cfg(not(target_arch = "wasm32"))]
    let _ = fragment;
}

/// The page's full URL with a fragment (browser), or just the fragment (desktop).
pub fn share_link(fragment: &str) -> String {
    #[cfg(target_arch = "wasm32")]
    if let Some(href) = web_sys::window().and_then(|w| w.location().href().ok()) {
        let base = href.split('#').next().unwrap_or(&href).to_string();
        return format!("{base}#{fragment}");
    }
    format!("#{fragment}")
}

/// Keeps the canvas's backing store at the screen's resolution (browser only). eframe sizes
/// the canvas from the ResizeObserver's `devicePixelContentBoxSize`, which some browsers
/// (headless Chromium among them) report in CSS pixels on a HiDPI screen: the canvas then
/// has half the pixels it is shown with and every frame is upscaled, blurry. Checked every
/// frame, it costs two DOM reads.
pub fn keep_canvas_sharp() {
    #[cfg(target_arch = "wasm32")]
    {
        use wasm_bindgen::JsCast as _;
        let Some(window) = web_sys::window() else {
            return;
        };
        let dpr = window.device_pixel_ratio();
        let Some(canvas) = window
            .document()
            .and_then(|d| d.get_element_by_id("sporadic_canvas"))
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            return;
        };
        let rect = canvas.get_bounding_client_rect();
        let (w, h) = (
            (rect.width() * dpr).round() as u32,
            (rect.height() * dpr).round() as u32,
        );
        // Within a pixel is rounding; more is the quirk.
        if w > 0 && h > 0 && (canvas.width().abs_diff(w) > 1 || canvas.height().abs_diff(h) > 1) {
            canvas.set_width(w);
            canvas.set_height(h);
        }
    }
}

/// Reports to the browser smoke test: a console line and `data-sporadic-<key>` on <body>.
pub fn report_to_page(key: &str, value: &str) {
    log::info!("SPORADIC {key}: {value}");
    set_page_attribute(key, value);
}

/// Sets `data-sporadic-<key>` on <body> without a console line (values that change often,
/// like the layout report).
pub fn set_page_attribute(key: &str, value: &str) {
    #[cfg(not(target_arch = "wasm32"))]
    let _ = (key, value);
    #[cfg(target_arch = "wasm32")]
    if let Some(body) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.body())
    {
        let _ = body.set_attribute(&format!("data-sporadic-{key}"), value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn share_fragments_round_trip() {
        let json = r#"{"name":"a & b = c"}"#;
        let f = share_fragment(json);
        assert_eq!(
            parse_fragment(&format!("#{f}")).scenario_json.as_deref(),
            Some(json)
        );
        let r = parse_fragment("#preset=example1&run=all");
        assert_eq!(r.preset.as_deref(), Some("example1"));
        assert!(r.run_all);
    }

    #[test]
    fn screenshots_encode_as_png() {
        let img = egui::ColorImage::new([4, 3], vec![egui::Color32::RED; 12]);
        let bytes = png(&img).expect("encodes");
        assert_eq!(&bytes[1..4], b"PNG");
    }
}
