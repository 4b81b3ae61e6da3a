//! Which layout the window gets, and the test hook that reports it.
//!
//! Wide windows (a laptop, a projector) show the editor as a resizable side panel beside the
//! plots; narrow ones (a phone) stack everything in one scrolling column behind tabs. The
//! panel's width is bounded, so no content can push the plots off screen, and View → Reset
//! layout forgets what egui remembered about panel sizes.
//!
//! Every frame the app records the rectangle of each panel and plot, with the clip rectangle
//! it is drawn in (the viewport, or the scroll area holding it). The browser test reads the
//! report from the page (`data-sporadic-layout`) and checks that nothing lies outside the
//! viewport unless it scrolls, and that moving the mouse changes nothing.

use serde::Serialize;

/// Below this width (in points) the panels stack.
pub const NARROW_WIDTH: f32 = 720.0;

/// The editor panel's width bounds, in points.
pub const EDITOR_DEFAULT_WIDTH: f32 = 390.0;
pub const EDITOR_MIN_WIDTH: f32 = 300.0;
/// At most this share of the window.
pub const EDITOR_MAX_SHARE: f32 = 0.5;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Wide,
    Narrow,
}

pub fn mode(ctx: &egui::Context) -> Mode {
    if ctx.content_rect().width() < NARROW_WIDTH {
        Mode::Narrow
    } else {
        Mode::Wide
    }
}

/// One laid-out thing: `[x0, y0, x1, y1]` in points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Item {
    pub name: String,
    pub rect: [f32; 4],
    /// Where it is visible: the viewport, or the scroll area it is in.
    pub clip: [f32; 4],
    /// It lies in a scroll area (it may extend past the viewport and be scrolled to).
    pub scrolled: bool,
}

/// What the frame laid out.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LayoutReport {
    pub viewport: [f32; 4],
    pub items: Vec<Item>,
}

impl LayoutReport {
    /// The item called `name`.
    pub fn get(&self, name: &str) -> Option<&Item> {
        self.items.iter().find(|i| i.name == name)
    }
}

fn corners(r: egui::Rect) -> [f32; 4] {
    // Rounded to 1/10 px so sub-pixel noise is not a layout change.
    let q = |v: f32| (v * 10.0).round() / 10.0;
    [q(r.min.x), q(r.min.y), q(r.max.x), q(r.max.y)]
}

/// Collects the frame's report.
#[derive(Default)]
pub struct LayoutProbe {
    report: LayoutReport,
}

impl LayoutProbe {
    pub fn new(ctx: &egui::Context) -> Self {
        Self {
            report: LayoutReport {
                viewport: corners(ctx.content_rect()),
                items: Vec::new(),
            },
        }
    }

    /// A panel or anything outside a scroll area.
    pub fn record(&mut self, ui: &egui::Ui, name: &str, rect: egui::Rect) {
        self.push(ui, name, rect, false);
    }

    /// Something inside a scroll area.
    pub fn record_scrolled(&mut self, ui: &egui::Ui, name: &str, rect: egui::Rect) {
        self.push(ui, name, rect, true);
    }

    fn push(&mut self, ui: &egui::Ui, name: &str, rect: egui::Rect, scrolled: bool) {
        self.report.items.push(Item {
            name: name.to_string(),
            rect: corners(rect),
            clip: corners(ui.clip_rect()),
            scrolled,
        });
    }

    pub fn finish(self) -> LayoutReport {
        self.report
    }
}

/// Forgets the sizes egui remembers for panels (View → Reset layout).
pub fn reset(ctx: &egui::Context) {
    ctx.data_mut(|d| d.remove_by_type::<egui::PanelState>());
}
