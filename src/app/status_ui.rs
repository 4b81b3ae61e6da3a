//! The status line: the running job with its progress and Cancel, what waits after it, the
//! last error (until dismissed) or message, and whether the worker is up.

use super::Status;
use super::commands::Command;
use super::jobs::Jobs;

pub const ERROR: egui::Color32 = egui::Color32::from_rgb(200, 40, 30);

/// `stale`: some result on screen was computed before the scenario's last change.
pub fn status_ui(
    ui: &mut egui::Ui,
    jobs: &Jobs,
    status: &Status,
    stale: bool,
    commands: &mut Vec<Command>,
) {
    ui.horizontal_wrapped(|ui| {
        if let Some(r) = jobs.running() {
            // The label beside the bar, not in it: a long label would run under the spinner.
            ui.label(&r.ticket.label).on_hover_text(&r.message);
            ui.add(
                egui::ProgressBar::new(r.progress)
                    .desired_width(120.0)
                    .show_percentage()
                    .animate(true),
            )
            .on_hover_text(&r.message);
            if ui.button("Cancel").on_hover_text("[Esc]").clicked() {
                commands.push(Command::Cancel);
            }
            if let Some(q) = jobs.queued() {
                ui.label(format!("next: {}", q.label));
            }
        }
        if let Some(e) = &status.error {
            ui.add(
                egui::Label::new(egui::RichText::new(format!("error: {e}")).color(ERROR)).wrap(),
            );
            if ui.small_button("dismiss").clicked() {
                commands.push(Command::DismissError);
            }
        } else if jobs.running().is_none() {
            if stale && jobs.queued().is_none() {
                ui.label(
                    egui::RichText::new(
                        "the scenario changed since these results: ▶ Run all (R) updates them",
                    )
                    .color(egui::Color32::from_rgb(170, 110, 0)),
                );
                if ui.small_button("▶ Run all").clicked() {
                    commands.push(Command::RunAll);
                }
            } else if let Some(m) = &status.message {
                ui.add(egui::Label::new(m).wrap());
            } else if !jobs.ready() {
                ui.label("starting the worker…");
            } else {
                ui.label("ready");
            }
        } else if let Some(m) = &status.message
            && m.contains("will run after")
        {
            ui.add(egui::Label::new(m).wrap());
        }
    });
}
