//! The welcome card of a first visit: what the system is, in two sentences, and where to go.
//! Dismissed once, it stays closed (Help → Welcome reopens it).

use super::commands::Command;

/// `loaded`: the name of the scenario that was loaded and run.
pub fn welcome_ui(ctx: &egui::Context, loaded: &str, commands: &mut Vec<Command>) {
    let width = (ctx.content_rect().width() - 32.0).clamp(240.0, 460.0);
    let mut open = true;
    egui::Window::new("Welcome")
        .id(egui::Id::unique("welcome"))
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .default_width(width)
        .min_width(width)
        .max_width(width)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.heading("Sporadic");
            ui.add(
                egui::Label::new(
                    "A plant must track a reference although its output is measured only at \
                     random instants — a Poisson process of rate λ. Between samples a hybrid \
                     observer predicts the output and resets at each sample; LMI (23) of the \
                     paper chooses its gains (Q, W) so the estimation error decays in mean \
                     square at rate γ.",
                )
                .wrap(),
            );
            ui.add_space(4.0);
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!(
                        "{loaded} is loaded and has been run: the plots show its Monte-Carlo \
                         paths next to the exact mean. On a projector, A+ in the menu bar (or \
                         Ctrl +) enlarges everything."
                    ))
                    .small(),
                )
                .wrap(),
            );
            ui.add_space(8.0);
            ui.horizontal_wrapped(|ui| {
                if ui
                    .button(egui::RichText::new("Take the tour").strong())
                    .on_hover_text("eight steps through the paper's story, each computed live")
                    .clicked()
                {
                    commands.push(Command::StartTour);
                }
                if ui
                    .button("Edit the matrices")
                    .on_hover_text("the editor: plant, exosystem, λ and γ")
                    .clicked()
                {
                    commands.push(Command::EditMatrices);
                }
                if ui.button("Close").clicked() {
                    commands.push(Command::ShowWelcome(false));
                }
            });
        });
    if !open {
        commands.push(Command::ShowWelcome(false));
    }
}
