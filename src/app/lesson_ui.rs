//! The lesson card above the pages: the step's title and text with its numbers filled from
//! the results computed in the step, Back / Next (also PageUp / PageDown, what a presenter's
//! remote sends) and End. It returns commands; the app enters steps.

use egui::RichText;

use super::commands::Command;
use super::lesson::{Lesson, fill};

/// A lesson being followed.
#[derive(Clone, Debug)]
pub struct LessonState {
    pub lesson: Lesson,
    pub step: usize,
    /// [`super::results::Results::generation`] when the step was entered: its numbers come
    /// only from answers stored after.
    pub since: u64,
    /// Scroll to what the step points at on the next frame.
    pub scroll_pending: bool,
}

impl LessonState {
    pub fn current(&self) -> &super::lesson::Step {
        &self.lesson.steps[self.step]
    }
}

const CARD: egui::Color32 = egui::Color32::from_rgb(255, 248, 225);
const CARD_DARK: egui::Color32 = egui::Color32::from_rgb(60, 52, 30);

/// Draws the card; returns the step's text as shown (and whether every number is in).
pub fn lesson_ui(
    ui: &mut egui::Ui,
    state: &LessonState,
    text: &(String, bool),
    busy: bool,
    max_height: f32,
    commands: &mut Vec<Command>,
) {
    let step = state.current();
    let n = state.lesson.steps.len();
    let fill_color = if ui.visuals().dark_mode {
        CARD_DARK
    } else {
        CARD
    };
    egui::Frame::group(ui.style()).fill(fill_color).show(ui, |ui| {
        ui.set_width(ui.available_width());
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(state.step > 0, egui::Button::new("◀ Back"))
                .on_hover_text("the previous step [PageUp or ←]")
                .clicked()
            {
                commands.push(Command::LessonGo(state.step - 1));
            }
            if ui
                .add_enabled(state.step + 1 < n, egui::Button::new("Next ▶"))
                .on_hover_text("the next step [PageDown or →]")
                .clicked()
            {
                commands.push(Command::LessonGo(state.step + 1));
            }
            if ui.button("End").on_hover_text("leave the lesson").clicked() {
                commands.push(Command::LessonEnd);
            }
            ui.add(egui::Label::new(RichText::new(&state.lesson.title).small()).wrap());
        });
        ui.add(
            egui::Label::new(
                RichText::new(format!("Step {} of {n}: {}", state.step + 1, step.title)).heading(),
            )
            .wrap(),
        );
        egui::ScrollArea::vertical()
            .id_salt("lesson-text")
            .max_height(max_height)
            .show(ui, |ui| {
                ui.add(egui::Label::new(&text.0).wrap());
            });
        if !text.1 {
            ui.horizontal(|ui| {
                if busy {
                    ui.spinner();
                }
                ui.label(
                    RichText::new(if busy {
                        "computing this step's numbers…"
                    } else {
                        "some numbers of this step are missing: its computation stopped (see the status line)"
                    })
                    .small(),
                );
            });
        } else if let Some(target) = &step.look_at {
            ui.label(
                RichText::new(format!("→ look at the framed {}", target_name(target))).small(),
            );
        }
    });
}

fn target_name(target: &str) -> &str {
    match target {
        "plot:e_p" => "plot of e_p",
        "plot:observer" => "plot of e_p and its estimate ê_p",
        "plot:tracking" => "plot of y_p against y_w",
        "plot:second_moment" => "plot of E‖χ̃‖²",
        "plot:gaps" => "histogram of the gaps",
        "plot:input_states" => "plot of u and the states",
        "plot:curve" => "λ(γ) curve",
        "verdict" => "verdict",
        "diagram" => "block diagram",
        "results" => "results",
        other => other,
    }
}

/// The card's text: the step's placeholders filled.
pub fn step_text(
    state: &LessonState,
    results: &super::results::Results,
    editor: &super::editor::Editor,
) -> (String, bool) {
    fill(
        &state.current().text,
        results,
        &editor.last_valid,
        editor.revision(),
        state.since,
    )
}
