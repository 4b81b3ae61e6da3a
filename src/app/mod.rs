//! The app: its state in components, and the frame that draws them.
//!
//! - [`Settings`] persist (with the scenario, see `settings.rs`); everything else is
//!   transient.
//! - [`Editor`] owns the scenario being edited and its revision.
//! - [`Jobs`] runs one job at a time on the runner (a thread, a Web Worker, or inline in
//!   tests) with one waiting slot; [`Results`] keeps each answer stamped with the revision it
//!   was computed on, so a stale result is a lookup.
//! - [`Pipeline`] is Run all (what a first visit, a share link and R run).
//! - [`Capture`] holds screenshot and export requests that complete on a later frame.
//!
//! Drawing never acts: panels return [`Command`]s, applied after the frame is drawn. Nothing
//! here computes; the core does, through the runner.

pub mod actions_ui;
pub mod commands;
pub mod diagram;
pub mod diagram_ui;
pub mod editor;
pub mod editor_ui;
pub mod format;
pub mod glossary;
pub mod io;
pub mod jobs;
pub mod layout;
pub mod lesson;
pub mod lesson_ui;
pub mod math_ui;
pub mod matrix_text;
pub mod menu_ui;
pub mod pipeline;
pub mod plots;
pub mod presets;
pub mod results;
pub mod results_ui;
pub mod settings;
pub mod status_ui;
pub mod timeline;
pub mod welcome_ui;

use sporadic_core::SimulationOverrides;
use sporadic_core::job::Job;
use sporadic_core::scenario::Scenario;

use crate::runner::{Request, Runner};
pub use commands::{Action, Command};
use diagram::Block;
use editor::Editor;
use jobs::{Jobs, Started, Ticket};
use layout::{LayoutProbe, LayoutReport, Mode};
use lesson::{Lesson, RunStep};
use lesson_ui::LessonState;
use pipeline::{Pipeline, Stage};
use results::Results;
pub use settings::{Persisted, Settings, Stored, Tab, Theme};
use timeline::Timeline;

/// Requests that complete on a later frame.
struct Capture {
    /// Collect the plotted series on the next frame and save them.
    export_series: bool,
    screenshot: bool,
    shots: std::sync::mpsc::Receiver<std::sync::Arc<egui::ColorImage>>,
    shot_sender: std::sync::mpsc::Sender<std::sync::Arc<egui::ColorImage>>,
}

impl Default for Capture {
    fn default() -> Self {
        let (shot_sender, shots) = std::sync::mpsc::channel();
        Self {
            export_series: false,
            screenshot: false,
            shots,
            shot_sender,
        }
    }
}

/// What the status line says.
#[derive(Default)]
pub struct Status {
    pub error: Option<String>,
    pub message: Option<String>,
}

impl Status {
    fn report(&mut self, r: Result<String, String>) {
        match r {
            Ok(m) => self.message = Some(m),
            Err(e) => self.error = Some(e),
        }
    }
}

/// Transient state of a session.
#[derive(Default)]
struct Session {
    status: Status,
    files: io::FileInbox,
    welcome_open: bool,
    shortcuts_open: bool,
    /// The preset last loaded (its notes apply while its observer is unchanged).
    preset: Option<&'static str>,
    /// Grid points a simulation sends back: what the widest plot can draw.
    display_points: usize,
    layout: LayoutReport,
    /// The layout last reported to the page.
    reported_layout: Option<LayoutReport>,
    first_frame_reported: bool,
    /// Put the keyboard in this matrix field on the next frame.
    focus_field: Option<&'static str>,
    timeline: Timeline,
    selected_block: Option<Block>,
    math: Option<math_ui::MathWindow>,
    /// The lesson card's text, cached by what it depends on.
    lesson_text: Option<(LessonTextKey, (String, bool))>,
    reported_lesson: Option<String>,
}

/// (step, step's start generation, results generation, editor revision).
type LessonTextKey = (usize, u64, u64, u64);

/// How the app starts: what storage held and what the URL (or command line) asks for.
pub struct Startup {
    pub stored: Stored,
    pub fragment: Option<String>,
}

pub struct SporadicApp {
    settings: Settings,
    editor: Editor,
    jobs: Jobs,
    results: Results,
    pipeline: Option<Pipeline>,
    /// The lesson being followed, if any.
    lesson: Option<LessonState>,
    capture: Capture,
    session: Session,
}

impl SporadicApp {
    /// The app as eframe starts it: stored state if usable, else the paper's Example 1; a URL
    /// fragment (share link, `#preset=…&run=all`) or the desktop's `--preset` wins over both.
    pub fn new(cc: &eframe::CreationContext<'_>, fragment: Option<String>) -> Self {
        let startup = Startup {
            stored: Persisted::read(cc.storage),
            fragment: fragment.or_else(io::current_fragment),
        };
        Self::start(&cc.egui_ctx, Runner::new(cc.egui_ctx.clone()), startup)
    }

    /// The app over a given runner (tests pass an in-process back end). Whatever it opens
    /// on, it runs it at once (check, design, Monte-Carlo) so no plot is empty on arrival;
    /// the welcome card shows until dismissed once.
    pub fn start(ctx: &egui::Context, runner: Runner, startup: Startup) -> Self {
        install_fonts(ctx);
        let mut problem = None;
        let (scenario, settings) = match startup.stored {
            Stored::Restored(s, settings) => (*s, settings),
            Stored::Nothing => (presets::example1(), Settings::default()),
            Stored::Unusable(why) => {
                problem = Some(why);
                (presets::example1(), Settings::default())
            }
        };
        ctx.set_theme(settings.theme.preference());
        if settings.zoom.is_finite() && (0.2..=5.0).contains(&settings.zoom) {
            ctx.set_zoom_factor(settings.zoom);
        }
        let mut app = Self {
            editor: Editor::new(scenario),
            jobs: Jobs::new(runner),
            results: Results::default(),
            pipeline: None,
            lesson: None,
            capture: Capture::default(),
            session: Session {
                welcome_open: !settings.welcome_seen,
                display_points: 1200,
                ..Default::default()
            },
            settings,
        };
        if app.editor.scenario == presets::example1() {
            app.session.preset = Some("example1");
        }
        let run = match startup
            .fragment
            .as_deref()
            .filter(|f| !f.trim_matches('#').is_empty())
        {
            Some(fragment) => app.apply_fragment(fragment),
            None => Some(false),
        };
        let link_problem = app.session.status.error.take();
        if let Some(report) = run {
            app.run_all(report);
        }
        // Said after Run all started (a starting job clears the line).
        let said: Vec<String> = problem.into_iter().chain(link_problem).collect();
        if !said.is_empty() {
            app.session.status.error = Some(said.join("; "));
        }
        app
    }

    /// Loads what a fragment names and applies its Monte-Carlo settings to the editor (so
    /// the run is what the editor shows). Returns whether to run, and whether to report the
    /// outcome to the page (`run=all`); None when nothing more is to run: a `run=all` link
    /// was broken (reported), or a lesson started (its steps run what they need).
    fn apply_fragment(&mut self, fragment: &str) -> Option<bool> {
        let request = io::parse_fragment(fragment);
        let mut problem = None;
        if let Some(json) = request.scenario_json {
            match Scenario::from_json(&json) {
                Ok((s, _)) => self.load(s, None),
                Err(e) => problem = Some(format!("share link: {e}")),
            }
        } else if request.has_scenario {
            problem =
                Some("share link: the scenario in the link is not valid base64url JSON".into());
        }
        if let Some(name) = &request.preset {
            match presets::LIST.iter().find(|(k, _)| k == name) {
                Some((key, _)) => self.load_preset(key),
                None => problem = Some(format!("share link: unknown preset {name:?}")),
            }
        }
        if request.paths.is_some() || request.horizon.is_some() {
            self.editor.modify("link", 0.0, |s| {
                let sim = s.simulation.get_or_insert_with(Default::default);
                if let Some(p) = request.paths {
                    sim.paths = p;
                }
                if let Some(h) = request.horizon {
                    sim.horizon = h;
                }
            });
            if let Some(e) = self.editor.validation.as_ref() {
                problem = Some(format!("share link: {e}"));
            }
        }
        if let Some(lesson) = request.lesson {
            match lesson.and_then(|text| Lesson::parse(&text)) {
                Ok(l) => {
                    // The lesson's first step runs what it needs: nothing more to run here.
                    self.start_lesson(l);
                    if let Some(p) = problem {
                        self.session.status.error = Some(p);
                    }
                    return None;
                }
                Err(e) => problem = Some(format!("share link: {e}")),
            }
        }
        match problem {
            Some(p) => {
                if request.run_all {
                    io::report_to_page("smoke", &format!("error: {p}"));
                    self.session.status.error = Some(p);
                    None
                } else {
                    self.session.status.error = Some(p);
                    Some(false)
                }
            }
            None => Some(request.run_all),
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

    pub fn results(&self) -> &Results {
        &self.results
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    pub fn status(&self) -> &Status {
        &self.session.status
    }

    /// The last error, if any (tests).
    pub fn error(&self) -> Option<&str> {
        self.session.status.error.as_deref()
    }

    pub fn is_busy(&self) -> bool {
        self.jobs.is_busy() || self.jobs.queued().is_some()
    }

    pub fn pipeline_running(&self) -> bool {
        self.pipeline.is_some()
    }

    pub fn welcome_open(&self) -> bool {
        self.session.welcome_open
    }

    /// The rectangles the last frame laid out (tests).
    pub fn layout(&self) -> &LayoutReport {
        &self.session.layout
    }

    /// What would be saved now (tests).
    pub fn persisted(&self) -> Persisted {
        Persisted::new(&self.editor.last_valid, &self.settings)
    }

    /// Applies a command, as the panels' commands are applied after each frame.
    pub fn apply(&mut self, ctx: &egui::Context, command: Command) {
        match command {
            Command::Run(action) => self.run(action, false),
            Command::RunAll => self.run_all(false),
            Command::Cancel => {
                self.pipeline = None;
                if let Some(what) = self.jobs.cancel() {
                    self.session.status.message = Some(format!("cancelled {what}"));
                }
            }
            Command::LoadPreset(key) => self.load_preset(key),
            Command::OpenFile => io::pick_file(&self.session.files),
            Command::SaveScenario => {
                let json = self.editor.last_valid.to_json_pretty();
                self.session.status.report(io::save_bytes(
                    "scenario.json",
                    "application/json",
                    json.as_bytes(),
                ));
            }
            Command::CopyShareLink => {
                let fragment = io::share_fragment(
                    &serde_json::to_string(&self.editor.last_valid).unwrap_or_default(),
                );
                io::set_fragment(&fragment);
                ctx.copy_text(io::share_link(&fragment));
                self.session.status.message = Some("share link copied".into());
            }
            Command::ExportPlottedSeries => {
                self.capture.export_series = true;
                ctx.request_repaint();
            }
            Command::ExportSimulation => {
                if self.results.simulation.is_some() {
                    self.jobs.export();
                    self.session.status.message = Some("preparing the full-resolution CSV…".into());
                } else {
                    self.session.status.error = Some("no Monte-Carlo to export yet".into());
                }
            }
            Command::Screenshot => self.capture.screenshot = true,
            Command::Undo => self.editor.undo(),
            Command::Redo => self.editor.redo(),
            Command::ResetLayout => {
                layout::reset(ctx);
                ctx.set_zoom_factor(1.0);
                self.session.status.message = Some("layout reset".into());
            }
            Command::SetTheme(theme) => {
                self.settings.theme = theme;
                ctx.set_theme(theme.preference());
            }
            Command::ShowWelcome(open) => {
                self.session.welcome_open = open;
                if !open {
                    self.settings.welcome_seen = true;
                }
            }
            Command::ShowShortcuts(open) => self.session.shortcuts_open = open,
            Command::EditMatrices => {
                self.session.welcome_open = false;
                self.settings.welcome_seen = true;
                self.session.focus_field = Some("plant.A");
                if layout::mode(ctx) == Mode::Narrow {
                    self.settings.tab = Tab::Scenario;
                }
            }
            Command::ShowTab(tab) => self.settings.tab = tab,
            Command::DismissError => self.session.status.error = None,
            Command::StartTour => match Lesson::parse(lesson::TOUR) {
                Ok(l) => self.start_lesson(l),
                Err(e) => self.session.status.error = Some(e),
            },
            Command::LessonGo(i) => self.enter_step(i),
            Command::LessonEnd => {
                self.lesson = None;
                self.session.status.message = Some("lesson ended".into());
            }
            Command::Play(on) => {
                let horizon = self
                    .results
                    .simulation
                    .as_ref()
                    .map_or(0.0, |s| s.report.horizon);
                self.session.timeline.play(on, horizon);
                ctx.request_repaint();
            }
            Command::Scrub(t) => {
                let horizon = self
                    .results
                    .simulation
                    .as_ref()
                    .map_or(0.0, |s| s.report.horizon);
                self.session.timeline.scrub(t, horizon);
            }
            Command::SelectBlock(block) => {
                self.session.selected_block = Some(block);
                let field = block.field();
                if self.editor.text(field).is_some() {
                    self.session.focus_field = Some(field);
                    if layout::mode(ctx) == Mode::Narrow {
                        self.settings.tab = Tab::Scenario;
                    }
                }
            }
            Command::ShowMath(open) => {
                self.session.math = open.then(math_ui::MathWindow::default);
            }
        }
    }

    /// Replaces the scenario (preset, file, link): results of the old one are cleared.
    fn load(&mut self, scenario: Scenario, preset: Option<&'static str>) {
        self.editor.load(scenario);
        self.results.clear();
        self.pipeline = None;
        self.session.preset = preset;
    }

    fn load_preset(&mut self, key: &str) {
        let Some((key, _)) = presets::LIST.iter().find(|(k, _)| *k == key) else {
            return;
        };
        if let Some(s) = presets::by_key(key) {
            self.load(s, Some(key));
        }
    }

    /// Starts Run all on the last valid scenario.
    fn run_all(&mut self, report: bool) {
        let mut p = Pipeline::run_all(self.editor.last_valid.observer.is_some());
        p.report = report;
        self.start_pipeline(p);
    }

    fn start_pipeline(&mut self, mut p: Pipeline) {
        let first = p.next_action();
        self.pipeline = Some(p);
        match first {
            Some(action) => self.run(action, true),
            None => self.pipeline = None,
        }
    }

    /// Follows a lesson from its first step.
    pub fn start_lesson(&mut self, lesson: Lesson) {
        self.lesson = Some(LessonState {
            lesson,
            step: 0,
            since: self.results.generation,
            scroll_pending: true,
        });
        self.session.welcome_open = false;
        self.settings.welcome_seen = true;
        self.enter_step(0);
    }

    /// The lesson being followed (tests).
    pub fn lesson_state(&self) -> Option<&LessonState> {
        self.lesson.as_ref()
    }

    /// The current step's text as the card shows it, and whether all its numbers are in.
    pub fn lesson_text(&mut self) -> Option<(String, bool)> {
        let state = self.lesson.as_ref()?;
        let key = (
            state.step,
            state.since,
            self.results.generation,
            self.editor.revision(),
        );
        if self.session.lesson_text.as_ref().map(|(k, _)| *k) != Some(key) {
            let text = lesson_ui::step_text(state, &self.results, &self.editor);
            self.session.lesson_text = Some((key, text));
        }
        self.session.lesson_text.as_ref().map(|(_, t)| t.clone())
    }

    /// Sets the app's state as step `i` says, and runs what it needs.
    fn enter_step(&mut self, i: usize) {
        let Some(step) = self
            .lesson
            .as_ref()
            .and_then(|l| l.lesson.steps.get(i))
            .cloned()
        else {
            return;
        };
        // The previous step's work is moot.
        self.pipeline = None;
        self.jobs.cancel();
        if let Some(p) = &step.preset {
            self.load_preset(p);
        } else if let Some(v) = &step.scenario {
            match Scenario::from_json(&serde_json::to_string(v).unwrap_or_default()) {
                Ok((s, _)) => self.load(s, None),
                Err(e) => self.session.status.error = Some(format!("lesson step {}: {e}", i + 1)),
            }
        }
        let set = step.set.clone();
        self.editor.modify("lesson", f64::NEG_INFINITY, |s| {
            if let Some(l) = set.sampling_rate {
                s.sampling.rate = l;
            }
            if let Some(g) = set.decay_rate {
                let margin = s.synthesis.as_ref().map_or(1e-3, |x| x.margin);
                s.synthesis = Some(sporadic_core::scenario::SynthesisSpec {
                    decay_rate: Some(g),
                    margin,
                });
            }
            let sim = s.simulation.get_or_insert_with(Default::default);
            if let Some(p) = set.paths {
                sim.paths = p;
            }
            if let Some(h) = set.horizon {
                sim.horizon = h;
            }
            if let Some(kind) = set.process {
                sim.process = sporadic_core::scenario::ProcessSpec {
                    kind,
                    shape: set.shape.or(sim.process.shape),
                };
            } else if let Some(shape) = set.shape {
                sim.process.shape = Some(shape);
            }
            if let Some(b) = set.baseline {
                sim.baseline = b;
            }
            if let Some(n) = set.measurement_noise {
                sim.measurement_noise = (n > 0.0).then_some(n);
            }
        });
        if let Some(x) = set.curve_from {
            self.settings.curve_from = x;
        }
        if let Some(x) = set.curve_to {
            self.settings.curve_to = x;
        }
        if let Some(x) = set.curve_points {
            self.settings.curve_points = x;
        }
        if let Some(tab) = lesson::tab_of(step.show.as_deref()) {
            self.settings.tab = tab;
        }
        if let Some(state) = self.lesson.as_mut() {
            state.step = i;
            state.since = self.results.generation;
            state.scroll_pending = true;
        }
        self.session.timeline = Timeline::default();
        let stages: Vec<Stage> = step
            .run
            .iter()
            .filter_map(|r| lesson::run_step(r))
            .flat_map(|r| match r {
                RunStep::All => vec![
                    Stage::Run(Action::Check),
                    Stage::Design,
                    Stage::Run(Action::Simulate),
                ],
                RunStep::Design => vec![Stage::Design],
                RunStep::Action(a) => vec![Stage::Run(a)],
            })
            .collect();
        let given = self.editor.last_valid.observer.is_some();
        self.start_pipeline(Pipeline::of(stages, given));
    }

    /// The job an action stands for, on the last valid scenario.
    fn job_for(&self, action: Action) -> (Job, String) {
        let s = self.editor.last_valid.clone();
        let lambda = crate::app::format::short(s.sampling.rate);
        let gamma = s.synthesis.as_ref().and_then(|x| x.decay_rate);
        let gamma_text = gamma.map_or("—".into(), format::short);
        let paths = s.simulation.as_ref().map_or(0, |x| x.paths);
        match action {
            Action::Check => (Job::Check { scenario: s }, "check".into()),
            Action::Synthesize => {
                let mut s = s;
                s.observer = None;
                (
                    Job::Synthesize {
                        scenario: s,
                        sampling_rate: None,
                        decay_rate: gamma,
                    },
                    format!("synthesis at λ = {lambda}, γ = {gamma_text}"),
                )
            }
            Action::MaxDecay => (
                Job::MaxDecay {
                    scenario: s,
                    sampling_rate: None,
                },
                format!("γ_max at λ = {lambda}"),
            ),
            Action::MinRate => (
                Job::MinRate {
                    scenario: s,
                    decay_rate: gamma.unwrap_or(0.1),
                },
                format!("λ_min for γ = {gamma_text}"),
            ),
            Action::Curve => (
                Job::Curve {
                    scenario: s,
                    decay_from: self.settings.curve_from,
                    decay_to: self.settings.curve_to,
                    points: self.settings.curve_points,
                    threads: None,
                    optimized: self.settings.curve_optimized,
                },
                format!(
                    "λ(γ) curve ({} points{})",
                    self.settings.curve_points,
                    if self.settings.curve_optimized {
                        ", exact-optimal too"
                    } else {
                        ""
                    }
                ),
            ),
            Action::Optimize => (
                Job::Optimize {
                    scenario: s,
                    sampling_rate: None,
                    process: None,
                    shape: None,
                    gain_bound: None,
                },
                format!("optimization at λ = {lambda}"),
            ),
            Action::Robustness => {
                let l = s.sampling.rate;
                (
                    Job::Robustness {
                        scenario: s,
                        rate_from: l / 10.0,
                        rate_to: l * 10.0,
                        points: 25,
                    },
                    format!("robustness around λ = {lambda}"),
                )
            }
            Action::Verify => (
                Job::Verify { scenario: s },
                format!("verification at λ = {lambda}"),
            ),
            Action::Simulate => (
                Job::Simulate {
                    scenario: s,
                    overrides: SimulationOverrides::default(),
                },
                format!("Monte-Carlo ({paths} paths) at λ = {lambda}"),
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
                    format!("live step at λ = {lambda}, γ = {gamma_text}"),
                )
            }
        }
    }

    /// Starts an action now, or after the running job (the status line says which).
    fn run(&mut self, action: Action, from_pipeline: bool) {
        if action == Action::Verify && self.editor.last_valid.observer.is_none() {
            self.session.status.error =
                Some("Verify needs a given observer (Q, W) in the scenario".into());
            return;
        }
        let (job, label) = self.job_for(action);
        let display = matches!(job, Job::Simulate { .. }).then_some(self.session.display_points);
        let ticket = Ticket {
            action,
            revision: self.editor.revision(),
            label,
            from_pipeline,
        };
        if !from_pipeline || action == Action::Check {
            self.session.status.error = None;
        }
        match self.jobs.start(ticket, Request { job, display }) {
            Started::Now => {}
            Started::Queued { notice, replaced } => {
                if replaced.as_ref().is_some_and(|t| t.from_pipeline) && !from_pipeline {
                    self.pipeline = None;
                }
                if action != Action::Live {
                    self.session.status.message = Some(notice);
                }
            }
        }
    }

    /// Applies what the runner reported since the last frame.
    fn poll_jobs(&mut self) {
        let polled = self.jobs.poll();
        for csv in polled.exports {
            match csv {
                Ok(csv) => self.session.status.report(io::save_bytes(
                    "sporadic-monte-carlo.csv",
                    "text/csv",
                    csv.as_bytes(),
                )),
                Err(e) => self.session.status.error = Some(format!("export: {e}")),
            }
        }
        for finished in polled.finished {
            let ticket = finished.ticket;
            let in_pipeline = ticket.from_pipeline && self.pipeline.is_some();
            match finished.outcome {
                Ok(output) => {
                    // Blocked: the answer leaves the rest of the pipeline without what it needs.
                    let blocked =
                        in_pipeline && self.pipeline.as_ref().is_some_and(|p| p.blocks(&output));
                    let next = if in_pipeline {
                        self.pipeline.as_mut().and_then(|p| p.advance(&output))
                    } else {
                        None
                    };
                    self.session.status.message = Some(format!(
                        "{}: done in {}",
                        ticket.label,
                        format::seconds(finished.seconds)
                    ));
                    io::report_to_page(
                        "last-job",
                        &format!("{} {:.0} ms", ticket.label, finished.seconds * 1e3),
                    );
                    self.results
                        .store(output, ticket.revision, ticket.label.clone());
                    match next {
                        Some(action) => self.run(action, true),
                        None if in_pipeline => {
                            let p = self.pipeline.take();
                            if blocked {
                                self.session.status.error = Some(format!(
                                    "stopped after {}: it leaves nothing to simulate",
                                    ticket.label
                                ));
                            }
                            if p.is_some_and(|p| p.report) {
                                io::report_to_page("smoke", &self.summary(blocked));
                            }
                        }
                        None => {}
                    }
                }
                Err(message) => {
                    self.session.status.error = Some(format!("{}: {message}", ticket.label));
                    if in_pipeline
                        && let Some(p) = self.pipeline.take()
                        && p.report
                    {
                        io::report_to_page("smoke", &format!("error: {message}"));
                    }
                }
            }
        }
    }

    /// Tells the page where the lesson is: `3/8 complete: title` or `3/8 running: title`.
    fn report_lesson(&mut self) {
        let Some((_, complete)) = self.lesson_text() else {
            return;
        };
        let Some(state) = &self.lesson else {
            return;
        };
        let done = complete && self.pipeline.is_none() && !self.jobs.is_busy();
        let line = format!(
            "{}/{} {}: {}",
            state.step + 1,
            state.lesson.steps.len(),
            if done { "complete" } else { "running" },
            state.current().title
        );
        if self.session.reported_lesson.as_ref() != Some(&line) {
            io::report_to_page("lesson", &line);
            self.session.reported_lesson = Some(line);
        }
    }

    /// What Run all produced, for the browser test.
    fn summary(&self, blocked: bool) -> String {
        let syn = self.results.synthesis.as_ref().map(|s| &s.report);
        let ver = self.results.verify.as_ref().map(|v| &v.report);
        let sim = self.results.simulation.as_ref().map(|s| &s.report);
        let design = match (syn, ver) {
            (_, Some(v)) => format!(
                "verify mean_square_stable={} ms_decay_rate={:.4}",
                v.mean_square_stable, v.ms_decay_rate
            ),
            (Some(s), None) => format!(
                "synthesis feasible={} ms_decay_rate={:.4}",
                s.feasible,
                s.ms_decay_rate.unwrap_or(f64::NAN)
            ),
            (None, None) => "no design".into(),
        };
        format!(
            "{}: {design}; simulation paths={} horizon={} max_gap={:.2}",
            if blocked { "blocked" } else { "ok" },
            sim.map_or(0, |s| s.paths),
            sim.map_or(f64::NAN, |s| s.horizon),
            sim.map_or(f64::NAN, |s| s.max_gap),
        )
    }

    fn take_files(&mut self, ctx: &egui::Context) {
        for f in ctx.input(|i| i.raw.dropped_files.clone()) {
            io::read_dropped(f, &self.session.files);
        }
        for (name, text) in io::drain(&self.session.files) {
            // The readers mark a failure with a leading NUL (no scenario starts with one).
            if let Some(problem) = text.strip_prefix('\u{0}') {
                self.session.status.error = Some(format!("{name}: {problem}"));
                continue;
            }
            if text.contains(lesson::FORMAT) {
                match Lesson::parse(&text) {
                    Ok(l) => {
                        self.start_lesson(l);
                        self.session.status.message = Some(format!("lesson {name}"));
                    }
                    Err(e) => self.session.status.error = Some(format!("{name}: {e}")),
                }
                continue;
            }
            match Scenario::from_json(&text) {
                Ok((s, _)) => {
                    self.load(s, None);
                    self.session.status.message = Some(format!("loaded {name}"));
                    self.run_all(false);
                }
                Err(e) => self.session.status.error = Some(format!("{name}: {e}")),
            }
        }
    }

    fn take_screenshots(&mut self) {
        while let Ok(img) = self.capture.shots.try_recv() {
            self.session.status.report(
                io::png(&img).and_then(|b| io::save_bytes("sporadic.png", "image/png", &b)),
            );
        }
    }

    /// Single keys (when no text field has the keyboard) and the menus' shortcuts.
    fn keyboard(&self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        use commands::shortcuts;
        let typing = ctx.memory(|m| m.focused().is_some());
        ctx.input_mut(|i| {
            if i.consume_shortcut(&shortcuts::OPEN) {
                commands.push(Command::OpenFile);
            }
            if typing {
                return;
            }
            if i.consume_shortcut(&shortcuts::REDO) || i.consume_shortcut(&shortcuts::REDO_Y) {
                commands.push(Command::Redo);
            } else if i.consume_shortcut(&shortcuts::UNDO) {
                commands.push(Command::Undo);
            }
            // Esc closes the card in front first (the welcome card, the shortcuts list),
            // and cancels the running job only when nothing covers the window.
            if i.consume_shortcut(&shortcuts::CANCEL) {
                if self.session.welcome_open {
                    commands.push(Command::ShowWelcome(false));
                } else if self.session.shortcuts_open {
                    commands.push(Command::ShowShortcuts(false));
                } else {
                    commands.push(Command::Cancel);
                }
            }
            if i.consume_shortcut(&shortcuts::RUN_ALL) {
                commands.push(Command::RunAll);
            }
            if i.consume_shortcut(&shortcuts::PLAY) {
                commands.push(Command::Play(!self.session.timeline.playing));
            }
            if let Some(l) = &self.lesson {
                let n = l.lesson.steps.len();
                if (i.consume_shortcut(&shortcuts::NEXT_STEP)
                    || i.consume_shortcut(&shortcuts::NEXT_STEP_ARROW))
                    && l.step + 1 < n
                {
                    commands.push(Command::LessonGo(l.step + 1));
                }
                if (i.consume_shortcut(&shortcuts::PREVIOUS_STEP)
                    || i.consume_shortcut(&shortcuts::PREVIOUS_STEP_ARROW))
                    && l.step > 0
                {
                    commands.push(Command::LessonGo(l.step - 1));
                }
            }
            for action in Action::BUTTONS {
                if let Some(key) = action.key()
                    && i.consume_key(egui::Modifiers::NONE, key)
                {
                    commands.push(Command::Run(action));
                }
            }
        });
    }

    fn central_ui(
        &mut self,
        ui: &mut egui::Ui,
        mode: Mode,
        commands: &mut Vec<Command>,
        sink: &mut plots::SeriesSink,
        probe: &mut LayoutProbe,
        rates_changed: &mut bool,
    ) {
        let tabs: &[(Tab, &str)] = match mode {
            Mode::Narrow => &[
                (Tab::Scenario, "Scenario"),
                (Tab::Plots, "Plots"),
                (Tab::Results, "Results"),
            ],
            Mode::Wide => &[(Tab::Plots, "Plots"), (Tab::Results, "Results")],
        };
        if mode == Mode::Wide && self.settings.tab == Tab::Scenario {
            self.settings.tab = Tab::Plots;
        }
        if let Some(text) = self.lesson_text()
            && let Some(state) = &self.lesson
        {
            let max =
                ui.ctx().content_rect().height() * if mode == Mode::Narrow { 0.22 } else { 0.18 };
            let busy = self.jobs.is_busy() || self.pipeline.is_some();
            let card = ui.scope(|ui| lesson_ui::lesson_ui(ui, state, &text, busy, max, commands));
            probe.record(ui, "lesson", card.response.rect);
        }
        ui.horizontal_wrapped(|ui| {
            for (tab, label) in tabs {
                if ui
                    .selectable_label(self.settings.tab == *tab, *label)
                    .clicked()
                {
                    commands.push(Command::ShowTab(*tab));
                }
            }
            if mode == Mode::Narrow && ui.button("▶ Run all").clicked() {
                commands.push(Command::RunAll);
            }
        });
        ui.separator();
        let tab = self.settings.tab;
        // The time cursor stays in view above the scrolling plots.
        if tab == Tab::Plots
            && let Some(sim) = &self.results.simulation
        {
            let view = results_ui::PlotsView {
                results: &self.results,
                editor: &self.editor,
                preset: self.session.preset,
                signals: &diagram::Signals::default(),
                cursor: self.session.timeline.cursor,
                playing: self.session.timeline.playing,
                selected: self.session.selected_block,
            };
            results_ui::timeline_ui(ui, &view, sim.report.horizon, commands);
        }
        let scroll = egui::ScrollArea::vertical()
            .id_salt(("central", tab_salt(tab)))
            .auto_shrink([false, false])
            .show(ui, |ui| match tab {
                Tab::Scenario => {
                    // On a phone the scroll bar overlays the content: keep clear of it.
                    ui.set_max_width(ui.available_width() - 10.0);
                    self.actions_ui(ui, commands);
                    ui.separator();
                    *rates_changed |= self.editor_ui(ui);
                }
                Tab::Results => {
                    results_ui::results_ui(ui, &self.results, self.editor.revision(), probe)
                }
                Tab::Plots => {
                    let look_at = self
                        .lesson
                        .as_ref()
                        .and_then(|l| l.current().look_at.clone());
                    let scroll = self.lesson.as_ref().is_some_and(|l| l.scroll_pending);
                    let mut pc = plots::PlotCtx {
                        height: plot_height(ui, mode),
                        drag: mode == Mode::Wide,
                        sink,
                        probe,
                        cursor: self.session.timeline.cursor,
                        hover_time: None,
                        look_at: look_at.as_deref(),
                        scroll_to_look_at: scroll,
                    };
                    let signals = self
                        .results
                        .simulation
                        .as_ref()
                        .map(|s| {
                            let t = self.session.timeline.cursor.or(Some(0.0));
                            timeline::signals_at(&s.report, t)
                        })
                        .unwrap_or_default();
                    let view = results_ui::PlotsView {
                        results: &self.results,
                        editor: &self.editor,
                        preset: self.session.preset,
                        signals: &signals,
                        cursor: self.session.timeline.cursor,
                        playing: self.session.timeline.playing,
                        selected: self.session.selected_block,
                    };
                    results_ui::plots_page_ui(ui, &view, &mut pc, commands);
                    // Scrolled to what the step points at (once it was drawn).
                    if let Some(l) = self.lesson.as_mut() {
                        l.scroll_pending &= pc.scroll_to_look_at;
                    }
                    // Hovering a time plot scrubs the cursor (unless a path is playing).
                    if let Some(t) = pc.hover_time
                        && !self.session.timeline.playing
                    {
                        self.session.timeline.cursor = Some(t.max(0.0));
                    }
                }
            });
        probe.record(ui, "central-scroll", scroll.inner_rect);
    }

    fn actions_ui(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let view = actions_ui::ActionsView {
            valid: self.editor.is_valid(),
            has_observer: self.editor.last_valid.observer.is_some(),
            busy: self.jobs.is_busy(),
        };
        actions_ui::actions_ui(ui, &view, &mut self.settings, commands);
    }

    fn editor_ui(&mut self, ui: &mut egui::Ui) -> bool {
        let now = ui.input(|i| i.time);
        if let Some(key) = self.session.focus_field.take() {
            editor_ui::request_focus(ui.ctx(), key);
        }
        editor_ui::editor_ui(ui, &mut self.editor, now)
    }
}

fn tab_salt(tab: Tab) -> &'static str {
    match tab {
        Tab::Scenario => "scenario",
        Tab::Plots => "plots",
        Tab::Results => "results",
    }
}

/// A full-width plot's height: about a third of the window, within reason.
fn plot_height(ui: &egui::Ui, mode: Mode) -> f32 {
    let h = ui.ctx().content_rect().height();
    match mode {
        Mode::Wide => (h * 0.32).clamp(170.0, 300.0),
        Mode::Narrow => (h * 0.3).clamp(170.0, 260.0),
    }
}

/// The app's fonts, the same on every target (scripts/make_symbol_fonts.py makes them):
/// egui's Ubuntu Light and Hack cut to what the app can show (the web build does without
/// egui's `default_fonts`, 0.67 MB of every download), and two subsets of DejaVu for the
/// symbols. The DejaVu sans subset goes first: a combining mark is drawn from its base
/// letter's font, so χ̃ keeps its tilde only when χ and U+0303 come from the same font
/// (Ubuntu has χ but no combining tilde, and the tilde was dropped). It holds no ASCII, so
/// Latin text keeps Ubuntu.
fn install_fonts(ctx: &egui::Context) {
    use std::sync::Arc;
    let mut fonts = egui::FontDefinitions::empty();
    let data: [(&str, &'static [u8]); 4] = [
        (
            "Ubuntu-Light",
            include_bytes!("../../assets/fonts/text-sans.ttf"),
        ),
        ("Hack", include_bytes!("../../assets/fonts/text-mono.ttf")),
        (
            "sporadic-symbols-sans",
            include_bytes!("../../assets/fonts/symbols-sans.ttf"),
        ),
        (
            "sporadic-symbols-math",
            include_bytes!("../../assets/fonts/symbols-math.ttf"),
        ),
    ];
    for (name, bytes) in data {
        fonts
            .font_data
            .insert(name.into(), Arc::new(egui::FontData::from_static(bytes)));
    }
    // egui's own icons (a few kB), scaled as egui does.
    fonts.font_data.insert(
        "egui-icons".into(),
        Arc::new(
            egui::FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(egui::FontTweak {
                scale: 0.90,
                ..Default::default()
            }),
        ),
    );
    let family = |names: &[&str]| names.iter().map(|n| (*n).to_string()).collect::<Vec<_>>();
    fonts.families.insert(
        egui::FontFamily::Proportional,
        family(&[
            "sporadic-symbols-sans",
            "Ubuntu-Light",
            "egui-icons",
            "sporadic-symbols-math",
        ]),
    );
    fonts.families.insert(
        egui::FontFamily::Monospace,
        family(&[
            "sporadic-symbols-sans",
            "Hack",
            "Ubuntu-Light",
            "egui-icons",
            "sporadic-symbols-math",
        ]),
    );
    ctx.set_fonts(fonts);
}

impl eframe::App for SporadicApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        io::keep_canvas_sharp();
        if !self.session.first_frame_reported {
            self.session.first_frame_reported = true;
            io::report_to_page("first-frame", "drawn");
        }
        self.poll_jobs();
        self.take_files(&ctx);
        self.take_screenshots();
        self.settings.zoom = ctx.zoom_factor();
        let horizon = self
            .results
            .simulation
            .as_ref()
            .map_or(0.0, |s| s.report.horizon);
        if self.session.timeline.tick(ctx.input(|i| i.time), horizon) {
            ctx.request_repaint();
        }
        self.session.display_points =
            (ctx.content_rect().width() * ctx.pixels_per_point()).clamp(400.0, 2400.0) as usize;
        // Tooltips no wider than the screen: egui's 500 pt default ran past the right edge of
        // a 390-px phone (a matrix's full-precision hover, the glossary's explanations).
        let tooltip_width = (ctx.content_rect().width() - 16.0).clamp(160.0, 500.0);
        if ctx.global_style().spacing.tooltip_width != tooltip_width {
            ctx.all_styles_mut(|style| style.spacing.tooltip_width = tooltip_width);
        }

        let mode = layout::mode(&ctx);
        let mut commands = Vec::new();
        self.keyboard(&ctx, &mut commands);
        let mut probe = LayoutProbe::new(&ctx);
        let mut sink = plots::SeriesSink {
            enabled: std::mem::take(&mut self.capture.export_series),
            series: Vec::new(),
        };
        let mut rates_changed = false;

        let menu = egui::Panel::top("menu").show(ui, |ui| {
            let view = menu_ui::MenuView {
                can_undo: self.editor.can_undo(),
                can_redo: self.editor.can_redo(),
                has_observer: self.editor.last_valid.observer.is_some(),
                busy: self.jobs.is_busy(),
                theme: self.settings.theme,
                narrow: mode == Mode::Narrow,
            };
            menu_ui::menu_ui(ui, &view, &mut commands);
        });
        probe.record(ui, "panel:menu", menu.response.rect);
        let status = egui::Panel::bottom("status").show(ui, |ui| {
            let stale = self.results.any_stale(self.editor.revision());
            status_ui::status_ui(ui, &self.jobs, &self.session.status, stale, &mut commands);
        });
        probe.record(ui, "panel:status", status.response.rect);
        if mode == Mode::Wide {
            let width = ctx.content_rect().width();
            let editor = egui::Panel::left("editor")
                .resizable(true)
                .default_size(layout::EDITOR_DEFAULT_WIDTH)
                .min_size(layout::EDITOR_MIN_WIDTH)
                .max_size((width * layout::EDITOR_MAX_SHARE).max(layout::EDITOR_MIN_WIDTH))
                .show(ui, |ui| {
                    self.actions_ui(ui, &mut commands);
                    ui.separator();
                    egui::ScrollArea::vertical()
                        .id_salt("editor-scroll")
                        .auto_shrink([false, false])
                        .show(ui, |ui| rates_changed |= self.editor_ui(ui));
                });
            probe.record(ui, "panel:editor", editor.response.rect);
        }
        let central = egui::CentralPanel::default().show(ui, |ui| {
            self.central_ui(
                ui,
                mode,
                &mut commands,
                &mut sink,
                &mut probe,
                &mut rates_changed,
            );
        });
        probe.record(ui, "panel:central", central.response.rect);

        if self.session.welcome_open {
            let loaded = self
                .editor
                .last_valid
                .name
                .clone()
                .unwrap_or_else(|| "The scenario".into());
            welcome_ui::welcome_ui(&ctx, &loaded, &mut commands);
        }
        if let Some(math) = self.session.math.as_mut()
            && !math.show(&ctx)
        {
            self.session.math = None;
        }
        if self.session.shortcuts_open {
            let mut open = true;
            egui::Window::new("Keyboard shortcuts")
                .open(&mut open)
                .collapsible(false)
                .resizable(false)
                .show(&ctx, menu_ui::shortcuts_ui);
            if !open {
                commands.push(Command::ShowShortcuts(false));
            }
        }

        // Everything below acts on what was drawn.
        if rates_changed && self.settings.live && self.editor.is_valid() {
            self.run(Action::Live, false);
        }
        for command in commands {
            self.apply(&ctx, command);
        }
        if sink.enabled {
            let csv = plots::series_csv(&sink.series);
            self.session.status.report(io::save_bytes(
                "sporadic-series.csv",
                "text/csv",
                csv.as_bytes(),
            ));
        }
        if std::mem::take(&mut self.capture.screenshot) {
            let tx = self.capture.shot_sender.clone();
            let waker = ctx.clone();
            ctx.request_screenshot(move |img| {
                let _ = tx.send(img);
                waker.request_repaint();
            });
        }
        self.report_lesson();
        let report = probe.finish();
        if self.session.reported_layout.as_ref() != Some(&report) {
            io::set_page_attribute(
                "layout",
                &serde_json::to_string(&report).unwrap_or_default(),
            );
            self.session.reported_layout = Some(report.clone());
        }
        self.session.layout = report;
        if self.jobs.is_busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        storage.set_string(eframe::APP_KEY, self.persisted().to_ron());
    }

    /// The theme's panel colour, so the page never flashes another colour around the canvas.
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}
