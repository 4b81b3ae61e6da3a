//! Application state and the top-level frame: menu, editor panel, status bar, and the plots
//! and results in the centre. Jobs go to the [`Runner`]; nothing here computes.

pub mod editor;
pub mod editor_ui;
pub mod io;
pub mod matrix_text;
pub mod plots;
pub mod presets;
pub mod results;

use serde::{Deserialize, Serialize};
use sporadic_core::SimulationOverrides;
use sporadic_core::job::{Job, JobOutput};
use sporadic_core::scenario::Scenario;

use crate::runner::{Runner, RunnerEvent};
use editor::Editor;
use results::Results;

/// Settings that persist with the scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Re-run a quick design and Monte-Carlo whenever λ or γ moves.
    pub live: bool,
    pub live_paths: usize,
    pub curve_from: f64,
    pub curve_to: f64,
    pub curve_points: usize,
    pub tab: Tab,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            live: false,
            live_paths: 60,
            curve_from: 0.02,
            curve_to: 0.12,
            curve_points: 25,
            tab: Tab::Plots,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tab {
    Plots,
    Results,
}

/// What is saved across runs (eframe storage: a file natively, localStorage in the browser).
#[derive(Serialize, Deserialize)]
struct Persisted {
    scenario: Scenario,
    settings: Settings,
}

/// The job the app is waiting for, for the status bar.
struct Running {
    what: &'static str,
    progress: f32,
    message: String,
    live: bool,
}

/// Stages of the `#run=all` sequence the browser smoke test triggers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Smoke {
    Check,
    Synthesize,
    Simulate,
}

pub struct SporadicApp {
    editor: Editor,
    runner: Runner,
    results: Results,
    settings: Settings,
    running: Option<Running>,
    /// The last job's error, shown until the next job.
    error: Option<String>,
    message: Option<String>,
    files: io::FileInbox,
    /// λ or γ moved while a live job ran: run again when it finishes.
    live_dirty: bool,
    smoke: Option<Smoke>,
    /// Longest frame (CPU time) while a job ran, in ms.
    max_busy_frame_ms: f32,
    first_frame_done: bool,
    screenshot_requested: bool,
    shots: std::sync::mpsc::Receiver<std::sync::Arc<egui::ColorImage>>,
    shot_sender: std::sync::mpsc::Sender<std::sync::Arc<egui::ColorImage>>,
    /// A CSV export of the plotted series was asked for: collect them on the next frame.
    export_series: bool,
    /// Time spent in the last `ui` call (the app's own share of a frame), in ms.
    last_ui_ms: f32,
    /// Paths and horizon of the `run=all` Monte-Carlo.
    smoke_paths: usize,
    smoke_horizon: f64,
}

impl SporadicApp {
    /// The app with persisted state if any, else the paper's Example 1; a URL fragment (share
    /// link, `#preset=…&run=all`) wins over both.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let persisted: Option<Persisted> = cc
            .storage
            .and_then(|s| eframe::get_value(s, eframe::APP_KEY));
        let (scenario, settings) = match persisted {
            Some(p) if p.scenario.validate().is_ok() => (p.scenario, p.settings),
            _ => (presets::example1(), Settings::default()),
        };
        let mut app = Self::with_scenario(cc.egui_ctx.clone(), scenario, settings);
        if let Some(fragment) = io::current_fragment() {
            app.apply_fragment(&fragment);
        }
        app
    }

    /// The app on a given scenario (tests, and `new`).
    pub fn with_scenario(ctx: egui::Context, scenario: Scenario, settings: Settings) -> Self {
        install_symbol_fonts(&ctx);
        let (shot_sender, shots) = std::sync::mpsc::channel();
        Self {
            editor: Editor::new(scenario),
            runner: Runner::new(ctx),
            results: Results::default(),
            settings,
            running: None,
            error: None,
            message: None,
            files: Default::default(),
            live_dirty: false,
            smoke: None,
            max_busy_frame_ms: 0.0,
            first_frame_done: false,
            screenshot_requested: false,
            shots,
            shot_sender,
            export_series: false,
            last_ui_ms: 0.0,
            smoke_paths: 64,
            smoke_horizon: 10.0,
        }
    }

    /// Applies a fragment-style request (`preset=…&run=all`) given outside the URL, e.g. by
    /// the desktop binary's command line.
    pub fn with_fragment(mut self, fragment: Option<&str>) -> Self {
        if let Some(f) = fragment {
            self.apply_fragment(f);
        }
        self
    }

    fn apply_fragment(&mut self, fragment: &str) {
        let request = io::parse_fragment(fragment);
        let mut problem = None;
        if let Some(json) = request.scenario_json {
            match Scenario::from_json(&json) {
                Ok((s, _)) => self.editor.load(s),
                Err(e) => problem = Some(format!("share link: {e}")),
            }
        } else if request.has_scenario {
            problem =
                Some("share link: the scenario in the link is not valid base64url JSON".into());
        }
        if let Some(name) = request.preset {
            match presets::by_key(&name) {
                Some(s) => self.editor.load(s),
                None => problem = Some(format!("unknown preset {name:?}")),
            }
        }
        if let Some(p) = problem {
            if request.run_all {
                io::report_to_page("smoke", &format!("error: {p}"));
            }
            self.error = Some(p);
            return;
        }
        if request.run_all {
            self.smoke_paths = request.paths.unwrap_or(64);
            self.smoke_horizon = request.horizon.unwrap_or(10.0);
            self.smoke = Some(Smoke::Check);
            self.start(Action::Check);
        }
    }

    /// The editor's current scenario (tests).
    pub fn editor(&self) -> &Editor {
        &self.editor
    }

    /// The editor, to script edits (tests, embedding).
    pub fn editor_mut(&mut self) -> &mut Editor {
        &mut self.editor
    }

    /// The results so far (tests).
    pub fn results(&self) -> &Results {
        &self.results
    }

    /// The last job's error, if any (tests).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    pub fn is_busy(&self) -> bool {
        self.running.is_some()
    }

    /// Starts an action on the last valid scenario.
    pub fn start(&mut self, action: Action) {
        let s = self.editor.last_valid.clone();
        let gamma = s.synthesis.as_ref().and_then(|x| x.decay_rate);
        let (job, what) = match action {
            Action::Check => (Job::Check { scenario: s }, "check"),
            Action::Synthesize => {
                let mut s = s;
                s.observer = None;
                (
                    Job::Synthesize {
                        scenario: s,
                        sampling_rate: None,
                        decay_rate: gamma,
                    },
                    "synthesis",
                )
            }
            Action::MaxDecay => (
                Job::MaxDecay {
                    scenario: s,
                    sampling_rate: None,
                },
                "γ_max(λ)",
            ),
            Action::MinRate => (
                Job::MinRate {
                    scenario: s,
                    decay_rate: gamma.unwrap_or(0.1),
                },
                "λ_min(γ)",
            ),
            Action::Curve => (
                Job::Curve {
                    scenario: s,
                    decay_from: self.settings.curve_from,
                    decay_to: self.settings.curve_to,
                    points: self.settings.curve_points,
                    threads: None,
                },
                "λ(γ) curve",
            ),
            Action::Verify => (Job::Verify { scenario: s }, "verification"),
            Action::Simulate => (
                Job::Simulate {
                    scenario: s,
                    overrides: SimulationOverrides::default(),
                },
                "Monte-Carlo",
            ),
            Action::Live => {
                let overrides = SimulationOverrides {
                    paths: Some(self.settings.live_paths),
                    displayed_paths: Some(3),
                    ..Default::default()
                };
                (
                    Job::Simulate {
                        scenario: s,
                        overrides,
                    },
                    "live design + Monte-Carlo",
                )
            }
        };
        self.error = None;
        self.runner.submit(job);
        self.running = Some(Running {
            what,
            progress: 0.0,
            message: String::new(),
            live: action == Action::Live,
        });
    }

    fn cancel(&mut self) {
        self.runner.cancel();
        self.running = None;
        self.smoke = None;
        self.live_dirty = false;
        self.message = Some("cancelled".into());
    }

    fn handle_events(&mut self) {
        for event in self.runner.poll() {
            match event {
                RunnerEvent::Progress { progress, .. } => {
                    if let Some(r) = self.running.as_mut() {
                        r.progress = progress.fraction as f32;
                        r.message = progress.message;
                    }
                }
                RunnerEvent::Done { outcome, .. } => {
                    let live = self.running.as_ref().is_some_and(|r| r.live);
                    self.running = None;
                    match *outcome {
                        Ok(output) => {
                            self.store(output);
                            self.advance_smoke();
                        }
                        Err(e) => self.fail(format!("{e}")),
                    }
                    if live && std::mem::take(&mut self.live_dirty) && self.settings.live {
                        self.start(Action::Live);
                    }
                }
                RunnerEvent::Failed { message, .. } => {
                    self.running = None;
                    self.live_dirty = false;
                    self.fail(message);
                }
            }
        }
    }

    fn fail(&mut self, message: String) {
        if self.smoke.take().is_some() {
            io::report_to_page("smoke", &format!("error: {message}"));
        }
        self.error = Some(message);
    }

    fn store(&mut self, output: JobOutput) {
        let r = &mut self.results;
        match output {
            JobOutput::Check(c) => r.check = Some(*c),
            JobOutput::Synthesis(s) => r.synthesis = Some(*s),
            JobOutput::MaxDecay(m) => r.max_decay = Some(*m),
            JobOutput::MinRate(m) => r.min_rate = Some(*m),
            JobOutput::Curve(c) => r.curve = Some(*c),
            JobOutput::Verify(v) => r.verify = Some(*v),
            JobOutput::Simulation(s) => r.simulation = Some(*s),
        }
    }

    fn advance_smoke(&mut self) {
        let Some(stage) = self.smoke else { return };
        match stage {
            Smoke::Check => {
                self.smoke = Some(Smoke::Synthesize);
                self.start(Action::Synthesize);
            }
            Smoke::Synthesize => {
                self.smoke = Some(Smoke::Simulate);
                let s = self.editor.last_valid.clone();
                let overrides = SimulationOverrides {
                    paths: Some(self.smoke_paths),
                    horizon: Some(self.smoke_horizon),
                    ..Default::default()
                };
                self.runner.submit(Job::Simulate {
                    scenario: s,
                    overrides,
                });
                self.running = Some(Running {
                    what: "Monte-Carlo",
                    progress: 0.0,
                    message: String::new(),
                    live: false,
                });
            }
            Smoke::Simulate => {
                self.smoke = None;
                let syn = self.results.synthesis.as_ref();
                let sim = self.results.simulation.as_ref();
                let summary = format!(
                    "ok: synthesis feasible={} ms_decay_rate={:.4}; simulation paths={} max_gap={:.2}; max frame during jobs {:.1} ms",
                    syn.is_some_and(|s| s.feasible),
                    syn.and_then(|s| s.ms_decay_rate).unwrap_or(f64::NAN),
                    sim.map_or(0, |s| s.paths),
                    sim.map_or(f64::NAN, |s| s.max_gap),
                    self.max_busy_frame_ms
                );
                io::report_to_page("smoke", &summary);
            }
        }
    }

    fn take_files(&mut self, ctx: &egui::Context) {
        let mut files = io::drain(&self.files);
        // Drag and drop: read natively now, in the browser asynchronously (into `files`).
        for f in ctx.input(|i| i.raw.dropped_files.clone()) {
            io::read_dropped(f, &self.files);
        }
        files.extend(io::drain(&self.files));
        for (name, text) in files {
            // The readers mark a failure with a leading NUL (no scenario starts with one).
            if let Some(problem) = text.strip_prefix('\u{0}') {
                self.error = Some(format!("{name}: {problem}"));
                continue;
            }
            match Scenario::from_json(&text) {
                Ok((s, _)) => {
                    self.editor.load(s);
                    self.message = Some(format!("loaded {name}"));
                }
                Err(e) => self.error = Some(format!("{name}: {e}")),
            }
        }
    }

    fn take_screenshots(&mut self) {
        while let Ok(img) = self.shots.try_recv() {
            match io::png(&img).and_then(|b| io::save_bytes("sporadic.png", "image/png", &b)) {
                Ok(m) => self.message = Some(m),
                Err(e) => self.error = Some(e),
            }
        }
    }

    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open scenario…").clicked() {
                    io::pick_file(&self.files);
                    ui.close();
                }
                if ui.button("Save scenario…").clicked() {
                    let json = self.editor.last_valid.to_json_pretty();
                    self.report(io::save_bytes(
                        "scenario.json",
                        "application/json",
                        json.as_bytes(),
                    ));
                    ui.close();
                }
                if ui
                    .button("Copy share link")
                    .on_hover_text("a link whose fragment carries the scenario")
                    .clicked()
                {
                    let fragment = io::share_fragment(
                        &serde_json::to_string(&self.editor.last_valid).unwrap_or_default(),
                    );
                    io::set_fragment(&fragment);
                    ui.ctx().copy_text(io::share_link(&fragment));
                    self.message = Some("share link copied".into());
                    ui.close();
                }
                if ui.button("Export plotted series (CSV)…").clicked() {
                    // Collected while the plots draw on the next frame, then written.
                    self.export_series = true;
                    ui.ctx().request_repaint();
                    ui.close();
                }
                if ui.button("Save screenshot (PNG)…").clicked() {
                    self.screenshot_requested = true;
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.editor.can_undo(), egui::Button::new("Undo"))
                    .clicked()
                {
                    self.editor.undo();
                }
                if ui
                    .add_enabled(self.editor.can_redo(), egui::Button::new("Redo"))
                    .clicked()
                {
                    self.editor.redo();
                }
            });
            ui.menu_button("Presets", |ui| {
                for (key, title) in presets::LIST {
                    if ui.button(*title).clicked() {
                        if let Some(s) = presets::by_key(key) {
                            self.editor.load(s);
                            self.results = Results::default();
                        }
                        ui.close();
                    }
                }
            });
            ui.menu_button("View", |ui| {
                egui::widgets::global_theme_preference_buttons(ui);
            });
            ui.separator();
            ui.label(
                egui::RichText::new("Sporadic — output regulation under Poisson sampling").strong(),
            );
        });
    }

    fn report(&mut self, r: Result<String, String>) {
        match r {
            Ok(m) => self.message = Some(m),
            Err(e) => self.error = Some(e),
        }
    }

    fn actions_ui(&mut self, ui: &mut egui::Ui) {
        let valid = self.editor.is_valid();
        ui.horizontal_wrapped(|ui| {
            let act =
                |ui: &mut egui::Ui, label: &str, help: &str, action: Action, enabled: bool| {
                    if ui
                        .add_enabled(enabled, egui::Button::new(label))
                        .on_hover_text(help)
                        .clicked()
                    {
                        Some(action)
                    } else {
                        None
                    }
                };
            let has_observer = self.editor.last_valid.observer.is_some();
            let chosen = [
                act(
                    ui,
                    "Check",
                    "assumptions, regulator equations, regulator and 𝔄_c",
                    Action::Check,
                    true,
                ),
                act(
                    ui,
                    "Synthesize",
                    "Q, W from LMI (23) at (λ, γ), verified by the exact rate",
                    Action::Synthesize,
                    true,
                ),
                act(
                    ui,
                    "Max γ",
                    "largest certified γ at λ",
                    Action::MaxDecay,
                    true,
                ),
                act(
                    ui,
                    "Min λ",
                    "smallest certified λ for γ",
                    Action::MinRate,
                    true,
                ),
                act(
                    ui,
                    "λ(γ) curve",
                    "λ_min over a γ grid, with the bound every design obeys",
                    Action::Curve,
                    true,
                ),
                act(
                    ui,
                    "Verify",
                    "exact mean-square verdict for the given (Q, W)",
                    Action::Verify,
                    has_observer,
                ),
                act(
                    ui,
                    "Monte-Carlo",
                    "simulate paths exactly; the observer is the given one or a synthesized one",
                    Action::Simulate,
                    true,
                ),
            ];
            if let Some(a) = chosen.into_iter().flatten().next() {
                self.start(a);
            }
        });
        if !valid {
            ui.label(
                egui::RichText::new("the scenario has errors: jobs run on the last valid one")
                    .small(),
            );
        }
        ui.horizontal(|ui| {
            let live = ui.checkbox(&mut self.settings.live, "live").on_hover_text(
                "while λ or γ moves: re-synthesize, re-verify and run a small Monte-Carlo",
            );
            ui.add(
                egui::DragValue::new(&mut self.settings.live_paths)
                    .range(4..=2000)
                    .suffix(" paths"),
            )
            .labelled_by(live.id);
        });
        ui.horizontal(|ui| {
            let name = ui.label("curve γ ∈");
            ui.add(
                egui::DragValue::new(&mut self.settings.curve_from)
                    .speed(0.005)
                    .range(1e-4..=100.0),
            )
            .labelled_by(name.id);
            ui.add(
                egui::DragValue::new(&mut self.settings.curve_to)
                    .speed(0.005)
                    .range(1e-4..=100.0),
            )
            .labelled_by(name.id);
            ui.add(
                egui::DragValue::new(&mut self.settings.curve_points)
                    .range(1..=400)
                    .suffix(" pts"),
            )
            .labelled_by(name.id);
        });
    }

    fn status_ui(&mut self, ui: &mut egui::Ui, frame_ms: f32) {
        ui.horizontal(|ui| {
            let mut cancel = false;
            if let Some(r) = &self.running {
                ui.add(
                    egui::ProgressBar::new(r.progress)
                        .desired_width(220.0)
                        .text(format!("{}: {}", r.what, r.message))
                        .animate(true),
                );
                cancel = ui.button("Cancel").clicked();
            } else if let Some(e) = &self.error {
                ui.colored_label(egui::Color32::from_rgb(210, 60, 50), format!("error: {e}"));
                if ui.small_button("dismiss").clicked() {
                    self.error = None;
                }
            } else if let Some(m) = &self.message {
                ui.label(m);
            } else if !self.runner.ready() {
                ui.label("starting the worker…");
            } else {
                ui.label("ready");
            }
            if cancel {
                self.cancel();
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(
                    egui::RichText::new(format!(
                        "frame {frame_ms:.1} ms (max while busy {:.1} ms)",
                        self.max_busy_frame_ms
                    ))
                    .small(),
                );
            });
        });
    }

    fn central_ui(&mut self, ui: &mut egui::Ui, series: &mut plots::SeriesSink) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.settings.tab, Tab::Plots, "Plots");
            ui.selectable_value(&mut self.settings.tab, Tab::Results, "Results");
        });
        ui.separator();
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| match self.settings.tab {
            Tab::Results => results::results_ui(ui, &self.results),
            Tab::Plots => {
                let h = 230.0;
                if let Some(sim) = &self.results.simulation {
                    ui.strong("Regulated error e_p: paths, Monte-Carlo mean and 5–95 % band, exact mean")
                        .on_hover_text("e_p = y_p − y_w; the exact mean solves a linear ODE (Poisson sampling)");
                    plots::e_p_plot_ui(ui, sim, h, series);
                    ui.strong("y_p against y_w for one path: samples in green, the unmeasured part dashed");
                    plots::tracking_plot_ui(ui, sim, h, series);
                    ui.strong("Second moment of the estimation error E‖χ̃‖² (log): Monte-Carlo, exact, LMI certificate bound");
                    plots::second_moment_plot_ui(ui, sim, h, series);
                    ui.columns(2, |cols| {
                        cols[0].strong("Inter-sample gaps");
                        plots::gaps_plot_ui(&mut cols[0], sim, h, series);
                        cols[1].strong("Control input u and plant states of one path");
                        plots::input_states_plot_ui(&mut cols[1], sim, h, series);
                    });
                } else {
                    ui.label("Run a Monte-Carlo (or turn on live mode) to see the paths.");
                }
                if let Some(curve) = &self.results.curve {
                    let s = &self.editor.last_valid;
                    let current = (s.synthesis.as_ref().and_then(|x| x.decay_rate).unwrap_or(0.0), s.sampling.rate);
                    ui.strong("λ(γ): LMI minimum sampling rate, the bound for every design, the exact rate of each design");
                    plots::curve_plot_ui(ui, curve, current, h + 40.0, series);
                }
            }
        });
    }
}

/// Adds the bundled symbol fonts (subsets of DejaVu, scripts/make_symbol_fonts.py) after
/// egui's own, so ∈ ‖ χ̃ ⪰ 𝔄 and the arrows render everywhere, whatever the system's fonts.
fn install_symbol_fonts(ctx: &egui::Context) {
    use egui::epaint::text::{FontInsert, FontPriority, InsertFontFamily};
    let fonts: [(&str, &'static [u8]); 2] = [
        (
            "sporadic-symbols-sans",
            include_bytes!("../../assets/fonts/symbols-sans.ttf"),
        ),
        (
            "sporadic-symbols-math",
            include_bytes!("../../assets/fonts/symbols-math.ttf"),
        ),
    ];
    for (name, bytes) in fonts {
        ctx.add_font(FontInsert {
            name: name.into(),
            data: egui::FontData::from_static(bytes),
            families: [egui::FontFamily::Proportional, egui::FontFamily::Monospace]
                .into_iter()
                .map(|family| InsertFontFamily {
                    family,
                    priority: FontPriority::Lowest,
                })
                .collect(),
        });
    }
}

/// The things a user can ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Check,
    Synthesize,
    MaxDecay,
    MinRate,
    Curve,
    Verify,
    Simulate,
    Live,
}

impl eframe::App for SporadicApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = web_time::Instant::now();
        let ctx = ui.ctx().clone();
        let frame_ms = frame.info().cpu_usage.unwrap_or(0.0) * 1e3;
        // The first seconds include the one-off start-up (font atlas, shader compilation).
        if self.running.is_some() && ctx.input(|i| i.time) > 3.0 {
            self.max_busy_frame_ms = self.max_busy_frame_ms.max(frame_ms);
            if frame_ms > 33.0 {
                log::info!(
                    "slow frame while busy: {frame_ms:.1} ms (ui {:.1} ms)",
                    self.last_ui_ms
                );
            }
        }
        if !self.first_frame_done {
            self.first_frame_done = true;
            io::report_to_page("first-frame", "drawn");
        }
        self.handle_events();
        self.take_files(&ctx);
        self.take_screenshots();
        // Undo and redo when no text field has the keyboard (text fields have their own).
        if ctx.memory(|m| m.focused().is_none()) {
            let (undo, redo) = ctx.input_mut(|i| {
                (
                    i.consume_shortcut(&egui::KeyboardShortcut::new(
                        egui::Modifiers::COMMAND,
                        egui::Key::Z,
                    )),
                    i.consume_shortcut(&egui::KeyboardShortcut::new(
                        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
                        egui::Key::Z,
                    )) || i.consume_shortcut(&egui::KeyboardShortcut::new(
                        egui::Modifiers::COMMAND,
                        egui::Key::Y,
                    )),
                )
            });
            if redo {
                self.editor.redo();
            } else if undo {
                self.editor.undo();
            }
        }
        let now = ctx.input(|i| i.time);
        let mut series = plots::SeriesSink {
            enabled: std::mem::take(&mut self.export_series),
            series: Vec::new(),
        };
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui, frame_ms));
        let mut rates_changed = false;
        egui::Panel::left("editor")
            .resizable(true)
            .default_size(380.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.actions_ui(ui);
                    ui.separator();
                    rates_changed = editor_ui::editor_ui(ui, &mut self.editor, now);
                });
            });
        egui::CentralPanel::default().show(ui, |ui| self.central_ui(ui, &mut series));
        if rates_changed && self.settings.live && self.editor.is_valid() {
            if self.running.as_ref().is_some_and(|r| r.live) {
                self.live_dirty = true;
            } else {
                self.start(Action::Live);
            }
        }
        if series.enabled {
            let csv = plots::series_csv(&series.series);
            self.report(io::save_bytes(
                "sporadic-series.csv",
                "text/csv",
                csv.as_bytes(),
            ));
        }
        if std::mem::take(&mut self.screenshot_requested) {
            let tx = self.shot_sender.clone();
            let waker = ctx.clone();
            ctx.request_screenshot(move |img| {
                let _ = tx.send(img);
                waker.request_repaint();
            });
        }
        if self.running.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        self.last_ui_ms = started.elapsed().as_secs_f32() * 1e3;
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(
            storage,
            eframe::APP_KEY,
            &Persisted {
                scenario: self.editor.last_valid.clone(),
                settings: self.settings.clone(),
            },
        );
    }
}
