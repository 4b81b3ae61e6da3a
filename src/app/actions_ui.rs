//! The actions panel: one button per computation (with its key), Run all, live mode and the
//! curve's γ range. It only returns commands; the app runs them after the frame is drawn.

use super::commands::{Action, Command};
use super::settings::Settings;

/// What the panel needs to know to draw itself.
pub struct ActionsView {
    pub valid: bool,
    pub has_observer: bool,
    pub busy: bool,
}

pub fn actions_ui(
    ui: &mut egui::Ui,
    view: &ActionsView,
    settings: &mut Settings,
    commands: &mut Vec<Command>,
) {
    ui.push_id("actions", |ui| {
        ui.horizontal_wrapped(|ui| {
            let run_all = ui
                .add(egui::Button::new(egui::RichText::new("▶ Run all").strong()))
                .on_hover_text(
                    "Check, then Verify the given (Q, W) or Synthesize one, then a Monte-Carlo \
                     with the settings below [R]",
                );
            if run_all.clicked() {
                commands.push(Command::RunAll);
            }
            for action in Action::BUTTONS {
                let enabled = action != Action::Verify || view.has_observer;
                let hover = match action.key() {
                    Some(k) => format!("{} [{}]", action.help(), k.symbol_or_name()),
                    None => action.help().to_string(),
                };
                let hover = if enabled {
                    hover
                } else {
                    format!("{hover} — needs a given observer (Q, W)")
                };
                if ui
                    .add_enabled(enabled, egui::Button::new(action.label()))
                    .on_hover_text(hover)
                    .on_disabled_hover_text("needs a given observer (Q, W) in the scenario")
                    .clicked()
                {
                    commands.push(Command::Run(action));
                }
            }
            if view.busy
                && ui
                    .button("Cancel")
                    .on_hover_text("stop the running job [Esc]")
                    .clicked()
            {
                commands.push(Command::Cancel);
            }
        });
        // Always one line, so typing an error does not push the editor down.
        let line = if view.valid {
            egui::RichText::new("jobs run on the scenario below")
                .small()
                .weak()
        } else {
            egui::RichText::new("the scenario has errors: jobs run on the last valid one")
                .small()
                .color(egui::Color32::from_rgb(170, 110, 0))
        };
        ui.add(egui::Label::new(line).truncate());
        ui.horizontal_wrapped(|ui| {
            let live = ui.checkbox(&mut settings.live, "live").on_hover_text(
                "while λ or γ moves: re-synthesize and run a small Monte-Carlo (the plots follow)",
            );
            ui.add(
                egui::DragValue::new(&mut settings.live_paths)
                    .range(4..=2000)
                    .suffix(" paths"),
            )
            .on_hover_text("paths of each live step")
            .labelled_by(live.id);
        });
        ui.horizontal_wrapped(|ui| {
            let name = ui
                .label("curve γ ∈")
                .on_hover_text("the γ range and number of points of the λ(γ) curve");
            ui.add(
                egui::DragValue::new(&mut settings.curve_from)
                    .speed(0.005)
                    .range(1e-4..=100.0),
            )
            .labelled_by(name.id);
            ui.add(
                egui::DragValue::new(&mut settings.curve_to)
                    .speed(0.005)
                    .range(1e-4..=100.0),
            )
            .labelled_by(name.id);
            ui.add(
                egui::DragValue::new(&mut settings.curve_points)
                    .range(1..=400)
                    .suffix(" pts"),
            )
            .labelled_by(name.id);
            ui.checkbox(&mut settings.curve_optimized, "exact-optimal")
                .on_hover_text("also find, per γ, the smallest λ at which an observer optimized for the exact rate reaches γ (slower): how conservative the LMI is");
        });
    });
}
