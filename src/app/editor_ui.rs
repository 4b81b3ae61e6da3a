//! The scenario editor panel: dimensions, every matrix as MATLAB/NumPy text with an optional
//! grid, λ and γ as slider and number, the regulator and observer choices, the Monte-Carlo
//! settings. Errors are shown next to the field they concern; nothing here computes.

use egui::{Color32, RichText};
use sporadic_core::scenario::{
    Baseline, ProcessKind, ProcessSpec, Scenario, SimulationSpec, SynthesisSpec,
};

use super::editor::{
    Dims, Editor, OBSERVER_FIELDS, PLANT_FIELDS, REGULATOR_FIELDS, VECTOR_FIELDS, dims_of,
    get_matrix,
};
use super::matrix_text::to_matlab;

/// What each symbol means, for tooltips (the glossary's line).
pub fn symbol_help(key: &str) -> &'static str {
    super::glossary::help(key)
}

/// The symbol shown beside a field: the paper's (A_ζ, not a second "A").
fn display_name(key: &str) -> &str {
    match key {
        "stabilizer.A" => "A_ζ",
        "stabilizer.B" => "B_ζ",
        "stabilizer.C" => "C_ζ",
        "stabilizer.D" => "D_ζ",
        "simulation.initial.x_p" => "x_p(0)",
        "simulation.initial.w" => "w(0)",
        other => other.rsplit('.').next().unwrap_or(other),
    }
}

/// Width of the symbol column left of each matrix field.
const SYMBOL_WIDTH: f32 = 44.0;

fn focus_request_id() -> egui::Id {
    egui::Id::unique("sporadic-focus-request")
}

/// Puts the keyboard in the matrix field `key` when it is next drawn.
pub fn request_focus(ctx: &egui::Context, key: &str) {
    ctx.data_mut(|d| d.insert_temp(focus_request_id(), key.to_string()));
}

/// Whether the grid of `key` is open (transient UI state under an id of its own, the same
/// wherever the field is drawn).
fn grid_open_id(key: &str) -> egui::Id {
    egui::Id::unique(("sporadic-grid-open", key))
}

/// One matrix as text, with its symbol, a ▸ to open it as a grid, and its error below.
///
/// Everything is drawn inside `push_id(key)` with a salted text id, so the widget ids of a
/// field never depend on what is drawn above it (an error banner appearing must not move the
/// keyboard focus to another field), and the text field takes exactly the width left of the
/// button (a width computed from `available_width()` plus a button overflowed the panel,
/// which then grew on every frame).
fn matrix_field_ui(ui: &mut egui::Ui, editor: &mut Editor, key: &str, now: f64) {
    let Some(text) = editor.text(key).cloned() else {
        return;
    };
    let label = display_name(key).to_string();
    let open_id = grid_open_id(key);
    ui.push_id(("field", key), |ui| {
        let mut buffer = text.clone();
        ui.horizontal(|ui| {
            ui.add_sized(
                [SYMBOL_WIDTH, ui.spacing().interact_size.y],
                egui::Label::new(RichText::new(label).monospace()),
            )
            .on_hover_text(symbol_help(key));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let mut open = ui.data(|d| d.get_temp::<bool>(open_id).unwrap_or(false));
                let toggle = ui
                    .small_button(if open { "▾" } else { "▸" })
                    .on_hover_text(if open {
                        "close the grid"
                    } else {
                        "edit as a grid"
                    });
                toggle.widget_info(|| {
                    egui::WidgetInfo::labeled(egui::Role::Button, true, format!("grid {key}"))
                });
                if toggle.clicked() {
                    open = !open;
                    ui.data_mut(|d| d.insert_temp(open_id, open));
                }
                let response = ui
                    .add(
                        egui::TextEdit::singleline(&mut buffer)
                            .id_salt(("matrix", key))
                            .char_limit(super::editor::MAX_FIELD_CHARS)
                            .desired_width(f32::INFINITY)
                            .font(egui::TextStyle::Monospace)
                            .hint_text(key),
                    )
                    .on_hover_text(format!(
                        "{}\nMATLAB `[a b; c d]` or NumPy `[[a, b], [c, d]]`",
                        symbol_help(key)
                    ));
                if ui
                    .data(|d| d.get_temp::<String>(focus_request_id()))
                    .as_deref()
                    == Some(key)
                {
                    ui.data_mut(|d| d.remove::<String>(focus_request_id()));
                    response.request_focus();
                    response.scroll_to_me(Some(egui::Align::Center));
                }
                // The accessible name is the field's path (`plant.C`), which is also what the
                // core's messages call it.
                response.widget_info(|| egui::WidgetInfo {
                    label: Some(key.to_string()),
                    ..egui::WidgetInfo::text_edit(true, &text, &buffer, key)
                });
            });
        });
        if buffer != text {
            editor.edit_text(key, buffer, now);
        }
        if let Some(e) = editor.error_for(key) {
            ui.add(egui::Label::new(RichText::new(e).color(ERROR).small()).wrap());
        }
        if ui.data(|d| d.get_temp::<bool>(open_id).unwrap_or(false)) {
            grid_ui(ui, editor, key, now);
        }
    });
}

const ERROR: Color32 = Color32::from_rgb(200, 40, 30);
const NOTICE: Color32 = Color32::from_rgb(170, 110, 0);

/// The matrix as a grid of numbers; + / − change the dimension the matrix's rows or columns
/// stand for, so every other matrix follows.
fn grid_ui(ui: &mut egui::Ui, editor: &mut Editor, key: &str, now: f64) {
    let Some(m) = get_matrix(&editor.scenario, key).cloned() else {
        return;
    };
    let mut changed = m.clone();
    ui.label(egui::RichText::new(format!("{key} entries")).small());
    egui::Grid::new(("cells", key))
        .spacing([2.0, 2.0])
        .show(ui, |ui| {
            for (i, row) in changed.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    let cell = format!("{key}[{}, {}]", i + 1, j + 1);
                    let r = ui
                        .add(egui::DragValue::new(v).speed(0.01).max_decimals(6))
                        .on_hover_text(&cell);
                    r.widget_info(|| {
                        egui::WidgetInfo::labeled(egui::Role::SpinButton, true, &cell)
                    });
                }
                ui.end_row();
            }
        });
    if changed != m {
        editor.edit_text(key, to_matlab(&changed), now);
    }
    let d = dims_of(&editor.scenario);
    // Which dimension the rows and columns of this matrix are.
    let (row_dim, col_dim) = match key {
        "plant.A" => (Some('n'), Some('n')),
        "plant.B" => (Some('n'), Some('m')),
        "plant.E" => (Some('n'), Some('q')),
        "plant.C" => (Some('p'), Some('n')),
        "plant.F" => (Some('p'), Some('q')),
        "exosystem.S" => (Some('q'), Some('q')),
        _ => (None, None),
    };
    let bump = |dim: char, delta: i32| -> Dims {
        let add = |x: usize| (x as i32 + delta).max(1) as usize;
        match dim {
            'n' => Dims {
                n_p: add(d.n_p),
                ..d
            },
            'm' => Dims { m: add(d.m), ..d },
            'p' => Dims { p: add(d.p), ..d },
            _ => Dims { q: add(d.q), ..d },
        }
    };
    ui.horizontal(|ui| {
        for (what, dim) in [("row", row_dim), ("column", col_dim)] {
            if let Some(dim) = dim {
                if ui.small_button(format!("+ {what}")).clicked() {
                    editor.set_dims(bump(dim, 1), now);
                }
                if ui.small_button(format!("− {what}")).clicked() {
                    editor.set_dims(bump(dim, -1), now);
                }
            }
        }
    });
}

/// The bounds of the λ slider [1/s]: two decades over the slider's width, so a 40 px drag
/// moves λ by less than a factor of 3 even in a narrow panel (the number box takes any value).
pub const LAMBDA_SLIDER: std::ops::RangeInclusive<f64> = 0.2..=20.0;
/// The bounds of the γ slider [1/s].
pub const GAMMA_SLIDER: std::ops::RangeInclusive<f64> = 0.01..=2.0;

/// λ or γ: a logarithmic slider as wide as the panel allows and an exact number that commits
/// on Enter; returns whether the value changed.
fn rate_ui(
    ui: &mut egui::Ui,
    label: &str,
    help: &str,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
) -> bool {
    ui.push_id(("rate", label), |ui| {
        ui.horizontal(|ui| {
            let name = ui
                .add_sized(
                    [SYMBOL_WIDTH, ui.spacing().interact_size.y],
                    egui::Label::new(label),
                )
                .on_hover_text(help);
            let number_width = 70.0;
            ui.spacing_mut().slider_width =
                (ui.available_width() - number_width - 2.0 * ui.spacing().item_spacing.x)
                    .clamp(80.0, 420.0);
            let slider = ui
                .add(
                    egui::Slider::new(value, range)
                        .logarithmic(true)
                        .clamping(egui::SliderClamping::Edits)
                        .show_value(false),
                )
                .on_hover_text(help)
                .labelled_by(name.id);
            let number = ui
                .add_sized(
                    [number_width, ui.spacing().interact_size.y],
                    // Any positive value the core takes; the core's limits refuse the rest
                    // with a message (a silent clamp would change the user's number).
                    egui::DragValue::new(value)
                        .speed(0.01)
                        .range(1e-12..=1e12)
                        .clamp_existing_to_range(false)
                        .max_decimals(6)
                        .update_while_editing(false),
                )
                .on_hover_text(help)
                .labelled_by(name.id);
            slider.changed() || number.changed()
        })
        .inner
    })
    .inner
}

/// The whole editor panel. Returns whether λ or γ changed (live mode follows them).
pub fn editor_ui(ui: &mut egui::Ui, editor: &mut Editor, now: f64) -> bool {
    let mut rates_changed = false;
    if let Some(n) = editor.notice.clone() {
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(n).color(NOTICE));
            if ui.small_button("ok").clicked() {
                editor.notice = None;
            }
        });
    }
    let mut name = editor.scenario.name.clone().unwrap_or_default();
    ui.horizontal(|ui| {
        ui.label("name");
        if ui
            .add(
                egui::TextEdit::singleline(&mut name)
                    .id_salt("scenario-name")
                    .desired_width(f32::INFINITY)
                    .hint_text("scenario name"),
            )
            .changed()
        {
            editor.modify("name", now, |s| s.name = Some(name.clone()));
        }
    });

    ui.heading("Sampling and decay");
    let mut lambda = editor.scenario.sampling.rate;
    if rate_ui(ui, "λ", symbol_help("lambda"), &mut lambda, LAMBDA_SLIDER) {
        editor.modify("lambda", now, |s| s.sampling.rate = lambda);
        rates_changed = true;
    }
    let syn = editor.scenario.synthesis.clone().unwrap_or(SynthesisSpec {
        decay_rate: Some(0.1),
        margin: 1e-3,
    });
    let mut gamma = syn.decay_rate.unwrap_or(0.1);
    if rate_ui(ui, "γ", symbol_help("gamma"), &mut gamma, GAMMA_SLIDER) {
        editor.modify("gamma", now, |s| {
            s.synthesis = Some(SynthesisSpec {
                decay_rate: Some(gamma),
                margin: syn.margin,
            })
        });
        rates_changed = true;
    }
    let mut margin = syn.margin;
    let changed = ui
        .push_id("margin", |ui| {
            ui.horizontal(|ui| {
                let name = ui
                    .add_sized(
                        [SYMBOL_WIDTH, ui.spacing().interact_size.y],
                        egui::Label::new("ε"),
                    )
                    .on_hover_text(symbol_help("epsilon"));
                ui.add(
                    egui::DragValue::new(&mut margin)
                        .speed(1e-4)
                        .range(0.0..=1.0)
                        .max_decimals(6)
                        .update_while_editing(false),
                )
                .on_hover_text(symbol_help("epsilon"))
                .labelled_by(name.id)
                .changed()
            })
            .inner
        })
        .inner;
    if changed {
        editor.modify("margin", now, |s| {
            let decay_rate = s
                .synthesis
                .as_ref()
                .and_then(|x| x.decay_rate)
                .or(Some(gamma));
            s.synthesis = Some(SynthesisSpec { decay_rate, margin });
        });
    }
    if let Some(e) = editor
        .error_for("sampling.rate")
        .or_else(|| editor.error_for("synthesis.decay_rate"))
        .or_else(|| editor.error_for("synthesis.margin"))
    {
        ui.add(egui::Label::new(RichText::new(e).color(ERROR)).wrap());
    }

    ui.heading("Plant and exosystem");
    let d = dims_of(&editor.scenario);
    let mut nd = d;
    ui.push_id("dims", |ui| {
        ui.horizontal_wrapped(|ui| {
            for (label, v, help) in [
                ("n_p", &mut nd.n_p, "plant states"),
                ("m", &mut nd.m, "inputs"),
                ("p", &mut nd.p, "regulated outputs"),
                ("q", &mut nd.q, "exosystem states"),
            ] {
                let name = ui.label(label).on_hover_text(help);
                ui.add(egui::DragValue::new(v).range(1..=12))
                    .on_hover_text(help)
                    .labelled_by(name.id);
            }
        });
    });
    if nd != d {
        editor.set_dims(nd, now);
    }
    for key in PLANT_FIELDS.iter().chain(["exosystem.S"].iter()) {
        matrix_field_ui(ui, editor, key, now);
    }

    ui.heading("Regulator");
    ui.push_id("regulator", |ui| {
        let given = editor.scenario.internal_model.is_some();
        let mut automatic = !given;
        ui.horizontal(|ui| {
            ui.radio_value(&mut automatic, false, "given").on_hover_text("internal model and stabilizer as in the scenario (e.g. the paper's printed ones)");
            ui.radio_value(&mut automatic, true, "automatic").on_hover_text("internal model from S's minimal polynomial; stabilizer by shifted LQR with the decays below");
        });
        if automatic == given {
            editor.set_automatic_regulator(automatic, now);
        }
        if automatic {
            let ds = editor.scenario.design.clone().unwrap_or_default();
            let (mut bc, mut bo) = (ds.control_decay, ds.estimation_decay);
            let c1 = ui
                .horizontal(|ui| {
                    let name = ui
                        .label("β_c")
                        .on_hover_text("decay placed for A + B C_ζ (control), on ‖x‖");
                    ui.add(
                        egui::DragValue::new(&mut bc)
                            .speed(0.01)
                            .range(0.001..=100.0),
                    )
                    .labelled_by(name.id)
                })
                .inner
                .changed();
            let c2 = ui
                .horizontal(|ui| {
                    let name = ui
                        .label("β_o")
                        .on_hover_text("decay placed for A − B_ζ C (estimation), on ‖x‖");
                    ui.add(
                        egui::DragValue::new(&mut bo)
                            .speed(0.01)
                            .range(0.001..=100.0),
                    )
                    .labelled_by(name.id)
                })
                .inner
                .changed();
            if c1 || c2 {
                editor.modify("design", now, |s| {
                    let mut ds = s.design.clone().unwrap_or_default();
                    ds.control_decay = bc;
                    ds.estimation_decay = bo;
                    s.design = Some(ds);
                });
            }
        } else {
            for key in REGULATOR_FIELDS {
                matrix_field_ui(ui, editor, key, now);
            }
        }
    });
    ui.heading("Observer");
    ui.push_id("observer", |ui| {
        if editor.scenario.observer.is_some() {
            ui.label(
                "given (Q, W): Verify checks it, Monte-Carlo uses it; Synthesize computes a new one",
            );
            for key in OBSERVER_FIELDS {
                matrix_field_ui(ui, editor, key, now);
            }
            if ui.button("use a synthesized observer instead").clicked() {
                editor.clear_observer(now);
            }
        } else {
            ui.label("synthesized from LMI (23) at (λ, γ)");
        }
    });
    ui.heading("Monte-Carlo");
    ui.push_id("simulation", |ui| {
        simulation_ui(ui, editor, now);
        for key in VECTOR_FIELDS {
            matrix_field_ui(ui, editor, key, now);
        }
    });
    if let Some(e) = editor.unplaced_error() {
        ui.add(egui::Label::new(RichText::new(e).color(ERROR)).wrap());
    }
    rates_changed
}

fn simulation_ui(ui: &mut egui::Ui, editor: &mut Editor, now: f64) {
    let mut sim: SimulationSpec = editor.scenario.simulation.clone().unwrap_or_default();
    let before = sim.clone();
    egui::Grid::new("sim_settings").num_columns(2).show(ui, |ui| {
        let n = ui.label("paths");
        ui.add(egui::DragValue::new(&mut sim.paths).range(1..=100_000)).labelled_by(n.id);
        ui.end_row();
        let n = ui.label("horizon [s]");
        ui.add(egui::DragValue::new(&mut sim.horizon).speed(0.5).range(0.01..=10_000.0)).labelled_by(n.id);
        ui.end_row();
        let n = ui.label("step h [s]");
        ui.add(egui::DragValue::new(&mut sim.step).speed(0.001).range(1e-4..=1.0).max_decimals(4)).labelled_by(n.id);
        ui.end_row();
        let n = ui.label("seed");
        ui.add(egui::DragValue::new(&mut sim.seed)).labelled_by(n.id);
        ui.end_row();
        ui.label("sampling").on_hover_text("Poisson is the theory; the others (same mean 1/λ) are robustness studies outside it");
        egui::ComboBox::new("process", "process").selected_text(format!("{:?}", sim.process.kind).to_lowercase()).show_ui(ui, |ui| {
            for k in [ProcessKind::Poisson, ProcessKind::Periodic, ProcessKind::Uniform, ProcessKind::Erlang, ProcessKind::Pareto] {
                let shape = match k {
                    ProcessKind::Erlang => Some(3.0),
                    ProcessKind::Pareto => Some(2.5),
                    _ => None,
                };
                if ui.selectable_label(sim.process.kind == k, format!("{k:?}").to_lowercase()).clicked() {
                    sim.process = ProcessSpec { kind: k, shape };
                }
            }
        });
        ui.end_row();
        if let Some(shape) = sim.process.shape.as_mut() {
            let n = ui.label(if sim.process.kind == ProcessKind::Erlang { "k" } else { "α" });
            ui.add(egui::DragValue::new(shape).speed(0.1).range(1.0..=1000.0)).labelled_by(n.id);
            ui.end_row();
        }
        ui.label("baseline").on_hover_text("run the same regulator fed by a zero-order hold of the last sample, on the same sampling sequences");
        let mut zoh = sim.baseline == Baseline::Zoh;
        ui.checkbox(&mut zoh, "zero-order hold");
        sim.baseline = if zoh { Baseline::Zoh } else { Baseline::None };
        ui.end_row();
        let n = ui.label("noise σ").on_hover_text("standard deviation of white noise on each sampled y_p (beyond the paper)");
        let mut noise = sim.measurement_noise.unwrap_or(0.0);
        ui.add(egui::DragValue::new(&mut noise).speed(0.001).range(0.0..=100.0)).labelled_by(n.id);
        sim.measurement_noise = (noise > 0.0).then_some(noise);
        ui.end_row();
    });
    if sim != before {
        editor.modify("simulation", now, |s: &mut Scenario| {
            s.simulation = Some(sim)
        });
    }
    for key in [
        "simulation.horizon",
        "simulation.paths",
        "simulation.step",
        "simulation.process.shape",
    ] {
        if let Some(e) = editor.error_for(key) {
            ui.add(egui::Label::new(RichText::new(e).color(ERROR)).wrap());
        }
    }
}
