//! The plots (egui_plot): e_p over paths, y_p against y_w with the samples, the λ(γ) curve,
//! E‖χ̃‖² on a log axis, the inter-sample gaps, and u with the plant states. Time plots share
//! one linked time axis. Long series are decimated (min/max per bucket) to about twice the
//! plot's width in pixels. On the frame after an export is asked for, each plot also hands its
//! full series to a [`SeriesSink`] for CSV; on other frames nothing is copied.
//!
//! The mouse wheel scrolls the page, not the plot (a lecturer scrolling past a plot must not
//! zoom it; Ctrl + wheel zooms, a drag pans, a double click resets). Each output component has
//! its own hue, the same in every plot; Monte-Carlo lines are solid, exact ones dashed.

use egui::{Color32, Id, Vec2b};
use egui_plot::{
    Bar, BarChart, FilledArea, GridInput, GridMark, HoverPosition, Legend, Line, LineStyle,
    MarkerShape, Plot, PlotPoints, Points, VLine,
};
use sporadic_core::SimulationReport;
use sporadic_core::synthesis::CurveReport;

/// One plotted series, kept for export (and for tests, with the colour it was drawn in).
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub plot: &'static str,
    pub name: String,
    pub color: Option<Color32>,
    pub points: Vec<[f64; 2]>,
}

/// Collects the plotted series when enabled (the frame that exports them), and costs nothing
/// otherwise.
#[derive(Debug, Default)]
pub struct SeriesSink {
    pub enabled: bool,
    pub series: Vec<Series>,
}

impl SeriesSink {
    pub fn add(
        &mut self,
        plot: &'static str,
        name: impl Into<String>,
        points: impl FnOnce() -> Vec<[f64; 2]>,
    ) {
        self.add_colored(plot, name, None, points);
    }

    pub fn add_colored(
        &mut self,
        plot: &'static str,
        name: impl Into<String>,
        color: Option<Color32>,
        points: impl FnOnce() -> Vec<[f64; 2]>,
    ) {
        if self.enabled {
            self.series.push(Series {
                plot,
                name: name.into(),
                color,
                points: points(),
            });
        }
    }
}

/// All series of the plots as CSV in long form: `plot,series,x,y`.
pub fn series_csv(series: &[Series]) -> String {
    let mut out = String::from("plot,series,x,y\n");
    for s in series {
        for [x, y] in &s.points {
            out.push_str(&format!(
                "{},{},{x},{y}\n",
                s.plot,
                s.name.replace(',', ";")
            ));
        }
    }
    out
}

/// Keeps at most about `max_points` points: the first, last, and the min and max of each
/// bucket, so spikes survive (what a screen can show).
pub fn decimate(points: &[[f64; 2]], max_points: usize) -> Vec<[f64; 2]> {
    let n = points.len();
    if n <= max_points.max(4) {
        return points.to_vec();
    }
    let buckets = (max_points / 2).max(2);
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in points.chunks(size) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        let (mut ilo, mut ihi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p[1] < lo[1] {
                lo = *p;
                ilo = i;
            }
            if p[1] > hi[1] {
                hi = *p;
                ihi = i;
            }
        }
        if ilo <= ihi {
            out.push(lo);
            if ihi != ilo {
                out.push(hi);
            }
        } else {
            out.push(hi);
            out.push(lo);
        }
    }
    if out.last() != points.last() {
        out.push(points[n - 1]);
    }
    out
}

fn budget(ui: &egui::Ui) -> usize {
    (ui.available_width() * ui.ctx().pixels_per_point() * 2.0).max(200.0) as usize
}

/// How the plots of one frame are drawn, and where they report.
pub struct PlotCtx<'a> {
    /// Height of a full-width plot, in points.
    pub height: f32,
    /// Drag to pan (off on a phone, where a drag must scroll the page); on a phone the time
    /// axis also goes without its label (the titles say seconds), which small plots drew
    /// over the tick labels.
    pub drag: bool,
    pub sink: &'a mut SeriesSink,
    pub probe: &'a mut crate::app::layout::LayoutProbe,
    /// The shared time cursor: every time plot draws it.
    pub cursor: Option<f64>,
    /// The time under the mouse in any time plot this frame (scrubbing moves the cursor).
    pub hover_time: Option<f64>,
    /// The item a lesson points at: it gets a frame (and the page scrolls to it once).
    pub look_at: Option<&'a str>,
    pub scroll_to_look_at: bool,
}

const CURSOR: Color32 = Color32::from_rgb(120, 120, 120);
const HIGHLIGHT: Color32 = Color32::from_rgb(255, 170, 0);

impl PlotCtx<'_> {
    /// Records a laid-out item, frames it when a lesson points at it, reads the hover time.
    fn done<R>(&mut self, ui: &egui::Ui, name: &str, r: &egui_plot::PlotResponse<R>, time: bool) {
        self.probe.record_scrolled(ui, name, r.response.rect);
        self.highlight(ui, name, r.response.rect);
        if time
            && r.response.hovered()
            && let Some(pos) = r.response.hover_pos()
        {
            self.hover_time = Some(r.transform.value_from_position(pos).x);
        }
    }

    /// Frames `rect` when `name` is what the lesson points at.
    pub fn highlight(&mut self, ui: &egui::Ui, name: &str, rect: egui::Rect) {
        if self.look_at == Some(name) {
            ui.painter().rect_stroke(
                rect.expand(3.0),
                4.0,
                egui::Stroke::new(3.0, HIGHLIGHT),
                egui::StrokeKind::Outside,
            );
            if std::mem::take(&mut self.scroll_to_look_at) {
                // The title above the plot comes into view with it.
                let with_title =
                    egui::Rect::from_min_max(rect.min - egui::vec2(0.0, 48.0), rect.max);
                ui.scroll_to_rect(with_title, Some(egui::Align::TOP));
            }
        }
    }
}

fn cursor_line(pu: &mut egui_plot::PlotUi<'_>, cursor: Option<f64>) {
    if let Some(t) = cursor {
        pu.vline(VLine::new("", t).color(CURSOR).width(1.5));
    }
}

/// The colours of output component `i`: its Monte-Carlo hue and its exact / reference hue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComponentStyle {
    pub measured: Color32,
    pub exact: Color32,
    pub band: Color32,
    pub path: Color32,
}

pub fn component_style(i: usize) -> ComponentStyle {
    const MEASURED: [Color32; 4] = [
        Color32::from_rgb(30, 110, 220),
        Color32::from_rgb(10, 150, 90),
        Color32::from_rgb(140, 70, 200),
        Color32::from_rgb(150, 95, 30),
    ];
    const EXACT: [Color32; 4] = [
        Color32::from_rgb(220, 60, 40),
        Color32::from_rgb(230, 130, 0),
        Color32::from_rgb(200, 40, 140),
        Color32::from_rgb(110, 120, 0),
    ];
    let m = MEASURED[i % MEASURED.len()];
    ComponentStyle {
        measured: m,
        exact: EXACT[i % EXACT.len()],
        band: Color32::from_rgba_unmultiplied(m.r(), m.g(), m.b(), 45),
        path: Color32::from_rgba_unmultiplied(m.r(), m.g(), m.b(), 110),
    }
}

/// The shared time axis of every time plot.
fn time_axis_group() -> Id {
    Id::unique("sporadic_time_axis")
}

/// Room for y tick labels such as `−0.25` or `1e-12`, so a narrow plot keeps them.
const Y_AXIS_WIDTH: f32 = 52.0;

/// Settings every plot shares: the wheel scrolls the page, labels keep their room, tick
/// labels in four significant digits (never -400000000000), a hover read-out, and a
/// translucent legend (none on a phone, where it would hide a third of the plot; the titles
/// name the curves). The axes carry no label of their own — the titles give the units —
/// because egui_plot drew the x label over the tick labels of short plots.
fn plot_base<'a>(id: &'static str, height: f32, drag: bool) -> Plot<'a> {
    let plot = Plot::new(id)
        .height(height)
        .allow_scroll(false)
        .allow_drag(drag)
        .y_axis_min_width(Y_AXIS_WIDTH)
        .y_axis_formatter(|m, _| tick(m.value))
        .label_formatter(|pos| {
            let (name, p) = match pos {
                HoverPosition::NearDataPoint {
                    plot_name,
                    position,
                    ..
                } => (*plot_name, position),
                HoverPosition::Elsewhere { position } => ("", position),
            };
            let xy = format!(
                "{}, {}",
                crate::app::format::short(p.x),
                crate::app::format::short(p.y)
            );
            Some(if name.is_empty() {
                xy
            } else {
                format!("{name}\n{xy}")
            })
        });
    if drag {
        plot.legend(Legend::default().background_alpha(0.75))
    } else {
        plot
    }
}

/// A tick label: plain for ordinary numbers, four significant digits otherwise.
fn tick(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        crate::app::format::short(v)
    } else {
        let t = format!("{v:.6}");
        let t = t.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" {
            "0".into()
        } else {
            t.replace('-', "−")
        }
    }
}

/// A plot over time, its axis and cursor linked with the other time plots.
fn time_plot<'a>(id: &'static str, height: f32, drag: bool) -> Plot<'a> {
    plot_base(id, height, drag)
        .link_axis(time_axis_group(), Vec2b::new(true, false))
        .link_cursor(time_axis_group(), Vec2b::new(true, false))
}

const SAMPLE: Color32 = Color32::from_rgb(40, 170, 60);
const BOUND: Color32 = Color32::from_rgb(150, 90, 200);
const ZOH: Color32 = Color32::from_rgb(230, 150, 30);

fn line(
    plot: &'static str,
    name: impl Into<String>,
    color: Color32,
    pts: Vec<[f64; 2]>,
    max: usize,
    out: &mut SeriesSink,
) -> Line<'static> {
    let name = name.into();
    out.add_colored(plot, name.clone(), Some(color), || pts.clone());
    Line::new(name, PlotPoints::from(decimate(&pts, max))).color(color)
}

fn component_series(time: &[f64], data: &[Vec<f64>], i: usize) -> Vec<[f64; 2]> {
    time.iter()
        .zip(data)
        .filter_map(|(t, v)| Some([*t, *v.get(i)?]))
        .collect()
}

/// " [i]" when there is more than one component.
fn suffix(i: usize, count: usize) -> String {
    if count > 1 {
        format!(" [{i}]")
    } else {
        String::new()
    }
}

/// e_p: a few paths, the Monte-Carlo mean with its 5–95 % band, the exact mean.
pub fn e_p_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let stats = &sim.observer.statistics;
    let p = stats.mean_e_p.first().map_or(0, Vec::len);
    let out = &mut *pc.sink;
    let cursor = pc.cursor;
    let r = time_plot("e_p_plot", pc.height, pc.drag)
        .y_axis_label("e_p")
        .show(ui, |pu| {
            cursor_line(pu, cursor);
            for i in 0..p {
                let sfx = suffix(i, p);
                let style = component_style(i);
                for path in sim.observer.displayed.iter().take(3) {
                    let pts = component_series(&sim.time, &path.e_p, i);
                    pu.line(
                        line(
                            "e_p",
                            format!("path {}{sfx}", path.index),
                            style.path,
                            pts,
                            max,
                            out,
                        )
                        .width(1.0),
                    );
                }
                let lo = component_series(&sim.time, &stats.quantiles.p05, i);
                let hi = component_series(&sim.time, &stats.quantiles.p95, i);
                out.add("e_p", format!("p05{sfx}"), || lo.clone());
                out.add("e_p", format!("p95{sfx}"), || hi.clone());
                let step = (lo.len() / max.max(1)).max(1);
                let xs: Vec<f64> = lo.iter().step_by(step).map(|p| p[0]).collect();
                let ylo: Vec<f64> = lo.iter().step_by(step).map(|p| p[1]).collect();
                let yhi: Vec<f64> = hi.iter().step_by(step).map(|p| p[1]).collect();
                pu.add(
                    FilledArea::new(format!("5–95 %{sfx}"), &xs, &ylo, &yhi).fill_color(style.band),
                );
                let mean = component_series(&sim.time, &stats.mean_e_p, i);
                pu.line(
                    line(
                        "e_p",
                        format!("Monte-Carlo mean{sfx}"),
                        style.measured,
                        mean,
                        max,
                        out,
                    )
                    .width(2.0),
                );
                if let Some(exact) = &sim.observer.exact_mean_e_p {
                    let pts = component_series(&sim.time, exact, i);
                    pu.line(
                        line(
                            "e_p",
                            format!("exact mean{sfx}"),
                            style.exact,
                            pts,
                            max,
                            out,
                        )
                        .width(2.0)
                        .style(LineStyle::Dashed { length: 8.0 }),
                    );
                }
                if let Some(b) = &sim.baseline {
                    let pts = component_series(&sim.time, &b.statistics.mean_e_p, i);
                    pu.line(
                        line("e_p", format!("ZOH baseline mean{sfx}"), ZOH, pts, max, out)
                            .width(1.5)
                            .style(LineStyle::Dotted { spacing: 6.0 }),
                    );
                }
            }
        });
    pc.done(ui, "plot:e_p", &r, true);
}

/// y_p against y_w for one path: samples marked, the unmeasured part dashed (the paper's
/// first figure).
pub fn tracking_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let Some(path) = sim.observer.displayed.first() else {
        ui.label("no displayed path");
        return;
    };
    let out = &mut *pc.sink;
    let cursor = pc.cursor;
    let r = time_plot("tracking_plot", pc.height, pc.drag)
        .y_axis_label("y")
        .show(ui, |pu| {
            cursor_line(pu, cursor);
            let p = path.y_p.first().map_or(0, Vec::len);
            for i in 0..p {
                let sfx = suffix(i, p);
                let style = component_style(i);
                let yw = component_series(&sim.time, &path.y_w, i);
                pu.line(
                    line(
                        "tracking",
                        format!("y_w (reference){sfx}"),
                        style.exact,
                        yw,
                        max,
                        out,
                    )
                    .width(2.0),
                );
                let yp = component_series(&sim.time, &path.y_p, i);
                pu.line(
                    line(
                        "tracking",
                        format!("y_p, not measured{sfx}"),
                        style.measured,
                        yp,
                        max,
                        out,
                    )
                    .style(LineStyle::Dashed { length: 6.0 }),
                );
                let samples: Vec<[f64; 2]> = path
                    .jumps
                    .iter()
                    .filter_map(|j| Some([j.time, *j.measured_y_p.get(i)?]))
                    .collect();
                out.add_colored(
                    "tracking",
                    format!("y_p(t_k) sampled{sfx}"),
                    Some(style.measured),
                    || samples.clone(),
                );
                pu.points(
                    Points::new(format!("y_p(t_k) sampled{sfx}"), PlotPoints::from(samples))
                        .color(if p > 1 { style.measured } else { SAMPLE })
                        .radius(3.5)
                        .shape(MarkerShape::Circle)
                        .filled(true),
                );
            }
        });
    pc.done(ui, "plot:tracking", &r, true);
}

/// e_p against the front end's estimate ê_p for one path: the observer's prediction between
/// samples, the samples, and the innovation each sample resets (a vertical segment from
/// ê_p(t_k) to e_p(t_k)); with the zero-order-hold baseline, its held value as a staircase.
pub fn observer_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let Some(path) = sim.observer.displayed.first() else {
        ui.label("no displayed path");
        return;
    };
    let hold = sim.baseline.as_ref().and_then(|b| b.displayed.first());
    let out = &mut *pc.sink;
    let cursor = pc.cursor;
    let p = path.e_p.first().map_or(0, Vec::len);
    // A hold whose loop diverges would flatten the observer's curves: keep the observer's
    // range on screen (drag or double-click shows everything) and say so.
    let range = |rows: &[Vec<f64>]| {
        rows.iter()
            .flatten()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            })
    };
    let (lo_a, hi_a) = range(&path.e_p);
    let (lo_b, hi_b) = range(&path.e_p_hat);
    let (lo, hi) = (lo_a.min(lo_b), hi_a.max(hi_b));
    let focus = hold.and_then(|h| {
        let (hl, hh) = range(&h.e_p_hat);
        let span = (hi - lo).max(1e-9);
        (hh - hl > 5.0 * span).then_some((
            hl.abs().max(hh.abs()),
            lo - 0.15 * span,
            hi + 0.15 * span,
        ))
    });
    let mut plot = time_plot(
        if focus.is_some() {
            "observer_plot_focused"
        } else {
            "observer_plot"
        },
        pc.height,
        pc.drag,
    )
    .y_axis_label("e_p, ê_p");
    if let Some((largest, lo, hi)) = focus {
        ui.label(
            egui::RichText::new(format!(
                "The zero-order hold's loop leaves the scale (its held sample reaches {}): the plot \
                 keeps the observer's range; drag it, or double-click to see everything.",
                crate::app::format::short(largest)
            ))
            .small()
            .color(ZOH),
        );
        plot = plot.default_y_bounds(lo, hi);
    }
    let r = plot.show(ui, |pu| {
        cursor_line(pu, cursor);
        for i in 0..p {
            let sfx = suffix(i, p);
            let style = component_style(i);
            let truth = component_series(&sim.time, &path.e_p, i);
            pu.line(
                line(
                    "observer",
                    format!("e_p (not measured){sfx}"),
                    style.measured,
                    truth,
                    max,
                    out,
                )
                .style(LineStyle::Dashed { length: 6.0 })
                .width(1.5),
            );
            let estimate = component_series(&sim.time, &path.e_p_hat, i);
            pu.line(
                line(
                    "observer",
                    format!("ê_p, the observer's estimate{sfx}"),
                    style.exact,
                    estimate,
                    max,
                    out,
                )
                .width(2.0),
            );
            let samples: Vec<[f64; 2]> = path
                .jumps
                .iter()
                .filter_map(|j| Some([j.time, *j.sampled_e_p.get(i)?]))
                .collect();
            out.add_colored(
                "observer",
                format!("e_p(t_k) sampled{sfx}"),
                Some(SAMPLE),
                || samples.clone(),
            );
            let innovation = format!("innovation e_p(t_k) − ê_p(t_k){sfx}");
            for j in &path.jumps {
                if let (Some(a), Some(b)) = (j.e_p_hat.get(i), j.sampled_e_p.get(i)) {
                    pu.line(
                        Line::new(
                            innovation.clone(),
                            PlotPoints::from(vec![[j.time, *a], [j.time, *b]]),
                        )
                        .color(SAMPLE)
                        .width(2.0),
                    );
                }
            }
            pu.points(
                Points::new(format!("e_p(t_k) sampled{sfx}"), PlotPoints::from(samples))
                    .color(SAMPLE)
                    .radius(3.5)
                    .filled(true),
            );
            if let Some(h) = hold {
                // The held value, exactly: flat between samples, a jump at each.
                let mut stairs = Vec::with_capacity(2 * h.jumps.len() + 2);
                if let Some(first) = h.e_p_hat.first().and_then(|v| v.get(i)) {
                    stairs.push([0.0, *first]);
                }
                for j in &h.jumps {
                    if let (Some(a), Some(b)) = (j.e_p_hat.get(i), j.reset.get(i)) {
                        stairs.push([j.time, *a]);
                        stairs.push([j.time, *b]);
                    }
                }
                if let (Some(last), Some(t)) = (stairs.last().copied(), sim.time.last()) {
                    stairs.push([*t, last[1]]);
                }
                pu.line(
                    line(
                        "observer",
                        format!("zero-order hold: the held sample{sfx}"),
                        ZOH,
                        stairs,
                        usize::MAX,
                        out,
                    )
                    .width(2.0),
                );
                let zoh_truth = component_series(&sim.time, &h.e_p, i);
                pu.line(
                    line(
                        "observer",
                        format!("e_p with the hold{sfx}"),
                        ZOH,
                        zoh_truth,
                        max,
                        out,
                    )
                    .style(LineStyle::Dotted { spacing: 5.0 })
                    .width(1.0),
                );
            }
        }
    });
    pc.done(ui, "plot:observer", &r, true);
}

/// u and the plant states of one path.
pub fn input_states_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let Some(path) = sim.observer.displayed.first() else {
        return;
    };
    let out = &mut *pc.sink;
    let cursor = pc.cursor;
    let r = time_plot("input_plot", pc.height, pc.drag).show(ui, |pu| {
        cursor_line(pu, cursor);
        let m = path.u.first().map_or(0, Vec::len);
        for i in 0..m {
            let pts = component_series(&sim.time, &path.u, i);
            let color = component_style(i).exact;
            pu.line(line("input_states", format!("u[{i}]"), color, pts, max, out).width(2.0));
        }
        for i in 0..path.x_p.first().map_or(0, Vec::len) {
            let pts = component_series(&sim.time, &path.x_p, i);
            let color = component_style(i).measured;
            pu.line(
                line("input_states", format!("x_p[{i}]"), color, pts, max, out)
                    .width(1.0)
                    .style(LineStyle::Dashed { length: 5.0 }),
            );
        }
    });
    pc.done(ui, "plot:input_states", &r, true);
}

/// Grid marks for a log10 axis: decades inside the visible range only (a mark outside it
/// would draw its label over the title above or the plot below), every k-th decade when
/// they crowd, minor lines at 2..9 when there is room.
pub fn decades(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Vec::new();
    }
    // base_step_size is the smallest step (in decades) the plot wants between grid lines
    // (about 8 px); labels need about three times that (AxisHints' label spacing).
    let want = (3.0 * input.base_step_size).max(1e-9);
    let stride = [1, 2, 5, 10, 20, 50, 100]
        .into_iter()
        .find(|k| *k as f64 >= want)
        .unwrap_or(200);
    let mut marks = Vec::new();
    let first = (lo / stride as f64).ceil() as i64 * stride;
    let mut d = first;
    while (d as f64) <= hi {
        marks.push(GridMark {
            value: d as f64,
            step_size: stride as f64,
        });
        d += stride;
    }
    if stride == 1 && want < 0.25 {
        let mut d = lo.floor() as i64;
        while (d as f64) <= hi {
            for k in 2..=9 {
                let v = d as f64 + (k as f64).log10();
                if (lo..=hi).contains(&v) {
                    marks.push(GridMark {
                        value: v,
                        step_size: 0.1,
                    });
                }
            }
            d += 1;
        }
    }
    marks
}

/// The label of a decade mark: `1e-3`; minor marks have none.
pub fn decade_label(mark: GridMark) -> String {
    if mark.step_size >= 1.0 {
        format!("1e{}", mark.value.round() as i32)
    } else {
        String::new()
    }
}

fn log_points(time: &[f64], ys: &[f64]) -> Vec<[f64; 2]> {
    time.iter()
        .zip(ys)
        .filter(|(_, y)| **y > 0.0 && y.is_finite())
        .map(|(t, y)| [*t, y.log10()])
        .collect()
}

/// E‖χ̃‖² on a log axis: Monte-Carlo, exact, and the LMI certificate bound.
pub fn second_moment_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let out = &mut *pc.sink;
    let style = component_style(0);
    let mut record = |name: &str, ys: &[f64], color: Color32| {
        out.add_colored("second_moment", name.to_string(), Some(color), || {
            sim.time.iter().zip(ys).map(|(t, y)| [*t, *y]).collect()
        });
        decimate(&log_points(&sim.time, ys), max)
    };
    let mc = sim
        .ms_chi_tilde_mc
        .as_ref()
        .map(|v| record("E‖χ̃‖² Monte-Carlo", v, style.measured));
    let exact = sim
        .ms_chi_tilde_exact
        .as_ref()
        .map(|v| record("E‖χ̃‖² exact", v, style.exact));
    let bound = sim
        .certificate_bound
        .as_ref()
        .map(|v| record("certificate cond(P)e^{−γt}‖χ̃(0)‖²", v, BOUND));
    let cursor = pc.cursor;
    let r = time_plot("second_moment_plot", pc.height, pc.drag)
        .y_axis_label("E‖χ̃‖² (log)")
        .y_grid_spacer(decades)
        .y_axis_formatter(|m, _| decade_label(m))
        .label_formatter(|pos| {
            let (name, p) = match pos {
                HoverPosition::NearDataPoint {
                    plot_name,
                    position,
                    ..
                } => (*plot_name, position),
                HoverPosition::Elsewhere { position } => ("", position),
            };
            Some(format!("{name}\nt = {:.2} s\n{:.3e}", p.x, 10f64.powf(p.y)))
        })
        .show(ui, |pu| {
            cursor_line(pu, cursor);
            if let Some(pts) = mc {
                pu.line(
                    Line::new("E‖χ̃‖² Monte-Carlo", PlotPoints::from(pts)).color(style.measured),
                );
            }
            if let Some(pts) = exact {
                pu.line(
                    Line::new("E‖χ̃‖² exact", PlotPoints::from(pts))
                        .color(style.exact)
                        .width(2.0)
                        .style(LineStyle::Dashed { length: 8.0 }),
                );
            }
            if let Some(pts) = bound {
                pu.line(
                    Line::new("LMI certificate bound", PlotPoints::from(pts))
                        .color(BOUND)
                        .style(LineStyle::Dashed { length: 4.0 }),
                );
            }
        });
    pc.done(ui, "plot:second_moment", &r, true);
}

/// E‖e_p‖² with measurement noise: the Monte-Carlo estimate, the exact trajectory and its
/// limit σ²κ (docs/math.md §11).
pub fn noise_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let max = budget(ui);
    let style = component_style(0);
    let out = &mut *pc.sink;
    let cursor = pc.cursor;
    let mc = sim
        .time
        .iter()
        .zip(&sim.observer.statistics.ms_e_p)
        .map(|(t, v)| [*t, *v])
        .collect::<Vec<_>>();
    let exact = sim.exact_ms_e_p.as_ref().map(|e| {
        sim.time
            .iter()
            .zip(e)
            .map(|(t, v)| [*t, *v])
            .collect::<Vec<_>>()
    });
    let r = time_plot("noise_plot", pc.height, pc.drag)
        .y_axis_label("E‖e_p‖²")
        .show(ui, |pu| {
            cursor_line(pu, cursor);
            pu.line(line(
                "noise",
                "E‖e_p‖² Monte-Carlo",
                style.measured,
                mc,
                max,
                out,
            ));
            if let Some(e) = exact {
                pu.line(
                    line(
                        "noise",
                        "E‖e_p‖² exact, with the noise",
                        style.exact,
                        e,
                        max,
                        out,
                    )
                    .width(2.0)
                    .style(LineStyle::Dashed { length: 8.0 }),
                );
            }
            if let Some(floor) = sim.stationary_ms_e_p {
                pu.hline(
                    egui_plot::HLine::new(
                        format!("limit σ²κ = {}", crate::app::format::short(floor)),
                        floor,
                    )
                    .color(BOUND),
                );
            }
        });
    pc.done(ui, "plot:noise", &r, true);
}

/// A design's exact mean-square rate against the true mean rate, per sampling process.
pub fn robustness_plot_ui(
    ui: &mut egui::Ui,
    report: &sporadic_core::job::RobustnessReport,
    pc: &mut PlotCtx<'_>,
) {
    let out = &mut *pc.sink;
    let kinds = ["poisson", "periodic", "erlang", "uniform"];
    let base = plot_base("robustness_plot", pc.height, pc.drag);
    // The rates meet near the top right (fast sampling): the legend goes where they are not.
    let base = if pc.drag {
        base.legend(
            Legend::default()
                .background_alpha(0.75)
                .position(egui_plot::Corner::RightBottom),
        )
    } else {
        base
    };
    let r = base
        .y_axis_label("exact rate [1/s]")
        .x_axis_formatter(|m, _| tick(10f64.powf(m.value)))
        .show(ui, |pu| {
            for (i, kind) in kinds.iter().enumerate() {
                let color = component_style(i).measured;
                let pts: Vec<[f64; 2]> = report
                    .points
                    .iter()
                    .filter(|p| p.process == *kind)
                    .filter_map(|p| Some([p.sampling_rate.log10(), p.ms_decay_rate?]))
                    .collect();
                out.add_colored("robustness", *kind, Some(color), || pts.clone());
                pu.line(
                    Line::new(*kind, PlotPoints::from(pts.clone()))
                        .color(color)
                        .width(2.0),
                );
                pu.points(
                    Points::new(*kind, PlotPoints::from(pts))
                        .color(color)
                        .radius(2.5),
                );
            }
            pu.hline(
                egui_plot::HLine::new("mean-square stability limit", 0.0).color(Color32::GRAY),
            );
            pu.vline(
                VLine::new("the design's λ", report.design_sampling_rate.log10())
                    .color(SAMPLE)
                    .style(LineStyle::Dashed { length: 6.0 }),
            );
        });
    pc.done(ui, "plot:robustness", &r, false);
}

/// Inter-sample gaps, with the exponential density λ e^{−λx} the theory assumes.
pub fn gaps_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, pc: &mut PlotCtx<'_>) {
    let g = &sim.gap_histogram;
    let style = component_style(0);
    let bars: Vec<Bar> = g
        .counts
        .iter()
        .enumerate()
        .map(|(k, c)| Bar::new((k as f64 + 0.5) * g.bin_width, *c as f64).width(g.bin_width * 0.95))
        .collect();
    let out = &mut *pc.sink;
    out.add("gaps", "count", || {
        g.counts
            .iter()
            .enumerate()
            .map(|(k, c)| [(k as f64 + 0.5) * g.bin_width, *c as f64])
            .collect()
    });
    let rate = sim.process.rate();
    let density: Vec<[f64; 2]> = (0..=100)
        .map(|k| {
            let x = g.max_gap * k as f64 / 100.0;
            [x, g.samples as f64 * g.bin_width * rate * (-rate * x).exp()]
        })
        .collect();
    out.add("gaps", "exponential density × samples × bin", || {
        density.clone()
    });
    let r = plot_base("gaps_plot", pc.height, pc.drag)
        .y_axis_label("count")
        .show(ui, |pu| {
            pu.bar_chart(BarChart::new("inter-sample gaps", bars).color(style.measured));
            let name = if matches!(
                sim.process,
                sporadic_core::scenario::SamplingProcess::Poisson { .. }
            ) {
                format!("λ e^(−λx), λ = {}", crate::app::format::short(rate))
            } else {
                format!(
                    "for comparison: Poisson of the same mean, λ e^(−λx), λ = {}",
                    crate::app::format::short(rate)
                )
            };
            pu.line(
                Line::new(name, PlotPoints::from(density))
                    .color(style.exact)
                    .style(LineStyle::Dashed { length: 6.0 }),
            );
        });
    pc.done(ui, "plot:gaps", &r, false);
}

/// The λ(γ) curve: LMI minimum λ, the bound every design obeys, the current (γ, λ), and the
/// exact rate of each curve design.
pub fn curve_plot_ui(
    ui: &mut egui::Ui,
    curve: &CurveReport,
    current: (f64, f64),
    pc: &mut PlotCtx<'_>,
) {
    let style = component_style(0);
    let lmi: Vec<[f64; 2]> = curve
        .points
        .iter()
        .filter_map(|p| Some([p.decay_rate, p.sampling_rate_min?]))
        .collect();
    let bound: Vec<[f64; 2]> = curve
        .points
        .iter()
        .map(|p| [p.decay_rate, p.necessary_sampling_rate])
        .collect();
    let exact: Vec<[f64; 2]> = curve
        .points
        .iter()
        .filter_map(|p| Some([p.ms_decay_rate?, p.sampling_rate_min?]))
        .collect();
    let optimized: Vec<[f64; 2]> = curve
        .points
        .iter()
        .filter_map(|p| Some([p.decay_rate, p.sampling_rate_min_optimized?]))
        .collect();
    let out = &mut *pc.sink;
    out.add("curve", "exact-optimal λ", || optimized.clone());
    out.add("curve", "LMI minimum λ", || lmi.clone());
    out.add("curve", "bound for every design", || bound.clone());
    out.add("curve", "exact rate of each design", || exact.clone());
    let base = plot_base("curve_plot", pc.height + 40.0, pc.drag);
    // λ_min grows with γ: the top left is where the curves are not.
    let base = if pc.drag {
        base.legend(
            Legend::default()
                .background_alpha(0.75)
                .position(egui_plot::Corner::LeftTop),
        )
    } else {
        base
    };
    let r = base.y_axis_label("λ [1/s]").show(ui, |pu| {
        pu.line(
            Line::new("LMI minimum λ(γ)", PlotPoints::from(lmi.clone()))
                .color(style.measured)
                .width(2.0),
        );
        pu.points(
            Points::new("LMI points", PlotPoints::from(lmi))
                .color(style.measured)
                .radius(2.5),
        );
        if !optimized.is_empty() {
            pu.line(
                Line::new(
                    "exact-optimal λ(γ) (optimized observers)",
                    PlotPoints::from(optimized),
                )
                .color(ZOH)
                .width(2.0),
            );
        }
        pu.line(
            Line::new(
                "λ ≥ γ + 2 max Re eig 𝔄 (every design)",
                PlotPoints::from(bound),
            )
            .color(BOUND)
            .style(LineStyle::Dashed { length: 8.0 }),
        );
        pu.points(
            Points::new("exact rate of each curve design", PlotPoints::from(exact))
                .color(style.exact)
                .shape(MarkerShape::Diamond)
                .radius(3.5),
        );
        pu.points(
            Points::new(
                "current (γ, λ)",
                PlotPoints::from(vec![[current.0, current.1]]),
            )
            .color(SAMPLE)
            .shape(MarkerShape::Cross)
            .radius(7.0),
        );
    });
    pc.done(ui, "plot:curve", &r, false);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_spikes_and_ends() {
        let mut pts: Vec<[f64; 2]> = (0..10_000).map(|i| [i as f64, 0.0]).collect();
        pts[5_123][1] = 9.0;
        pts[7_777][1] = -4.0;
        let d = decimate(&pts, 400);
        assert!(d.len() <= 410);
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.iter().any(|p| p[1] == 9.0) && d.iter().any(|p| p[1] == -4.0));
        assert!(d.windows(2).all(|w| w[0][0] <= w[1][0]), "x stays sorted");
    }

    #[test]
    fn series_are_copied_only_when_an_export_asks_for_them() {
        let mut idle = SeriesSink::default();
        idle.add("e_p", "mean", || {
            panic!("a disabled sink must not build the series")
        });
        assert!(idle.series.is_empty());
        let mut export = SeriesSink {
            enabled: true,
            series: Vec::new(),
        };
        export.add("e_p", "mean", || vec![[0.0, 1.0], [0.5, -2.0]]);
        assert_eq!(
            series_csv(&export.series),
            "plot,series,x,y\ne_p,mean,0,1\ne_p,mean,0.5,-2\n"
        );
    }
}

#[cfg(test)]
mod log_axis_tests {
    use super::*;

    fn input(lo: f64, hi: f64, base: f64) -> GridInput {
        GridInput {
            bounds: (lo, hi),
            base_step_size: base,
        }
    }

    #[test]
    fn log_axis_marks_stay_inside_the_visible_range_and_thin_out_when_crowded() {
        // 1e-12.3 … 1e0.4: a mark at 1e-13 or 1e1 would be drawn outside the plot.
        let marks = decades(input(-12.3, 0.4, 0.3));
        assert!(marks.iter().all(|m| (-12.3..=0.4).contains(&m.value)));
        let labelled: Vec<f64> = marks
            .iter()
            .filter(|m| !decade_label(**m).is_empty())
            .map(|m| m.value)
            .collect();
        assert_eq!(labelled.first(), Some(&-12.0));
        assert_eq!(labelled.last(), Some(&0.0));
        // 60 decades in a small plot: every 5th or 10th decade, not 60 labels on top of
        // each other.
        let crowded = decades(input(-50.0, 10.0, 4.0));
        assert!(crowded.len() <= 13, "{}", crowded.len());
        assert!(crowded.iter().all(|m| m.step_size >= 4.0));
        assert!(decades(input(f64::NAN, 1.0, 1.0)).is_empty());
    }
}
