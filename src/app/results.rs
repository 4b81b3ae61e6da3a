//! The results panel: the assumption report, the regulator's matrices (copyable as JSON,
//! MATLAB and NumPy text), Q and W with the certified γ next to the exact rate, the solver's
//! diagnostics, and a verdict for a given design.

use egui::{Color32, RichText};
use sporadic_core::job::{CheckReport, VerifyReport};
use sporadic_core::scenario::Rows;
use sporadic_core::synthesis::{CurveReport, MaxDecayReport, MinRateReport, SynthesisReport};

use super::matrix_text::{to_matlab, to_numpy};

/// What the jobs have produced so far.
#[derive(Default)]
pub struct Results {
    pub check: Option<CheckReport>,
    pub synthesis: Option<SynthesisReport>,
    pub max_decay: Option<MaxDecayReport>,
    pub min_rate: Option<MinRateReport>,
    pub curve: Option<CurveReport>,
    pub verify: Option<VerifyReport>,
    pub simulation: Option<sporadic_core::SimulationReport>,
}

const GOOD: Color32 = Color32::from_rgb(40, 150, 60);
const BAD: Color32 = Color32::from_rgb(200, 50, 40);
const WARN: Color32 = Color32::from_rgb(200, 140, 20);

/// A matrix with copy buttons for its three text forms.
pub fn matrix_ui(ui: &mut egui::Ui, name: &str, m: &Rows) {
    ui.horizontal(|ui| {
        ui.monospace(format!("{name} ="));
        let text = to_matlab(m);
        let shown = if text.len() > 90 {
            format!(
                "{}…",
                &text[..text.char_indices().nth(88).map_or(text.len(), |c| c.0)]
            )
        } else {
            text.clone()
        };
        ui.monospace(shown).on_hover_text(&text);
        if ui
            .small_button("MATLAB")
            .on_hover_text("copy as MATLAB text")
            .clicked()
        {
            ui.ctx().copy_text(format!("{name} = {text};"));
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

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{x:.4}"))
}

pub fn results_ui(ui: &mut egui::Ui, r: &Results) {
    if let Some(c) = &r.check {
        egui::CollapsingHeader::new("Assumptions and regulator")
            .default_open(true)
            .show(ui, |ui| check_ui(ui, c));
    }
    if let Some(v) = &r.verify {
        egui::CollapsingHeader::new("Verification of the given design")
            .default_open(true)
            .show(ui, |ui| {
                let color = if v.mean_square_stable { GOOD } else { BAD };
                ui.label(RichText::new(&v.verdict).color(color).strong());
                ui.label(format!(
                    "exact mean-square rate of χ̃: {:.4}; full loop: {:.4}; mean rate: {:.4}",
                    v.ms_decay_rate, v.full_loop_ms_decay_rate, v.mean_decay_rate
                ));
                ui.label(format!(
                    "β = decay of 𝔄_c: {:.4}; best any (Q, W) can do at λ = {}: {:.4}",
                    v.extended_closed_loop_decay, v.sampling_rate, v.best_possible_ms_decay_rate
                ));
            });
    }
    if let Some(s) = &r.synthesis {
        egui::CollapsingHeader::new("Synthesis (LMI 23)")
            .default_open(true)
            .show(ui, |ui| synthesis_ui(ui, s, "at the requested (λ, γ)"));
    }
    if let Some(m) = &r.max_decay {
        egui::CollapsingHeader::new("Largest γ at λ")
            .default_open(true)
            .show(ui, |ui| {
                ui.label(format!(
                    "γ_max(λ = {}) = {}  (no design exceeds {:.4})",
                    m.design.sampling_rate,
                    fmt_opt(m.decay_rate_max),
                    m.necessary_decay_rate
                ));
                ui.label(format!(
                    "{} certified bisection steps of {}",
                    m.steps.iter().filter(|s| s.certified).count(),
                    m.steps.len()
                ));
                synthesis_ui(ui, &m.design, "at γ_max");
            });
    }
    if let Some(m) = &r.min_rate {
        egui::CollapsingHeader::new("Smallest λ for γ")
            .default_open(true)
            .show(ui, |ui| {
                ui.label(format!(
                    "λ_min(γ = {}) = {}  (every design needs ≥ {:.4}); method: {}",
                    m.design.decay_rate,
                    fmt_opt(m.sampling_rate_min),
                    m.necessary_sampling_rate,
                    m.method
                ));
                synthesis_ui(ui, &m.design, "at λ_min");
            });
    }
    if let Some(c) = &r.curve {
        egui::CollapsingHeader::new("λ(γ) curve")
            .default_open(false)
            .show(ui, |ui| {
                egui::Grid::new("curve_table").striped(true).show(ui, |ui| {
                    for h in ["γ", "λ_min (LMI)", "exact rate", "bound", "solves"] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for p in &c.points {
                        ui.label(format!("{:.4}", p.decay_rate));
                        ui.label(fmt_opt(p.sampling_rate_min));
                        ui.label(fmt_opt(p.ms_decay_rate));
                        ui.label(format!("{:.4}", p.necessary_sampling_rate));
                        ui.label(p.solves.to_string());
                        ui.end_row();
                    }
                });
            });
    }
    if let Some(s) = &r.simulation {
        egui::CollapsingHeader::new("Monte-Carlo")
            .default_open(true)
            .show(ui, |ui| {
                ui.label(format!(
                    "{} paths, seed {}, process {}{}; observer {} (exact mean-square rate {:.4})",
                    s.paths,
                    s.seed,
                    s.process.name(),
                    if s.outside_theory {
                        " — outside the theory"
                    } else {
                        ""
                    },
                    s.observer_source,
                    s.ms_decay_rate
                ));
                ui.label(format!(
                    "longest inter-sample gap {:.2} s over {} gaps (mean {:.3} s)",
                    s.max_gap,
                    s.gap_histogram.samples,
                    s.gap_histogram.mean_gap.unwrap_or(f64::NAN)
                ));
                for n in &s.notes {
                    ui.label(RichText::new(n).italics());
                }
            });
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
            ui.label(&a.detail);
        });
    }
    let d = &c.dimensions;
    ui.label(format!(
        "n_p = {}, m = {}, p = {}, q = {}, n_ζ = {}, n_z = {}, n = {}",
        d.n_p,
        d.m,
        d.p,
        d.q,
        d.n_zeta.map_or("—".into(), |x| x.to_string()),
        d.n_z.map_or("—".into(), |x| x.to_string()),
        d.n.map_or("—".into(), |x| x.to_string())
    ));
    if let Some(e) = &c.design_error {
        ui.colored_label(BAD, e);
    }
    if let Some(beta) = c.extended_closed_loop_decay {
        let color = if beta > 0.0 { GOOD } else { BAD };
        ui.colored_label(color, format!("𝔄_c {} with decay β = {beta:.4}", if beta > 0.0 { "Hurwitz" } else { "NOT Hurwitz" }))
            .on_hover_text("𝔄_c = 𝔄 + 𝔅_c H2: the extended closed loop with continuous measurement; must be Hurwitz (Property 2)");
    }
    if let Some(a) = c.extended_abscissa {
        ui.label(format!(
            "max Re eig 𝔄 = {a:.4}: every observer needs λ ≥ γ + {:.4}",
            2.0 * a
        ));
    }
    if let Some(re) = &c.regulator_equations {
        ui.label(format!(
            "regulator equations: residual {:.1e}, {}",
            re.residual,
            if re.unique {
                "unique"
            } else {
                "least-norm (not unique)"
            }
        ));
        matrix_ui(ui, "X_p", &re.x_p);
        matrix_ui(ui, "R", &re.steady_state_input);
    }
    if let Some(d) = &c.design {
        ui.separator();
        ui.label(format!(
            "internal model ({}), minimal polynomial coefficients {:?}",
            if d.internal_model_automatic {
                "automatic"
            } else {
                "given"
            },
            d.minimal_polynomial
        ));
        for (k, m) in &d.internal_model {
            matrix_ui(ui, k, m);
        }
        ui.label(format!(
            "stabilizer ({}): decay of A + B C_ζ {:.4}, of A − B_ζ C {:.4}",
            if d.stabilizer_automatic {
                "shifted LQR"
            } else {
                "given"
            },
            d.control_decay,
            d.estimation_decay
        ));
        for (k, m) in &d.stabilizer {
            matrix_ui(ui, &format!("{k}_ζ"), m);
        }
        if let Some(p1) = &d.property1 {
            ui.label(format!(
                "Property 1: ‖H1 X_M − F_p‖ = {:.1e}, ‖Z S − G1 Z‖ = {:.1e}",
                p1.output_residual, p1.internal_model_residual
            ));
        }
    }
}

fn synthesis_ui(ui: &mut egui::Ui, s: &SynthesisReport, what: &str) {
    if s.feasible {
        let verified = if s.verified {
            RichText::new("verified by the exact rate").color(GOOD)
        } else {
            RichText::new("NOT confirmed by the exact rate").color(BAD)
        };
        ui.horizontal_wrapped(|ui| {
            ui.label(
                RichText::new(format!(
                    "feasible {what}: λ = {}, γ = {} certified",
                    s.sampling_rate, s.decay_rate
                ))
                .color(GOOD)
                .strong(),
            );
            ui.label(format!(
                "→ exact mean-square rate {} (full loop {})",
                fmt_opt(s.ms_decay_rate),
                fmt_opt(s.full_loop_ms_decay_rate)
            ));
            ui.label(verified);
        });
    } else {
        ui.colored_label(
            BAD,
            format!(
                "infeasible {what}: λ = {}, γ = {} (no certified point)",
                s.sampling_rate, s.decay_rate
            ),
        );
    }
    if let Some(q) = &s.q {
        matrix_ui(ui, "Q", q);
    }
    if let Some(w) = &s.w {
        matrix_ui(ui, "W", w);
    }
    if let Some(c) = &s.certificate {
        ui.label(format!(
            "certificate: max eig LMI = {:.3e} (≤ −ε/2 = {:.1e}), eig P ∈ [{:.3}, {:.3e}], cond(P) = {:.3e}",
            c.lmi_max_eigenvalue,
            -0.5 * s.margin,
            c.p_min_eigenvalue,
            c.p_max_eigenvalue,
            c.condition_number.unwrap_or(f64::NAN)
        ));
    }
    let sv = &s.solver;
    ui.label(
        RichText::new(format!(
            "{} {}: {} in {} iterations, residuals {:.1e} / {:.1e}, {:.2} ms",
            sv.solver,
            sv.solver_version,
            sv.status,
            sv.iterations,
            sv.primal_residual.unwrap_or(f64::NAN),
            sv.dual_residual.unwrap_or(f64::NAN),
            sv.solve_time * 1e3
        ))
        .small(),
    )
    .on_hover_text(&s.normalization);
}
