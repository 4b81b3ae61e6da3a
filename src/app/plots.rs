//! The plots (egui_plot): e_p over paths, y_p against y_w with the samples, the λ(γ) curve,
//! E‖χ̃‖² on a log axis, the inter-sample gaps, and u with the plant states. Time plots share
//! one linked time axis. Long series are decimated (min/max per bucket) to about twice the
//! plot's width in pixels. On the frame after an export is asked for, each plot also hands its
//! full series to a [`SeriesSink`] for CSV; on other frames nothing is copied.

use egui::{Color32, Id, Vec2b};
use egui_plot::{
    Bar, BarChart, FilledArea, GridInput, GridMark, HoverPosition, Legend, Line, LineStyle,
    MarkerShape, Plot, PlotPoints, Points,
};
use sporadic_core::SimulationReport;
use sporadic_core::synthesis::CurveReport;

/// One plotted series, kept for export.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub plot: &'static str,
    pub name: String,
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
        if self.enabled {
            self.series.push(Series {
                plot,
                name: name.into(),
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

/// The shared time axis of every time plot.
fn time_axis_group() -> Id {
    Id::unique("sporadic_time_axis")
}

/// A plot over time, its axis and cursor linked with the other time plots.
fn time_plot(id: &'static str, height: f32) -> Plot<'static> {
    Plot::new(id)
        .legend(Legend::default())
        .link_axis(time_axis_group(), Vec2b::new(true, false))
        .link_cursor(time_axis_group(), Vec2b::new(true, false))
        .height(height)
        .x_axis_label("t [s]")
}

const MEAN: Color32 = Color32::from_rgb(30, 110, 220);
const EXACT: Color32 = Color32::from_rgb(220, 60, 40);
const BAND: Color32 = Color32::from_rgba_premultiplied(8, 28, 55, 60);
const SAMPLE: Color32 = Color32::from_rgb(40, 170, 60);
const BOUND: Color32 = Color32::from_rgb(150, 90, 200);

fn line(
    plot: &'static str,
    name: impl Into<String>,
    pts: Vec<[f64; 2]>,
    max: usize,
    out: &mut SeriesSink,
) -> Line<'static> {
    let name = name.into();
    out.add(plot, name.clone(), || pts.clone());
    Line::new(name, PlotPoints::from(decimate(&pts, max)))
}

fn component_series(time: &[f64], data: &[Vec<f64>], i: usize) -> Vec<[f64; 2]> {
    time.iter().zip(data).map(|(t, v)| [*t, v[i]]).collect()
}

/// e_p: a few paths, the Monte-Carlo mean with its 5–95 % band, the exact mean.
pub fn e_p_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, height: f32, out: &mut SeriesSink) {
    let max = budget(ui);
    let stats = &sim.observer.statistics;
    let p = stats.mean_e_p.first().map_or(0, Vec::len);
    time_plot("e_p_plot", height)
        .y_axis_label("e_p")
        .show(ui, |pu| {
            for i in 0..p {
                let suffix = if p > 1 {
                    format!(" [{i}]")
                } else {
                    String::new()
                };
                for path in sim.observer.displayed.iter().take(3) {
                    let pts = component_series(&sim.time, &path.e_p, i);
                    pu.line(
                        line("e_p", format!("path {}{suffix}", path.index), pts, max, out)
                            .color(Color32::from_gray(150))
                            .width(1.0),
                    );
                }
                let lo = component_series(&sim.time, &stats.quantiles.p05, i);
                let hi = component_series(&sim.time, &stats.quantiles.p95, i);
                out.add("e_p", format!("p05{suffix}"), || lo.clone());
                out.add("e_p", format!("p95{suffix}"), || hi.clone());
                let step = (lo.len() / max.max(1)).max(1);
                let xs: Vec<f64> = lo.iter().step_by(step).map(|p| p[0]).collect();
                let ylo: Vec<f64> = lo.iter().step_by(step).map(|p| p[1]).collect();
                let yhi: Vec<f64> = hi.iter().step_by(step).map(|p| p[1]).collect();
                pu.add(
                    FilledArea::new(format!("5–95 %{suffix}"), &xs, &ylo, &yhi).fill_color(BAND),
                );
                let mean = component_series(&sim.time, &stats.mean_e_p, i);
                pu.line(
                    line("e_p", format!("Monte-Carlo mean{suffix}"), mean, max, out)
                        .color(MEAN)
                        .width(2.0),
                );
                if let Some(exact) = &sim.observer.exact_mean_e_p {
                    let pts = component_series(&sim.time, exact, i);
                    pu.line(
                        line("e_p", format!("exact mean{suffix}"), pts, max, out)
                            .color(EXACT)
                            .width(2.0)
                            .style(LineStyle::Dashed { length: 8.0 }),
                    );
                }
                if let Some(b) = &sim.baseline {
                    let pts = component_series(&sim.time, &b.statistics.mean_e_p, i);
                    pu.line(
                        line("e_p", format!("ZOH baseline mean{suffix}"), pts, max, out)
                            .color(Color32::from_rgb(230, 150, 30))
                            .width(1.5),
                    );
                }
            }
        });
}

/// y_p against y_w for one path: samples marked, the unmeasured part dashed (the paper's
/// first figure).
pub fn tracking_plot_ui(
    ui: &mut egui::Ui,
    sim: &SimulationReport,
    height: f32,
    out: &mut SeriesSink,
) {
    let max = budget(ui);
    let Some(path) = sim.observer.displayed.first() else {
        ui.label("no displayed path");
        return;
    };
    time_plot("tracking_plot", height).show(ui, |pu| {
        let p = path.y_p.first().map_or(0, Vec::len);
        for i in 0..p {
            let suffix = if p > 1 {
                format!(" [{i}]")
            } else {
                String::new()
            };
            let yw = component_series(&sim.time, &path.y_w, i);
            pu.line(
                line("tracking", format!("y_w (reference){suffix}"), yw, max, out)
                    .color(EXACT)
                    .width(2.0),
            );
            let yp = component_series(&sim.time, &path.y_p, i);
            pu.line(
                line(
                    "tracking",
                    format!("y_p, not measured{suffix}"),
                    yp,
                    max,
                    out,
                )
                .color(MEAN)
                .style(LineStyle::Dashed { length: 6.0 }),
            );
            let samples: Vec<[f64; 2]> = path
                .jumps
                .iter()
                .map(|j| [j.time, j.measured_y_p[i]])
                .collect();
            out.add("tracking", format!("y_p(t_k) sampled{suffix}"), || {
                samples.clone()
            });
            pu.points(
                Points::new(
                    format!("y_p(t_k) sampled{suffix}"),
                    PlotPoints::from(samples),
                )
                .color(SAMPLE)
                .radius(3.5)
                .shape(MarkerShape::Circle)
                .filled(true),
            );
        }
    });
}

/// u and the plant states of one path.
pub fn input_states_plot_ui(
    ui: &mut egui::Ui,
    sim: &SimulationReport,
    height: f32,
    out: &mut SeriesSink,
) {
    let max = budget(ui);
    let Some(path) = sim.observer.displayed.first() else {
        return;
    };
    time_plot("input_plot", height).show(ui, |pu| {
        for i in 0..path.u.first().map_or(0, Vec::len) {
            let pts = component_series(&sim.time, &path.u, i);
            pu.line(line("input_states", format!("u[{i}]"), pts, max, out).width(2.0));
        }
        for i in 0..path.x_p.first().map_or(0, Vec::len) {
            let pts = component_series(&sim.time, &path.x_p, i);
            pu.line(line("input_states", format!("x_p[{i}]"), pts, max, out).width(1.0));
        }
    });
}

/// Decade grid lines for a log10 axis, with minor lines at 2..9.
fn decades(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    let mut marks = Vec::new();
    let (first, last) = (lo.floor() as i32, hi.ceil() as i32);
    if last - first > 60 {
        return marks;
    }
    for d in first..=last {
        marks.push(GridMark {
            value: d as f64,
            step_size: 1.0,
        });
        if last - first < 12 {
            for k in 2..=9 {
                marks.push(GridMark {
                    value: d as f64 + (k as f64).log10(),
                    step_size: 0.1,
                });
            }
        }
    }
    marks
}

fn log_points(time: &[f64], ys: &[f64]) -> Vec<[f64; 2]> {
    time.iter()
        .zip(ys)
        .filter(|(_, y)| **y > 0.0 && y.is_finite())
        .map(|(t, y)| [*t, y.log10()])
        .collect()
}

/// E‖χ̃‖² on a log axis: Monte-Carlo, exact, and the LMI certificate bound.
pub fn second_moment_plot_ui(
    ui: &mut egui::Ui,
    sim: &SimulationReport,
    height: f32,
    out: &mut SeriesSink,
) {
    let max = budget(ui);
    let record = |name: &str, ys: &[f64], out: &mut SeriesSink| {
        out.add("second_moment", name.to_string(), || {
            sim.time.iter().zip(ys).map(|(t, y)| [*t, *y]).collect()
        });
        decimate(&log_points(&sim.time, ys), max)
    };
    let mc = sim
        .ms_chi_tilde_mc
        .as_ref()
        .map(|v| record("E‖χ̃‖² Monte-Carlo", v, out));
    let exact = sim
        .ms_chi_tilde_exact
        .as_ref()
        .map(|v| record("E‖χ̃‖² exact", v, out));
    let bound = sim
        .certificate_bound
        .as_ref()
        .map(|v| record("certificate cond(P)e^{−γt}‖χ̃(0)‖²", v, out));
    time_plot("second_moment_plot", height)
        .y_axis_label("E‖χ̃‖² (log)")
        .y_grid_spacer(decades)
        .y_axis_formatter(|m, _| {
            if m.step_size >= 1.0 {
                format!("1e{}", m.value.round() as i32)
            } else {
                String::new()
            }
        })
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
            if let Some(pts) = mc {
                pu.line(Line::new("E‖χ̃‖² Monte-Carlo", PlotPoints::from(pts)).color(MEAN));
            }
            if let Some(pts) = exact {
                pu.line(
                    Line::new("E‖χ̃‖² exact", PlotPoints::from(pts))
                        .color(EXACT)
                        .width(2.0),
                );
            }
            if let Some(pts) = bound {
                pu.line(
                    Line::new("LMI certificate bound", PlotPoints::from(pts))
                        .color(BOUND)
                        .style(LineStyle::Dashed { length: 8.0 }),
                );
            }
        });
}

/// Inter-sample gaps, with the exponential density λ e^{−λx} the theory assumes.
pub fn gaps_plot_ui(ui: &mut egui::Ui, sim: &SimulationReport, height: f32, out: &mut SeriesSink) {
    let g = &sim.gap_histogram;
    let bars: Vec<Bar> = g
        .counts
        .iter()
        .enumerate()
        .map(|(k, c)| Bar::new((k as f64 + 0.5) * g.bin_width, *c as f64).width(g.bin_width * 0.95))
        .collect();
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
    Plot::new("gaps_plot")
        .legend(Legend::default())
        .height(height)
        .x_axis_label("gap [s]")
        .y_axis_label("count")
        .show(ui, |pu| {
            pu.bar_chart(BarChart::new("inter-sample gaps", bars).color(MEAN));
            pu.line(
                Line::new(format!("λ e^(−λx), λ = {rate}"), PlotPoints::from(density)).color(EXACT),
            );
        });
}

/// The λ(γ) curve: LMI minimum λ, the bound every design obeys, the current (γ, λ), and the
/// exact rate of each curve design.
pub fn curve_plot_ui(
    ui: &mut egui::Ui,
    curve: &CurveReport,
    current: (f64, f64),
    height: f32,
    out: &mut SeriesSink,
) {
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
    out.add("curve", "LMI minimum λ", || lmi.clone());
    out.add("curve", "bound for every design", || bound.clone());
    out.add("curve", "exact rate of each design", || exact.clone());
    Plot::new("curve_plot")
        .legend(Legend::default())
        .height(height)
        .x_axis_label("γ (mean-square decay rate) [1/s]")
        .y_axis_label("λ [1/s]")
        .show(ui, |pu| {
            pu.line(
                Line::new("LMI minimum λ(γ)", PlotPoints::from(lmi.clone()))
                    .color(MEAN)
                    .width(2.0),
            );
            pu.points(
                Points::new("LMI points", PlotPoints::from(lmi))
                    .color(MEAN)
                    .radius(2.5),
            );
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
                    .color(EXACT)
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
