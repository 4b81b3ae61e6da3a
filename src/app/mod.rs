//! Application state and the top-level frame.

/// All state of the app window.
#[derive(Default)]
pub struct SporadicApp {}

impl SporadicApp {
    pub fn new(_cc: &eframe::CreationContext<'_>) -> Self {
        Self::default()
    }
}

impl eframe::App for SporadicApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Sporadic");
            ui.label(format!(
                "Output regulation under Poisson sampling — core {}",
                sporadic_core::VERSION
            ));
        });
    }
}
