//! The menu bar: File, Edit, Run, Presets, View, Help, each entry with its keyboard shortcut,
//! and a zoom control a lecturer finds without a menu. It only returns commands.

use super::commands::{Action, Command, shortcuts};
use super::presets;
use super::settings::Theme;

/// What the menus need to know.
pub struct MenuView {
    pub can_undo: bool,
    pub can_redo: bool,
    pub has_observer: bool,
    pub busy: bool,
    pub theme: Theme,
    pub narrow: bool,
}

fn entry(ui: &mut egui::Ui, label: &str, shortcut: Option<String>, enabled: bool) -> bool {
    let mut b = egui::Button::new(label);
    if let Some(s) = shortcut {
        b = b.shortcut_text(s);
    }
    let clicked = ui.add_enabled(enabled, b).clicked();
    if clicked {
        ui.close();
    }
    clicked
}

fn file_menu(ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    let ctx = ui.ctx().clone();
    if entry(
        ui,
        "Open scenario…",
        Some(ctx.format_shortcut(&shortcuts::OPEN)),
        true,
    ) {
        commands.push(Command::OpenFile);
    }
    if entry(ui, "Save scenario…", None, true) {
        commands.push(Command::SaveScenario);
    }
    if entry(ui, "Copy share link", None, true) {
        commands.push(Command::CopyShareLink);
    }
    ui.separator();
    if entry(ui, "Export plotted series (CSV)…", None, true) {
        commands.push(Command::ExportPlottedSeries);
    }
    if entry(
        ui,
        "Export the Monte-Carlo at full resolution (CSV)…",
        None,
        true,
    ) {
        commands.push(Command::ExportSimulation);
    }
    if entry(ui, "Save screenshot (PNG)…", None, true) {
        commands.push(Command::Screenshot);
    }
}

fn edit_menu(ui: &mut egui::Ui, view: &MenuView, commands: &mut Vec<Command>) {
    let ctx = ui.ctx().clone();
    if entry(
        ui,
        "Undo",
        Some(ctx.format_shortcut(&shortcuts::UNDO)),
        view.can_undo,
    ) {
        commands.push(Command::Undo);
    }
    if entry(
        ui,
        "Redo",
        Some(ctx.format_shortcut(&shortcuts::REDO)),
        view.can_redo,
    ) {
        commands.push(Command::Redo);
    }
}

fn run_menu(ui: &mut egui::Ui, view: &MenuView, commands: &mut Vec<Command>) {
    let ctx = ui.ctx().clone();
    if entry(
        ui,
        "Run all",
        Some(ctx.format_shortcut(&shortcuts::RUN_ALL)),
        true,
    ) {
        commands.push(Command::RunAll);
    }
    ui.separator();
    for action in Action::BUTTONS {
        let enabled = action != Action::Verify || view.has_observer;
        let key = action.key().map(|k| k.symbol_or_name().to_string());
        if entry(ui, action.label(), key, enabled) {
            commands.push(Command::Run(action));
        }
    }
    ui.separator();
    if entry(
        ui,
        "Cancel",
        Some(ctx.format_shortcut(&shortcuts::CANCEL)),
        view.busy,
    ) {
        commands.push(Command::Cancel);
    }
}

fn presets_menu(ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    for (key, title) in presets::LIST {
        if entry(ui, title, None, true) {
            commands.push(Command::LoadPreset(key));
        }
    }
}

fn view_menu(ui: &mut egui::Ui, view: &MenuView, commands: &mut Vec<Command>) {
    for theme in [Theme::Light, Theme::Dark, Theme::System] {
        if ui
            .add(egui::Button::selectable(view.theme == theme, theme.label()))
            .clicked()
        {
            commands.push(Command::SetTheme(theme));
            ui.close();
        }
    }
    ui.separator();
    egui::gui_zoom::zoom_menu_buttons(ui);
    ui.separator();
    if entry(ui, "Reset layout", None, true) {
        commands.push(Command::ResetLayout);
    }
}

fn help_menu(ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    if entry(ui, "Take the tour", None, true) {
        commands.push(Command::StartTour);
    }
    if entry(ui, "The mathematics (docs/math.md)…", None, true) {
        commands.push(Command::ShowMath(true));
    }
    ui.separator();
    if entry(ui, "Welcome…", None, true) {
        commands.push(Command::ShowWelcome(true));
    }
    if entry(ui, "Keyboard shortcuts…", None, true) {
        commands.push(Command::ShowShortcuts(true));
    }
}

/// The menu bar; on a phone the six menus fold into one so the bar fits.
pub fn menu_ui(ui: &mut egui::Ui, view: &MenuView, commands: &mut Vec<Command>) {
    egui::MenuBar::new().ui(ui, |ui| {
        let all = |ui: &mut egui::Ui, commands: &mut Vec<Command>| {
            ui.menu_button("File", |ui| file_menu(ui, commands));
            ui.menu_button("Edit", |ui| edit_menu(ui, view, commands));
            ui.menu_button("Run", |ui| run_menu(ui, view, commands));
            ui.menu_button("Presets", |ui| presets_menu(ui, commands));
            ui.menu_button("View", |ui| view_menu(ui, view, commands));
            ui.menu_button("Help", |ui| help_menu(ui, commands));
        };
        if view.narrow {
            ui.menu_button("Menu", |ui| all(ui, commands));
        } else {
            all(ui, commands);
        }
        zoom_control_ui(ui);
        if !view.narrow {
            ui.separator();
            ui.label(
                egui::RichText::new("Sporadic — output regulation under Poisson sampling").strong(),
            );
        }
    });
}

/// − 100 % + : the zoom, always visible (a projector needs it before anyone finds a menu).
fn zoom_control_ui(ui: &mut egui::Ui) {
    ui.separator();
    let ctx = ui.ctx().clone();
    if ui
        .small_button("A−")
        .on_hover_text(format!(
            "smaller text ({})",
            ctx.format_shortcut(&egui::gui_zoom::kb_shortcuts::ZOOM_OUT)
        ))
        .clicked()
    {
        egui::gui_zoom::zoom_out(&ctx);
    }
    let percent = (ctx.zoom_factor() * 100.0).round();
    if ui
        .small_button(format!("{percent} %"))
        .on_hover_text("reset the zoom")
        .clicked()
    {
        ctx.set_zoom_factor(1.0);
    }
    if ui
        .small_button("A+")
        .on_hover_text(format!(
            "larger text ({})",
            ctx.format_shortcut(&egui::gui_zoom::kb_shortcuts::ZOOM_IN)
        ))
        .clicked()
    {
        egui::gui_zoom::zoom_in(&ctx);
    }
}

/// The keyboard shortcuts, for Help → Keyboard shortcuts.
pub fn shortcuts_ui(ui: &mut egui::Ui) {
    let ctx = ui.ctx().clone();
    egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
        let mut row = |keys: String, what: &str| {
            ui.monospace(keys);
            ui.label(what);
            ui.end_row();
        };
        row(ctx.format_shortcut(&shortcuts::RUN_ALL), "Run all");
        for action in Action::BUTTONS {
            if let Some(k) = action.key() {
                row(k.symbol_or_name().to_string(), action.label());
            }
        }
        row(
            ctx.format_shortcut(&shortcuts::CANCEL),
            "Cancel the running job",
        );
        row(ctx.format_shortcut(&shortcuts::UNDO), "Undo");
        row(ctx.format_shortcut(&shortcuts::REDO), "Redo");
        row(ctx.format_shortcut(&shortcuts::OPEN), "Open a scenario");
        row(
            ctx.format_shortcut(&egui::gui_zoom::kb_shortcuts::ZOOM_IN),
            "Zoom in",
        );
        row(
            ctx.format_shortcut(&egui::gui_zoom::kb_shortcuts::ZOOM_OUT),
            "Zoom out",
        );
    });
    ui.label(egui::RichText::new("single keys act when no text field has the keyboard").small());
}
