//! The two result pages.
//!
//! - Plots: a verdict strip on the observer the plots use (its exact rate, red when it is not
//!   mean-square stable, with the preset's note on why), then the Monte-Carlo plots and the
//!   λ(γ) curve.
//! - Results: the assumption report, the regulator's matrices (copyable as JSON, MATLAB and
//!   NumPy text), Q and W with the certified γ next to the exact rate, the solver's
//!   diagnostics, and a verdict for a given design.
//!
//! Every answer carries the editor revision it was computed on; one computed on an earlier
//! scenario is marked stale with what it was computed for. Numbers show four significant
//! digits; hovering shows all of them and clicking copies them.

use egui::{Color32, RichText};
use sporadic_core::job::{CheckReport, VerifyReport};
use sporadic_core::scenario::Rows;
use sporadic_core::synthesis::SynthesisReport;

use super::commands::Command;
use super::diagram::{Block, Signals};
use super::diagram_ui::diagram_ui;
use super::editor::Editor;
use super::format::{number_ui, short, short_opt};
use super::glossary;
use super::layout::LayoutProbe;
use super::matrix_text::{to_matlab, to_numpy};
use super::plots::{self, PlotCtx};
use super::presets;
use super::results::{Results, Stamped};

pub const GOOD: Color32 = Color32::from_rgb(20, 130, 50);
pub const BAD: Color32 = Color32::from_rgb(200, 40, 30);
pub const WARN: Color32 = Color32::from_rgb(170, 110, 0);

/// `[a b; c d]` with four significant digits.
fn short_matrix(m: &Rows) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| r.iter().map(|v| short(*v)).collect::<Vec<_>>().join(" "))
        .collect();
    format!("[{}]", rows.join("; "))
}

/// A matrix shown with four digits per entry (wrapped), every digit on hover, and copy
/// buttons for its three full-precision text forms.
pub fn matrix_ui(ui: &mut egui::Ui, name: &str, m: &Rows) {
    ui.horizontal_wrapped(|ui| {
        let full = to_matlab(m);
        ui.add(
            egui::Label::new(RichText::new(format!("{name} = {}", short_matrix(m))).monospace())
                .wrap(),
        )
        .on_hover_text(&full);
        if ui
            .small_button("MATLAB")
            .on_hover_text("copy as MATLAB text")
            .clicked()
        {
            ui.ctx().copy_text(format!("{name} = {full};"));
        }
        if ui
            .small_button("NumPy")
            .on_hover_text("copy as NumPy text")
            .clicked()
        {
            ui.ctx().copy_text(format!("{name} = {}", to_numpy(m)));
        }
        if ui
            .small_button("JSON")
            .on_hover_text("copy as JSON rows")
            .clicked()
        {
            ui.ctx()
                .copy_text(serde_json::to_string(m).unwrap_or_default());
        }
    });
}

/// A wrapped line of text.
fn line(ui: &mut egui::Ui, text: impl Into<egui::WidgetText>) {
    ui.add(egui::Label::new(text).wrap());
}

/// A label and a number (four digits, hover for all, click to copy).
fn value(ui: &mut egui::Ui, label: &str, x: f64) {
    ui.label(label);
    number_ui(ui, x);
}

/// "stale" marking of an answer computed on another revision.
fn stale_note<T>(ui: &mut egui::Ui, answer: &Stamped<T>, revision: u64) -> bool {
    let stale = answer.revision != revision;
    if stale {
        line(
            ui,
            RichText::new(format!(
                "⚠ stale: these are the results of the {} on the scenario before your last change; press ▶ Run all (R) to update",
                answer.label
            ))
            .color(WARN),
        );
    }
    stale
}

fn section<T>(
    ui: &mut egui::Ui,
    title: &str,
    answer: &Stamped<T>,
    revision: u64,
    open: bool,
    body: impl FnOnce(&mut egui::Ui, &T),
) {
    let stale = answer.revision != revision;
    let title = if stale {
        format!("{title} (stale)")
    } else {
        title.to_string()
    };
    egui::CollapsingHeader::new(title)
        .id_salt(("result", title_salt(&answer.label)))
        .default_open(open)
        .show(ui, |ui| {
            stale_note(ui, answer, revision);
            body(ui, &answer.report);
        });
}

fn title_salt(label: &str) -> String {
    label.split(' ').next().unwrap_or(label).to_string()
}

pub fn results_ui(ui: &mut egui::Ui, r: &Results, revision: u64, probe: &mut LayoutProbe) {
    let start = ui.cursor().min;
    if r.is_empty() {
        ui.label("Nothing computed yet: press ▶ Run all (R), or one of the actions.");
    }
    if let Some(c) = &r.check {
        section(ui, "Assumptions and regulator", c, revision, true, check_ui);
    }
    if let Some(v) = &r.verify {
        section(
            ui,
            "Verification of the given design",
            v,
            revision,
            true,
            verify_ui,
        );
    }
    if let Some(s) = &r.synthesis {
        section(ui, "Synthesis (LMI 23)", s, revision, true, |ui, s| {
            synthesis_ui(ui, s, "at the requested (λ, γ)")
        });
    }
    if let Some(m) = &r.max_decay {
        section(ui, "Largest γ at λ", m, revision, true, max_decay_ui);
    }
    if let Some(m) = &r.min_rate {
        section(ui, "Smallest λ for γ", m, revision, true, min_rate_ui);
    }
    if let Some(c) = &r.curve {
        section(ui, "λ(γ) curve", c, revision, false, curve_table_ui);
    }
    if let Some(o) = &r.optimize {
        section(
            ui,
            "Optimized observer (exact rate)",
            o,
            revision,
            true,
            optimize_ui,
        );
    }
    if let Some(rb) = &r.robustness {
        section(
            ui,
            "Robustness to λ and to the process",
            rb,
            revision,
            false,
            robustness_ui,
        );
    }
    if let Some(s) = &r.simulation {
        section(ui, "Monte-Carlo", s, revision, true, simulation_ui);
    }
    let end = ui.cursor().min;
    probe.record_scrolled(
        ui,
        "results",
        egui::Rect::from_min_max(start, egui::pos2(ui.max_rect().max.x, end.y)),
    );
}

fn optimize_ui(ui: &mut egui::Ui, o: &sporadic_core::job::OptimizeReport) {
    line(
        ui,
        format!(
            "at λ = {} under {} sampling, from the {} design",
            short(o.sampling_rate),
            o.process.name(),
            o.start
        ),
    );
    egui::Grid::new("optimize-table")
        .striped(true)
        .show(ui, |ui| {
            for h in ["", "LMI design", "optimized", "bound (no design exceeds)"] {
                ui.strong(h);
            }
            ui.end_row();
            ui.label("exact mean-square rate of χ̃")
                .on_hover_text(glossary::help("exact_rate"));
            number_ui(ui, o.lmi_ms_decay_rate);
            match o.ms_decay_rate {
                Some(r) => {
                    number_ui(ui, r);
                }
                None => {
                    ui.label(RichText::new("deadbeat").color(GOOD));
                }
            }
            ui.label(short_opt(o.necessary_decay_rate))
                .on_hover_text(glossary::help("necessary_rate"));
            ui.end_row();
            if let Some(f) = o.full_loop_ms_decay_rate {
                ui.label("full loop (optimized)");
                ui.label("");
                number_ui(ui, f);
                ui.label("");
                ui.end_row();
            }
        });
    if let (Some(r), true) = (o.ms_decay_rate, o.lmi_ms_decay_rate > 0.0) {
        line(
            ui,
            format!(
                "the LMI design reaches {:.0} % of the optimized rate{}",
                100.0 * o.lmi_ms_decay_rate / r,
                o.necessary_decay_rate.map_or(String::new(), |b| format!(
                    "; the optimum is {:.0} % of the bound",
                    100.0 * r / b
                ))
            ),
        );
    }
    line(
        ui,
        RichText::new(format!(
            "{}: {} evaluations, stationarity {}, gain bound {}, {}; recomputed rate {}",
            o.method,
            o.evaluations,
            short(o.stationarity),
            short(o.gain_bound),
            super::format::seconds(o.time),
            short_opt(o.verified_ms_decay_rate)
        ))
        .small(),
    );
    matrix_ui(ui, "Q", &o.q);
    matrix_ui(ui, "W", &o.w);
    for n in &o.notes {
        line(ui, RichText::new(n).italics());
    }
}

fn verify_ui(ui: &mut egui::Ui, v: &VerifyReport) {
    let color = if v.mean_square_stable { GOOD } else { BAD };
    line(ui, RichText::new(&v.verdict).color(color).strong());
    ui.horizontal_wrapped(|ui| {
        value(ui, "exact mean-square rate of χ̃", v.ms_decay_rate);
        value(ui, "; full loop", v.full_loop_ms_decay_rate);
        value(ui, "; mean rate", v.mean_decay_rate);
    });
    ui.horizontal_wrapped(|ui| {
        value(ui, "β = decay of 𝔄_c", v.extended_closed_loop_decay);
        ui.label("(?)").on_hover_text(glossary::help("A_frak_c"));
        value(
            ui,
            &format!(
                "; the best any (Q, W) can do at λ = {}",
                short(v.sampling_rate)
            ),
            v.best_possible_ms_decay_rate,
        );
    });
    if !matches!(
        v.process,
        sporadic_core::scenario::SamplingProcess::Poisson { .. }
    ) {
        let color = if v.under_process.process_mean_square_stable {
            GOOD
        } else {
            BAD
        };
        line(
            ui,
            RichText::new(&v.under_process.process_verdict).color(color),
        );
    }
    for n in &v.notes {
        line(ui, RichText::new(n).italics());
    }
}

fn check_ui(ui: &mut egui::Ui, c: &CheckReport) {
    for a in &c.assumptions {
        let (mark, color) = match (a.holds, a.blocking) {
            (true, _) => ("✔", GOOD),
            (false, true) => ("✘", BAD),
            (false, false) => ("⚠", WARN),
        };
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(mark).color(color).strong());
            ui.strong(&a.name);
            ui.add(egui::Label::new(&a.detail).wrap());
        });
    }
    let d = &c.dimensions;
    let opt = |x: Option<usize>| x.map_or("—".into(), |x| x.to_string());
    line(
        ui,
        format!(
            "n_p = {}, m = {}, p = {}, q = {}, n_ζ = {}, n_z = {}, n = {}",
            d.n_p,
            d.m,
            d.p,
            d.q,
            opt(d.n_zeta),
            opt(d.n_z),
            opt(d.n)
        ),
    );
    if let Some(e) = &c.design_error {
        line(ui, RichText::new(e).color(BAD));
    }
    if let Some(beta) = c.extended_closed_loop_decay {
        let color = if beta > 0.0 { GOOD } else { BAD };
        ui.horizontal_wrapped(|ui| {
            ui.label(
                RichText::new(format!(
                    "𝔄_c {} with decay β =",
                    if beta > 0.0 { "Hurwitz" } else { "NOT Hurwitz" }
                ))
                .color(color),
            )
            .on_hover_text(
                "𝔄_c = 𝔄 + 𝔅_c H2: the extended closed loop with continuous measurement; \
                 must be Hurwitz (Property 2)",
            );
            number_ui(ui, beta);
        });
    }
    if let Some(a) = c.extended_abscissa {
        ui.horizontal_wrapped(|ui| {
            value(ui, "max Re eig 𝔄 =", a);
            ui.label("(?)").on_hover_text(glossary::help("A_frak"));
            ui.label(": every observer needs λ ≥ γ +");
            number_ui(ui, 2.0 * a);
        });
    }
    if let Some(b) = &c.lmi_rate_bound {
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "at γ = {}, LMI (23) needs λ >",
                short(b.decay_rate)
            ));
            number_ui(ui, b.sampling_rate);
            ui.label(if b.infimum {
                "(its infimum)"
            } else {
                "(from all the modes of 𝔄: a lower bound)"
            })
            .on_hover_text(
                "No certificate of LMI (23) exists at a smaller λ. For one output it is the \
                 LMI's exact infimum Σ (γ + 2 Re μ) over the eigenvalues μ of 𝔄 with \
                 γ + 2 Re μ > 0 (Example 1: 1.6 + 3γ, from 0.8 and ±i). For several outputs it \
                 is the smallest, over the weight R of the outputs, of the largest generalized \
                 eigenvalue of a Lyapunov problem on those modes, refuted just below by a \
                 checked certificate (two-output: 1 + 4γ); when that fails, the sum above \
                 divided by p. The λ_min the searches find lies just above it: the margin ε and \
                 P ⪰ I ask a little more (docs/math.md §7).",
            );
        });
    }
    if let Some(re) = &c.regulator_equations {
        line(
            ui,
            format!(
                "regulator equations: residual {}, {}",
                short(re.residual),
                if re.unique {
                    "unique"
                } else {
                    "least-norm (not unique)"
                }
            ),
        );
        matrix_ui(ui, "X_p", &re.x_p);
        matrix_ui(ui, "R", &re.steady_state_input);
    }
    if let Some(d) = &c.design {
        ui.separator();
        line(
            ui,
            format!(
                "internal model ({}), minimal polynomial coefficients [{}]",
                if d.internal_model_automatic {
                    "automatic"
                } else {
                    "given"
                },
                d.minimal_polynomial
                    .iter()
                    .map(|c| short(*c))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
        for (k, m) in &d.internal_model {
            matrix_ui(ui, k, m);
        }
        line(
            ui,
            format!(
                "stabilizer ({}): decay of A + B C_ζ {}, of A − B_ζ C {}",
                if d.stabilizer_automatic {
                    "shifted LQR"
                } else {
                    "given"
                },
                short(d.control_decay),
                short(d.estimation_decay)
            ),
        );
        for (k, m) in &d.stabilizer {
            matrix_ui(ui, &format!("{k}_ζ"), m);
        }
        if let Some(p1) = &d.property1 {
            line(
                ui,
                format!(
                    "Property 1: ‖H1 X_M − F_p‖ = {}, ‖Z S − G1 Z‖ = {}",
                    short(p1.output_residual),
                    short(p1.internal_model_residual)
                ),
            );
        }
    }
}

fn synthesis_ui(ui: &mut egui::Ui, s: &SynthesisReport, what: &str) {
    if s.feasible {
        ui.horizontal_wrapped(|ui| {
            ui.label(
                RichText::new(format!(
                    "feasible {what}: λ = {}, γ = {} certified",
                    short(s.sampling_rate),
                    short(s.decay_rate)
                ))
                .color(GOOD)
                .strong(),
            );
            ui.label("→ exact mean-square rate")
                .on_hover_text(glossary::help("exact_rate"));
            ui.label(short_opt(s.ms_decay_rate))
                .on_hover_text(s.ms_decay_rate.map_or("—".into(), super::format::full));
            ui.label(format!(
                "(full loop {})",
                short_opt(s.full_loop_ms_decay_rate)
            ));
            let verified = if s.verified {
                RichText::new("verified by the exact rate").color(GOOD)
            } else {
                RichText::new("NOT confirmed by the exact rate").color(BAD)
            };
            ui.label(verified);
        });
    } else {
        line(
            ui,
            RichText::new(format!(
                "infeasible {what}: λ = {}, γ = {} (no certified point)",
                short(s.sampling_rate),
                short(s.decay_rate)
            ))
            .color(BAD),
        );
    }
    if let Some(q) = &s.q {
        matrix_ui(ui, "Q", q);
    }
    if let Some(w) = &s.w {
        matrix_ui(ui, "W", w);
    }
    if let Some(c) = &s.certificate {
        ui.add(
            egui::Label::new(format!(
                "certificate: max eig LMI = {} (≤ −ε/2 = {}), eig P ∈ [{}, {}], cond(P) = {}",
                short(c.lmi_max_eigenvalue),
                short(-0.5 * s.margin),
                short(c.p_min_eigenvalue),
                short(c.p_max_eigenvalue),
                short_opt(c.condition_number)
            ))
            .wrap(),
        )
        .on_hover_text(format!(
            "{}\n{}",
            glossary::help("certified"),
            glossary::help("cond_P")
        ));
    }
    let sv = &s.solver;
    // The KKT factorization differs between the desktop (faer for the larger LMIs) and the
    // browser (QDLDL): ARCHITECTURE.md, "Determinism across targets".
    let factorization = sv
        .linear_solver
        .map(|f| format!(" ({f} LDL)"))
        .unwrap_or_default();
    ui.add(
        egui::Label::new(
            RichText::new(format!(
                "{} {}{factorization}: {} in {} iterations, residuals {} / {}, {}",
                sv.solver,
                sv.solver_version,
                sv.ending(),
                sv.iterations,
                short_opt(sv.primal_residual),
                short_opt(sv.dual_residual),
                super::format::seconds(sv.solve_time)
            ))
            .small(),
        )
        .wrap(),
    )
    .on_hover_text(&s.normalization);
}

/// The verdict on the observer the plots use: green with its exact rate when it is
/// mean-square stable, red with why when it is not (and the preset's note on the printed
/// design), so a Monte-Carlo of a broken design is never shown as if it were fine.
fn design_strip_ui(
    ui: &mut egui::Ui,
    results: &Results,
    editor: &Editor,
    preset: Option<&'static str>,
) {
    let revision = editor.revision();
    let fresh = |r: u64| r == revision;
    // The verdict on the given design, if one was verified on this scenario.
    if let Some(v) = results.verify.as_ref().filter(|v| fresh(v.revision)) {
        let color = if v.report.mean_square_stable {
            GOOD
        } else {
            BAD
        };
        let head = if v.report.mean_square_stable {
            "The given observer (Q, W) is mean-square stable"
        } else {
            "The given observer (Q, W) is NOT mean-square stable"
        };
        egui::Frame::group(ui.style()).show(ui, |ui| {
            line(ui, RichText::new(head).color(color).strong());
            line(ui, RichText::new(&v.report.verdict).color(color));
            if let Some(note) = preset
                .filter(|k| presets::observer_is_the_presets(k, &editor.last_valid))
                .and_then(presets::note)
            {
                line(
                    ui,
                    RichText::new(note).color(if v.report.mean_square_stable {
                        GOOD
                    } else {
                        BAD
                    }),
                );
            }
        });
        return;
    }
    if let Some(s) = results.synthesis.as_ref().filter(|s| fresh(s.revision)) {
        let r = &s.report;
        let (color, text) = if r.feasible && r.verified {
            (
                GOOD,
                format!(
                    "Observer synthesized at λ = {}, γ = {}: certified, and verified by its exact \
                     mean-square rate {} ≥ γ",
                    short(r.sampling_rate),
                    short(r.decay_rate),
                    short_opt(r.ms_decay_rate)
                ),
            )
        } else if r.feasible {
            (
                BAD,
                format!(
                    "The LMI returned a point at λ = {}, γ = {} but its exact rate {} does not \
                     confirm it: not shown as valid",
                    short(r.sampling_rate),
                    short(r.decay_rate),
                    short_opt(r.ms_decay_rate)
                ),
            )
        } else {
            (
                BAD,
                format!(
                    "No certified observer at λ = {}, γ = {}: raise λ or lower γ (Min λ finds the \
                     smallest λ)",
                    short(r.sampling_rate),
                    short(r.decay_rate)
                ),
            )
        };
        line(ui, RichText::new(text).color(color));
    }
}

/// What the plots page shows besides the results.
pub struct PlotsView<'a> {
    pub results: &'a Results,
    pub editor: &'a Editor,
    pub preset: Option<&'static str>,
    pub signals: &'a Signals,
    pub cursor: Option<f64>,
    pub playing: bool,
    pub selected: Option<Block>,
}

/// The play button and the time slider of the shared cursor.
pub fn timeline_ui(
    ui: &mut egui::Ui,
    view: &PlotsView<'_>,
    horizon: f64,
    commands: &mut Vec<Command>,
) {
    ui.horizontal_wrapped(|ui| {
        let label = if view.playing { "■ Pause" } else { "▶ Play" };
        if ui
            .button(label)
            .on_hover_text("animate the first path through time: every time plot and the block diagram follow [P]")
            .clicked()
        {
            commands.push(Command::Play(!view.playing));
        }
        let mut t = view.cursor.unwrap_or(0.0);
        let name = ui.label("t");
        ui.spacing_mut().slider_width = (ui.available_width() - 120.0).clamp(80.0, 500.0);
        let r = ui
            .add(
                egui::Slider::new(&mut t, 0.0..=horizon)
                    .show_value(false)
                    .clamping(egui::SliderClamping::Always),
            )
            .on_hover_text("the shared time cursor: drag to scrub, or hover any time plot")
            .labelled_by(name.id);
        if r.changed() {
            commands.push(Command::Scrub(t));
        }
        ui.label(match view.cursor {
            Some(t) => format!("{} s", short(t)),
            None => "hover or drag".into(),
        });
    });
}

/// The plots page.
pub fn plots_page_ui(
    ui: &mut egui::Ui,
    view: &PlotsView<'_>,
    pc: &mut PlotCtx<'_>,
    commands: &mut Vec<Command>,
) {
    let (results, editor) = (view.results, view.editor);
    let revision = editor.revision();
    let strip = ui
        .scope(|ui| design_strip_ui(ui, results, editor, view.preset))
        .response
        .rect;
    if strip.height() > 1.0 {
        pc.highlight(ui, "verdict", strip);
    }
    egui::CollapsingHeader::new(RichText::new("Block diagram (the paper's Figure 1)").strong())
        .id_salt("diagram")
        .default_open(true)
        .show(ui, |ui| {
            let rect = diagram_ui(ui, view.signals, view.selected, commands);
            pc.probe.record_scrolled(ui, "diagram", rect);
            pc.highlight(ui, "diagram", rect);
            if let Some(b) = view.selected {
                line(
                    ui,
                    RichText::new(format!("{}: {}", b.name(), b.explanation())).small(),
                );
            } else {
                line(
                    ui,
                    RichText::new("Click a block to see what it does and select its matrices.")
                        .small(),
                );
            }
        });
    if let Some(sim) = &results.simulation {
        stale_note(ui, sim, revision);
        let s = &sim.report;
        if s.ms_decay_rate < 0.0 {
            line(
                ui,
                RichText::new(format!(
                    "The observer used ({}) has exact mean-square rate {} < 0: E‖χ̃‖² grows, \
                     and so do these paths.",
                    s.observer_source,
                    short(s.ms_decay_rate)
                ))
                .color(BAD)
                .strong(),
            );
        }
        title(
            ui,
            "Regulated error e_p against t [s]: paths, Monte-Carlo mean and 5–95 % band, exact mean",
            glossary::help("e_p"),
        );
        plots::e_p_plot_ui(ui, s, pc);
        title(
            ui,
            if s.baseline.is_some() {
                "e_p and the estimates that drive the internal model, against t [s]: the hybrid observer's ê_p, and the zero-order hold's held sample"
            } else {
                "e_p and the hybrid observer's estimate ê_p for one path, against t [s]: the prediction between samples, the innovation at each sample"
            },
            glossary::help("e_p_hat"),
        );
        plots::observer_plot_ui(ui, s, pc);
        title(
            ui,
            "y_p against y_w for one path, t [s]: the samples as dots, the unmeasured part dashed",
            "the controller sees y_p only at the dots",
        );
        plots::tracking_plot_ui(ui, s, pc);
        title(
            ui,
            "Second moment of the estimation error E‖χ̃‖² (log) against t [s]: Monte-Carlo, exact, LMI bound",
            glossary::help("chi_tilde"),
        );
        plots::second_moment_plot_ui(ui, s, pc);
        let two_columns = ui.available_width() > 820.0;
        let half = |ui: &mut egui::Ui, pc: &mut PlotCtx<'_>, first: bool| {
            if first {
                title(
                    ui,
                    "Inter-sample gaps: count against the gap length [s]",
                    glossary::help("max_gap"),
                );
                plots::gaps_plot_ui(ui, s, pc);
            } else {
                title(
                    ui,
                    "Control input u and plant states of one path",
                    "u = C_ζ ζ + D_ζ u_G [eq:stab]",
                );
                plots::input_states_plot_ui(ui, s, pc);
            }
        };
        if two_columns {
            ui.columns(2, |cols| {
                let (a, b) = cols.split_at_mut(1);
                half(&mut a[0], pc, true);
                half(&mut b[0], pc, false);
            });
        } else {
            half(ui, pc, true);
            half(ui, pc, false);
        }
    } else {
        ui.add_space(20.0);
        line(
            ui,
            "Press ▶ Run all (R) or Monte-Carlo (M) to see the paths, or turn on live mode.",
        );
    }
    if let Some(sim) = &results.simulation
        && sim.report.exact_ms_e_p.is_some()
    {
        title(
            ui,
            "What measurement noise costs: E‖e_p‖² against t [s], Monte-Carlo and exact, and its limit",
            "docs/math.md §11: with noise σ at each sample the second moment of e_p tends to σ² κ, exactly",
        );
        plots::noise_plot_ui(ui, &sim.report, pc);
    }
    if let Some(rb) = &results.robustness {
        stale_note(ui, rb, revision);
        title(
            ui,
            "Robustness: the design's exact mean-square rate against the true mean rate λ [1/s] (log), per sampling process",
            "docs/math.md §13: a design made for one λ and Poisson sampling, evaluated exactly elsewhere; below 0 it is not mean-square stable",
        );
        plots::robustness_plot_ui(ui, &rb.report, pc);
    }
    if let Some(curve) = &results.curve {
        stale_note(ui, curve, revision);
        let s = &editor.last_valid;
        let current = (
            s.synthesis
                .as_ref()
                .and_then(|x| x.decay_rate)
                .unwrap_or(0.0),
            s.sampling.rate,
        );
        title(
            ui,
            "λ [1/s] against γ [1/s]: LMI minimum sampling rate, the bound for every design, the exact rate of each design",
            glossary::help("lambda_min"),
        );
        plots::curve_plot_ui(ui, &curve.report, current, pc);
    }
}

fn title(ui: &mut egui::Ui, text: &str, hover: &str) {
    let r = ui.add(egui::Label::new(RichText::new(text).strong()).wrap());
    if !hover.is_empty() {
        r.on_hover_text(hover);
    }
}

/// γ_max at λ, its bracket and the design there.
fn max_decay_ui(ui: &mut egui::Ui, m: &sporadic_core::MaxDecayReport) {
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("γ_max(λ = {}) =", short(m.design.sampling_rate)))
            .on_hover_text(glossary::help("gamma_max"));
        match m.decay_rate_max {
            Some(g) => {
                number_ui(ui, g);
            }
            None => {
                ui.label("none certified");
            }
        }
        ui.label("; no design exceeds");
        number_ui(ui, m.necessary_decay_rate);
    });
    if let Some([lo, hi]) = m.decay_rate_bracket {
        line(ui, format!("bracket [{}, {}]", short(lo), short(hi)));
    }
    if let Some(s) = &m.stopped {
        line(ui, RichText::new(s).color(WARN));
    }
    line(
        ui,
        format!(
            "{} certified bisection steps of {}",
            m.steps.iter().filter(|s| s.certified).count(),
            m.steps.len()
        ),
    );
    synthesis_ui(ui, &m.design, "at γ_max");
}

/// λ_min at γ, its bracket and the design there.
fn min_rate_ui(ui: &mut egui::Ui, m: &sporadic_core::MinRateReport) {
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("λ_min(γ = {}) =", short(m.design.decay_rate)))
            .on_hover_text(glossary::help("lambda_min"));
        match m.sampling_rate_min {
            Some(l) => {
                number_ui(ui, l);
            }
            None => {
                ui.label("none certified");
            }
        }
        ui.label("; every design needs at least")
            .on_hover_text(glossary::help("necessary_rate"));
        number_ui(ui, m.necessary_sampling_rate);
    });
    if let Some([lo, hi]) = m.sampling_rate_bracket {
        line(
            ui,
            format!(
                "bracket [{}, {}]; proven lower bound of the LMI {}; method: {}",
                short(lo),
                short(hi),
                short(m.sampling_rate_lower_bound),
                m.method
            ),
        );
    }
    if let Some(s) = &m.stopped {
        line(ui, RichText::new(s).color(WARN));
    }
    synthesis_ui(ui, &m.design, "at λ_min");
}

/// The λ(γ) curve as a table.
fn curve_table_ui(ui: &mut egui::Ui, c: &sporadic_core::CurveReport) {
    egui::Grid::new("curve_table").striped(true).show(ui, |ui| {
        for h in ["γ", "λ_min (LMI)", "exact rate", "bound", "solves"] {
            ui.strong(h);
        }
        ui.end_row();
        for p in &c.points {
            number_ui(ui, p.decay_rate);
            ui.label(short_opt(p.sampling_rate_min));
            ui.label(short_opt(p.ms_decay_rate));
            number_ui(ui, p.necessary_sampling_rate);
            ui.label(p.solves.to_string());
            ui.end_row();
        }
    });
}

/// Where a fixed design is mean-square stable, per process.
fn robustness_ui(ui: &mut egui::Ui, rb: &sporadic_core::job::RobustnessReport) {
    for range in &rb.ranges {
        line(
            ui,
            match (range.stable_from, range.stable_to) {
                (Some(a), Some(b)) => format!(
                    "{}: mean-square stable from λ = {} to {}{}",
                    range.process,
                    short(a),
                    short(b),
                    if range.interrupted {
                        " (with gaps)"
                    } else {
                        ""
                    }
                ),
                _ => format!("{}: not mean-square stable on the grid", range.process),
            },
        );
    }
    if let Some(p) = rb.points.iter().find(|p| p.process == "pareto") {
        line(ui, RichText::new(format!("pareto: {}", p.verdict)).small());
    }
}

/// The Monte-Carlo's settings, rates, the noise floor and its notes.
fn simulation_ui(ui: &mut egui::Ui, s: &sporadic_core::SimulationReport) {
    line(
        ui,
        format!(
            "{} paths over {} s (step {} s), seed {}, process {}{}; observer {}",
            s.paths,
            short(s.horizon),
            short(s.step),
            s.seed,
            s.process.name(),
            if s.outside_theory {
                " — outside the theory"
            } else {
                ""
            },
            s.observer_source,
        ),
    );
    ui.horizontal_wrapped(|ui| {
        value(
            ui,
            "exact mean-square rate of the observer",
            s.ms_decay_rate,
        );
        value(ui, "; longest inter-sample gap [s]", s.max_gap);
        ui.label(format!("over {} gaps", s.gap_histogram.samples));
    });
    if !matches!(
        s.process,
        sporadic_core::scenario::SamplingProcess::Poisson { .. }
    ) {
        let color = if s.under_process.process_mean_square_stable {
            GOOD
        } else {
            BAD
        };
        line(
            ui,
            RichText::new(&s.under_process.process_verdict).color(color),
        );
    }
    if let Some(st) = s.stationary_ms_e_p {
        ui.horizontal_wrapped(|ui| {
            value(ui, "noise floor lim E‖e_p‖² (exact)", st);
            if let Some(k) = s.noise_gain {
                value(ui, "; noise gain κ = floor/σ²", k);
            }
        });
    }
    for n in &s.notes {
        line(ui, RichText::new(n).italics());
    }
}
