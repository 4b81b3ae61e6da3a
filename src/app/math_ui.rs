//! Help → The mathematics: the project's math document (docs/math.md, compiled in) rendered
//! with egui_commonmark, so the equations travel with the app — offline, in the browser too.

/// The document, as in the repository.
pub const MATH_MD: &str = include_str!("../../docs/math.md");

/// The window and its renderer's cache.
#[derive(Default)]
pub struct MathWindow {
    cache: egui_commonmark::CommonMarkCache,
}

impl MathWindow {
    /// Draws the window; false once the user closed it.
    pub fn show(&mut self, ctx: &egui::Context) -> bool {
        let mut open = true;
        let screen = ctx.content_rect();
        egui::Window::new("The mathematics (docs/math.md)")
            .id(egui::Id::unique("math-window"))
            .open(&mut open)
            .default_pos([screen.left() + screen.width() * 0.12, screen.top() + 40.0])
            .default_size([
                (screen.width() * 0.76).clamp(300.0, 1300.0),
                (screen.height() * 0.8).clamp(300.0, 1000.0),
            ])
            .constrain_to(
                screen
                    .shrink2(egui::vec2(0.0, 14.0))
                    .translate(egui::vec2(0.0, 14.0)),
            )
            .max_width((screen.width() - 16.0).max(200.0))
            .vscroll(false)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("math-scroll")
                    .auto_shrink([false, false])
                    .show(ui, |ui| {
                        egui_commonmark::CommonMarkViewer::new().show(ui, &mut self.cache, MATH_MD);
                    });
            });
        open
    }
}
