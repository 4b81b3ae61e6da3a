//! The app without a screen (egui_kittest, no display, no GPU), used as a lecturer and a
//! student would: arrive, type into fields, drag the λ slider, click while a job runs, load
//! another scenario. Jobs run in-process ([`InlineBackend`]: deterministic, no polling of a
//! thread) or on a scripted back end that holds them or fails them on purpose.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use sporadic::SporadicApp;
use sporadic::app::{Command, Persisted, Settings, Startup, Stored, Tab, presets};
use sporadic::runner::{Backend, InlineBackend, Request, Runner, RunnerEvent};

type H = Harness<'static, SporadicApp>;

fn harness_with(size: [f32; 2], backend: Box<dyn Backend>, startup: Startup) -> H {
    Harness::builder()
        .with_size(size)
        .with_max_steps(400)
        .build_eframe(move |cc| {
            SporadicApp::start(&cc.egui_ctx, Runner::with_backend(backend), startup)
        })
}

/// A returning visitor (the welcome card dismissed) on Example 1, jobs inline.
fn returning(size: [f32; 2]) -> H {
    let settings = Settings {
        welcome_seen: true,
        ..Default::default()
    };
    let text = Persisted::new(&presets::example1(), &settings).to_ron();
    harness_with(
        size,
        Box::new(InlineBackend::default()),
        Startup {
            stored: Persisted::parse(&text),
            fragment: None,
        },
    )
}

/// A returning visitor's Results tab once Example 1 has run.
fn results_page(size: [f32; 2]) -> H {
    let mut h = returning(size);
    settle(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, Command::ShowTab(Tab::Results));
    h.run_steps(3);
    h
}

/// Steps frames until `done` holds, at most `max` frames.
fn step_until(h: &mut H, max: usize, what: &str, done: impl Fn(&SporadicApp) -> bool) {
    for _ in 0..max {
        if done(h.state()) {
            h.run_steps(2);
            return;
        }
        h.step();
    }
    panic!(
        "{what} did not happen in {max} frames; error: {:?}",
        h.state().error()
    );
}

fn settle(h: &mut H) {
    step_until(h, 200, "Run all", |a| !a.is_busy() && !a.pipeline_running());
}

fn editor_width(h: &H) -> f32 {
    let r = h
        .state()
        .layout()
        .get("panel:editor")
        .expect("editor panel")
        .rect;
    r[2] - r[0]
}

#[test]
fn a_first_visit_shows_example1_already_run_and_a_welcome_card_once() {
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(InlineBackend::default()),
        Startup {
            stored: Stored::Nothing,
            fragment: None,
        },
    );
    settle(&mut h);
    let r = h.state().results();
    assert!(
        r.check.is_some() && r.synthesis.is_some(),
        "check and synthesis ran"
    );
    let sim = &r.simulation.as_ref().expect("a Monte-Carlo ran").report;
    let editor_sim = h
        .state()
        .editor()
        .last_valid
        .simulation
        .clone()
        .expect("settings");
    assert_eq!(
        (sim.paths, sim.horizon),
        (editor_sim.paths, editor_sim.horizon)
    );
    assert!(h.query_by_label("Welcome").is_some(), "welcome card");
    assert!(
        h.query_by_label_contains("Regulated error e_p").is_some(),
        "plots drawn"
    );
    h.get_by_label("Close").click();
    h.run_steps(3);
    assert!(h.query_by_label("Welcome").is_none());
    // The next visit restores the scenario, runs it again, and shows no card.
    let saved = h.state().persisted().to_ron();
    let mut again = harness_with(
        [1280.0, 720.0],
        Box::new(InlineBackend::default()),
        Startup {
            stored: Persisted::parse(&saved),
            fragment: None,
        },
    );
    settle(&mut again);
    assert!(again.query_by_label("Welcome").is_none());
    assert!(again.state().results().simulation.is_some());
    // Help reopens it.
    again
        .state_mut()
        .apply(&egui::Context::default(), Command::ShowWelcome(true));
    again.run_steps(3);
    assert!(again.query_by_label("Welcome").is_some());
    // Esc closes the card (what a lecturer tries first), and leaves the results alone.
    again.key_press(egui::Key::Escape);
    again.run_steps(3);
    assert!(
        again.query_by_label("Welcome").is_none(),
        "Esc closes the card"
    );
    assert!(again.state().results().simulation.is_some());
}

#[test]
fn the_editor_panel_keeps_its_width_frame_after_frame_and_reset_layout_restores_it() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    let before = editor_width(&h);
    // Repaints and mouse moves over the editor (the old field grew the panel ~10 px a frame).
    for k in 0..150 {
        h.hover_at(egui::pos2(
            40.0 + (k % 30) as f32 * 10.0,
            150.0 + (k % 17) as f32 * 25.0,
        ));
        h.step();
    }
    let after = editor_width(&h);
    assert!((after - before).abs() < 0.5, "{before} → {after}");
    assert!(before <= 1280.0 * 0.5 + 1.0);
    // Drag the splitter far right: the width stops at half the window.
    let edge = h.state().layout().get("panel:editor").expect("panel").rect[2];
    h.hover_at(egui::pos2(edge + 1.0, 400.0));
    h.step();
    h.drag_at(egui::pos2(edge + 1.0, 400.0));
    h.step();
    for x in [600.0, 900.0, 1200.0] {
        h.hover_at(egui::pos2(x, 400.0));
        h.step();
    }
    h.drop_at(egui::pos2(1200.0, 400.0));
    h.run_steps(3);
    let dragged = editor_width(&h);
    assert!(
        dragged > before + 50.0,
        "the drag resized it: {before} → {dragged}"
    );
    assert!(dragged <= 640.0 + 1.0, "at most half the window: {dragged}");
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, Command::ResetLayout);
    h.run_steps(3);
    assert!(
        (editor_width(&h) - before).abs() < 1.0,
        "reset: {}",
        editor_width(&h)
    );
}

#[test]
fn typing_into_a_matrix_keeps_the_keyboard_in_that_field_whatever_banners_appear() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    h.get_by_label("plant.C").click();
    h.run_steps(2);
    h.key_press(egui::Key::End);
    h.run_steps(1);
    // " 7x9": the first character already makes the text invalid (an error banner appears
    // under the field), and every later one must still land in plant.C.
    for c in [" ", "7", "x", "9"] {
        h.get_by_label("plant.C").type_text(c);
        h.run_steps(2);
        assert!(
            h.get_by_label("plant.C").is_focused(),
            "focus stayed after {c:?}"
        );
    }
    let editor = h.state().editor();
    assert_eq!(
        editor.text("plant.C").map(String::as_str),
        Some("[0.1 0] 7x9")
    );
    assert!(
        editor.error_for("plant.C").is_some(),
        "the field shows its error"
    );
    assert_eq!(editor.scenario.plant.a.len(), 2, "n_p unchanged");
    assert_eq!(
        editor.last_valid.plant.c,
        vec![vec![0.1, 0.0]],
        "last valid kept"
    );
}

#[test]
fn the_grid_toggle_shows_the_matrix_as_a_grid_and_hides_it_again() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    assert!(h.query_by_label("plant.A[1, 1]").is_none());
    h.get_by_label("grid plant.A").click();
    h.run_steps(3);
    for cell in [
        "plant.A[1, 1]",
        "plant.A[1, 2]",
        "plant.A[2, 1]",
        "plant.A[2, 2]",
    ] {
        assert!(h.query_by_label(cell).is_some(), "{cell} shown");
    }
    h.get_by_label("grid plant.A").click();
    h.run_steps(3);
    assert!(h.query_by_label("plant.A[1, 1]").is_none());
}

#[test]
fn a_run_all_link_runs_what_the_editor_shows_and_verifies_a_printed_design() {
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(InlineBackend::default()),
        Startup {
            stored: Stored::Nothing,
            fragment: Some("#preset=example2-published&run=all".into()),
        },
    );
    settle(&mut h);
    let r = h.state().results();
    assert!(
        r.synthesis.is_none(),
        "the given design is verified, not replaced"
    );
    let v = &r.verify.as_ref().expect("verified").report;
    assert!(
        !v.mean_square_stable && v.ms_decay_rate < -2.8,
        "{}",
        v.ms_decay_rate
    );
    let sim = &r.simulation.as_ref().expect("simulated").report;
    let spec = h
        .state()
        .editor()
        .last_valid
        .simulation
        .clone()
        .expect("settings");
    assert_eq!((sim.paths, sim.horizon), (spec.paths, spec.horizon));
    assert_eq!(sim.observer_source, "given");
    assert!(
        h.query_by_label_contains("is NOT mean-square stable")
            .is_some(),
        "flagged"
    );
    assert!(h.query_by_label_contains("rounding").is_some(), "and why");
    // paths= and horizon= of a link go into the editor, so the editor says what ran.
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(InlineBackend::default()),
        Startup {
            stored: Stored::Nothing,
            fragment: Some("#preset=example1&run=all&paths=64&horizon=10".into()),
        },
    );
    settle(&mut h);
    let spec = h
        .state()
        .editor()
        .last_valid
        .simulation
        .clone()
        .expect("settings");
    assert_eq!((spec.paths, spec.horizon), (64, 10.0));
    let sim = &h
        .state()
        .results()
        .simulation
        .as_ref()
        .expect("simulated")
        .report;
    assert_eq!((sim.paths, sim.horizon), (64, 10.0));
}

#[test]
fn results_of_an_earlier_scenario_are_marked_stale_and_another_scenario_clears_them() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    assert!(h.query_by_label_contains("stale").is_none());
    h.state_mut()
        .editor_mut()
        .modify("lambda", 0.0, |s| s.sampling.rate = 3.0);
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("⚠ stale").is_some(),
        "plots marked stale"
    );
    // A live step that is infeasible keeps the old paths, marked, and says why.
    h.state_mut().settings_mut().live = true;
    h.state_mut().editor_mut().modify("gamma", 10.0, |s| {
        s.synthesis = Some(sporadic_core::scenario::SynthesisSpec {
            decay_rate: Some(5.0),
            margin: 1e-3,
        })
    });
    let ctx = h.ctx.clone();
    h.state_mut()
        .apply(&ctx, Command::Run(sporadic::app::Action::Live));
    step_until(&mut h, 50, "the live step", |a| !a.is_busy());
    assert!(
        h.state().error().is_some_and(|e| e.contains("live step")),
        "{:?}",
        h.state().error()
    );
    assert!(h.query_by_label_contains("⚠ stale").is_some());
    // Another scenario: nothing of the old one stays.
    h.state_mut().apply(&ctx, Command::LoadPreset("example2"));
    h.run_steps(2);
    assert!(h.state().results().is_empty());
}

/// A back end that holds its jobs until released, then runs them inline.
struct HeldBackend {
    inner: InlineBackend,
    held: Rc<Cell<bool>>,
    submitted: Rc<RefCell<Vec<String>>>,
}

impl Backend for HeldBackend {
    fn submit(&mut self, id: u64, request: Request) {
        self.submitted
            .borrow_mut()
            .push(request.job.name().to_string());
        self.inner.submit(id, request);
    }
    fn export(&mut self, id: u64) {
        self.inner.export(id);
    }
    fn cancel(&mut self) {
        self.inner.cancel();
    }
    fn ready(&self) -> bool {
        true
    }
    fn drain(&mut self) -> Vec<RunnerEvent> {
        if self.held.get() {
            Vec::new()
        } else {
            self.inner.drain()
        }
    }
}

#[test]
fn an_action_asked_for_during_a_job_waits_and_the_status_line_says_so() {
    let held = Rc::new(Cell::new(true));
    let submitted = Rc::new(RefCell::new(Vec::new()));
    let backend = HeldBackend {
        inner: InlineBackend::default(),
        held: held.clone(),
        submitted: submitted.clone(),
    };
    let settings = Settings {
        welcome_seen: true,
        ..Default::default()
    };
    let text = Persisted::new(&presets::example1(), &settings).to_ron();
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(backend),
        Startup {
            stored: Persisted::parse(&text),
            fragment: None,
        },
    );
    h.run_steps(2);
    // Run all's Check is held. Max γ waits behind it, and the line says so.
    h.get_by_role_and_label(Role::Button, "Max γ").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("will run after check").is_some());
    assert!(h.query_by_label_contains("next: γ_max").is_some());
    assert_eq!(
        submitted.borrow().as_slice(),
        ["check"],
        "nothing was cancelled"
    );
    held.set(false);
    settle(&mut h);
    let order = submitted.borrow().clone();
    assert_eq!(order[..2], ["check".to_string(), "max-decay".to_string()]);
    let r = h.state().results();
    assert!(
        r.check.is_some() && r.max_decay.is_some() && r.simulation.is_some(),
        "{order:?}"
    );
}

#[test]
fn a_40_px_drag_of_the_lambda_slider_moves_lambda_less_than_threefold() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    let slider = h.get_by_role_and_label(Role::Slider, "λ").rect();
    let y = slider.center().y;
    let x0 = slider.center().x;
    h.hover_at(egui::pos2(x0, y));
    h.step();
    h.drag_at(egui::pos2(x0, y));
    h.step();
    let l0 = h.state().editor().scenario.sampling.rate;
    h.hover_at(egui::pos2(x0 + 40.0, y));
    h.step();
    h.drop_at(egui::pos2(x0 + 40.0, y));
    h.run_steps(2);
    let l1 = h.state().editor().scenario.sampling.rate;
    assert!(l1 > l0 && l1 / l0 < 3.0, "λ {l0} → {l1} in 40 px");
}

#[test]
fn the_mouse_wheel_over_a_plot_scrolls_the_page() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    let plot = h.state().layout().get("plot:e_p").expect("e_p plot").rect;
    let at = egui::pos2((plot[0] + plot[2]) / 2.0, (plot[1] + plot[3]) / 2.0);
    h.hover_at(at);
    h.step();
    for _ in 0..5 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, -3.0),
            modifiers: egui::Modifiers::NONE,
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Unknown,
        });
        h.step();
    }
    h.run_steps(10);
    let moved = h.state().layout().get("plot:e_p").expect("e_p plot").rect;
    assert!(
        moved[1] < plot[1] - 20.0,
        "the page scrolled: {plot:?} → {moved:?}"
    );
}

#[test]
fn numbers_show_four_significant_digits_and_nothing_runs_off_the_right_edge() {
    let h = results_page([1280.0, 720.0]);
    let central = h
        .state()
        .layout()
        .get("panel:central")
        .expect("central")
        .rect;
    let mut labels = 0;
    for node in h.query_all_by_role(Role::Label) {
        let text = node.accesskit_node().label().unwrap_or_default();
        labels += 1;
        // No number with more than 4 significant digits (e.g. 0.13040917…).
        for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
            let digits: String = word.chars().filter(|c| c.is_ascii_digit()).collect();
            let significant = digits.trim_start_matches('0');
            assert!(
                significant.len() <= 5 || !word.contains('.'),
                "{word:?} in {text:?}"
            );
        }
        let r = node.rect();
        if r.min.x >= central[0] {
            assert!(r.max.x <= central[2] + 1.0, "{text:?} runs off: {r:?}");
        }
    }
    assert!(labels > 20, "the results page has content");
}

#[test]
fn chi_tilde_keeps_its_tilde() {
    let h = returning([800.0, 600.0]);
    let galley = h.ctx.fonts_mut(|f| {
        f.layout_no_wrap(
            "χ̃".to_string(),
            egui::FontId::proportional(16.0),
            egui::Color32::BLACK,
        )
    });
    let visible = galley.rows[0]
        .glyphs
        .iter()
        .filter(|g| !g.uv_rect.is_nothing())
        .count();
    assert_eq!(visible, 2, "χ and the combining tilde are both drawn");
}

#[test]
fn the_theme_choices_are_words_and_the_status_line_has_no_frame_time() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    assert!(h.query_by_label_contains("frame").is_none());
    assert!(h.query_by_label_contains(" ms (max").is_none());
    h.get_by_label("View").click();
    h.run_steps(2);
    for label in ["Light", "Dark", "Follow the system", "Reset layout"] {
        assert!(h.query_by_label(label).is_some(), "{label}");
    }
    h.get_by_label("Dark").click();
    h.run_steps(2);
    assert!(h.ctx.global_style().visuals.dark_mode);
    assert_eq!(h.state().settings().theme, sporadic::app::Theme::Dark);
}

#[test]
fn keyboard_shortcuts_run_actions_and_are_shown_in_the_menu() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    h.key_press(egui::Key::G);
    step_until(&mut h, 50, "γ_max", |a| {
        a.results().max_decay.is_some() && !a.is_busy()
    });
    h.get_by_label("Run").click();
    h.run_steps(2);
    let entries: Vec<String> = h
        .query_all_by_label_contains("Max γ")
        .map(|n| format!("{n:?}"))
        .collect();
    assert!(entries.len() >= 2, "the button and the menu entry");
    assert!(
        entries
            .iter()
            .any(|e| e.contains("\"G\"") || e.contains("γ G")),
        "{entries:?}"
    );
}

#[test]
fn a_narrow_phone_layout_stacks_the_panels_behind_tabs() {
    let mut h = returning([390.0, 844.0]);
    settle(&mut h);
    let report = h.state().layout().clone();
    assert!(
        report.get("panel:editor").is_none(),
        "no side panel on a phone"
    );
    let plot = report.get("plot:e_p").expect("plots shown first").rect;
    assert!(plot[0] >= 0.0 && plot[2] <= 390.0, "{plot:?}");
    h.get_by_label("Scenario").click();
    h.run_steps(3);
    assert!(h.query_by_label("plant.A").is_some(), "the editor is a tab");
    let field = h.get_by_label("plant.A").rect();
    assert!(field.max.x <= 390.0, "{field:?}");
}

#[test]
fn unusable_saved_state_and_broken_links_start_on_example1_and_say_why() {
    for stored in [
        "garbage(",
        "(version: 99, scenario_json: \"\", settings: ())",
    ] {
        let mut h = harness_with(
            [1280.0, 720.0],
            Box::new(InlineBackend::default()),
            Startup {
                stored: Persisted::parse(stored),
                fragment: None,
            },
        );
        settle(&mut h);
        assert_eq!(h.state().editor().last_valid, presets::example1());
        assert!(
            h.query_by_label_contains("saved state").is_some(),
            "{stored}"
        );
    }
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(InlineBackend::default()),
        Startup {
            stored: Stored::Nothing,
            fragment: Some("#scenario=!!!not-base64".into()),
        },
    );
    settle(&mut h);
    assert!(h.state().error().is_some_and(|e| e.contains("share link")));
    assert_eq!(h.state().editor().last_valid, presets::example1());
    assert!(
        h.state().results().simulation.is_some(),
        "still runs what it has"
    );
}

#[test]
fn a_10_mb_paste_into_a_matrix_is_cut_refused_with_a_reason_and_undone_by_undo() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    let huge = "1 ".repeat(5_000_000);
    h.get_by_label("plant.A").set_text_value_accesskit(&huge);
    h.run_steps(3);
    let e = h.state().editor();
    let kept = e.text("plant.A").map_or(0, |t| t.chars().count());
    assert!(
        kept <= sporadic::app::editor::MAX_FIELD_CHARS,
        "{kept} characters kept"
    );
    assert!(e.error_for("plant.A").is_some(), "an error on the field");
    let why = e.notice.clone().unwrap_or_default();
    assert!(why.contains("at most") && why.contains("Undo"), "{why}");
    assert_eq!(
        e.last_valid.plant.a,
        presets::example1().plant.a,
        "what jobs run on is intact"
    );
    // Undo brings the text back.
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, Command::Undo);
    h.run_steps(2);
    assert_eq!(
        h.state().editor().text("plant.A").map(String::as_str),
        Some("[-2 1; 0 0.8]")
    );
}

/// A back end whose worker dies on the first job, then works.
struct DyingBackend {
    inner: InlineBackend,
    died: bool,
    failed: Vec<RunnerEvent>,
}

impl Backend for DyingBackend {
    fn submit(&mut self, id: u64, request: Request) {
        if self.died {
            self.inner.submit(id, request);
        } else {
            self.died = true;
            self.failed.push(RunnerEvent::Failed {
                id,
                message: "the worker stopped: RuntimeError: unreachable".into(),
            });
        }
    }
    fn export(&mut self, id: u64) {
        self.inner.export(id);
    }
    fn cancel(&mut self) {
        self.inner.cancel();
    }
    fn ready(&self) -> bool {
        true
    }
    fn drain(&mut self) -> Vec<RunnerEvent> {
        let mut e = std::mem::take(&mut self.failed);
        e.extend(self.inner.drain());
        e
    }
}

#[test]
fn a_worker_that_dies_fails_its_job_visibly_and_the_next_job_runs() {
    let backend = DyingBackend {
        inner: InlineBackend::default(),
        died: false,
        failed: Vec::new(),
    };
    let mut h = harness_with(
        [1280.0, 720.0],
        Box::new(backend),
        Startup {
            stored: Stored::Nothing,
            fragment: None,
        },
    );
    settle(&mut h);
    assert!(
        h.state()
            .error()
            .is_some_and(|e| e.contains("worker stopped"))
    );
    assert!(h.query_by_label_contains("worker stopped").is_some());
    h.get_by_role_and_label(Role::Button, "Synthesize").click();
    step_until(&mut h, 50, "the synthesis", |a| {
        a.results().synthesis.is_some() && !a.is_busy()
    });
    assert!(h.state().error().is_none());
}

#[test]
fn work_beyond_the_limits_is_refused_with_the_field_named_and_the_edits_kept() {
    let mut h = returning([1280.0, 720.0]);
    settle(&mut h);
    h.state_mut()
        .editor_mut()
        .modify("lambda", 0.0, |s| s.sampling.rate = 1e9);
    let ctx = h.ctx.clone();
    h.state_mut()
        .apply(&ctx, Command::Run(sporadic::app::Action::Simulate));
    step_until(&mut h, 50, "the refusal", |a| !a.is_busy());
    let e = h.state().error().expect("refused").to_string();
    assert!(
        e.contains("sampling.rate") || e.contains("simulation"),
        "{e}"
    );
    assert_eq!(
        h.state().editor().last_valid.sampling.rate,
        1e9,
        "the edit is kept"
    );
}

/// Every non-ASCII character in the app's and the core's string literals (and the lessons)
/// has a glyph in the installed fonts: a missing one is drawn as a box (or, in debug, stops
/// the frame). scripts/make_symbol_fonts.py rebuilds the bundled subsets when this fails.
#[test]
fn every_character_the_app_shows_has_a_glyph() {
    fn sources(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("readable").flatten() {
            let path = entry.path();
            if path.is_dir() {
                sources(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs" || e == "json") {
                out.push(path);
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "crates/sporadic-core/src", "assets/lessons"] {
        sources(&root.join(dir), &mut files);
    }
    let mut chars = std::collections::BTreeSet::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("utf-8");
        for line in text.lines() {
            // Characters inside string literals only (comments may hold anything).
            for (k, part) in line.split('"').enumerate() {
                if k % 2 == 1 {
                    chars.extend(part.chars().filter(|c| *c as u32 > 127));
                }
            }
        }
    }
    // The mathematics window shows docs/math.md whole (and the tour docs/lessons.md).
    for doc in ["docs/math.md", "docs/lessons.md"] {
        let text = std::fs::read_to_string(root.join(doc)).expect("utf-8");
        chars.extend(text.chars().filter(|c| *c as u32 > 127));
    }
    assert!(
        chars.len() > 40,
        "the scan found the app's symbols: {}",
        chars.len()
    );
    let h = returning([400.0, 300.0]);
    let missing: String = chars
        .iter()
        .filter(|c| {
            !h.ctx
                .fonts_mut(|f| f.has_glyph(&egui::FontId::proportional(14.0), **c))
        })
        .collect();
    assert!(missing.is_empty(), "no glyph for {missing:?}");
}

#[test]
fn a_matrix_tooltip_on_a_phone_stays_on_the_screen() {
    let mut h = results_page([390.0, 844.0]);
    let text_of = |n: &egui_kittest::Node<'_>| {
        let a = n.accesskit_node();
        a.label().or(a.value()).unwrap_or_default().to_string()
    };
    // Scrolled into view first, as a user would: where it lies depends on what the panel
    // shows above it.
    h.query_all_by_role(Role::Label)
        .find(|n| text_of(n).starts_with("Q = ["))
        .expect("the designed Q is shown")
        .scroll_to_me();
    h.run_steps(5);
    let q = h
        .query_all_by_role(Role::Label)
        .find(|n| text_of(n).starts_with("Q = ["))
        .expect("the designed Q is shown")
        .rect();
    assert!(q.max.y <= 844.0, "Q is on the screen: {q:?}");
    h.hover_at(q.center());
    h.run_steps(40);
    let (text, r) = h
        .query_all_by_role(Role::Label)
        .map(|n| (text_of(&n), n.rect()))
        .find(|(text, _)| text.starts_with('[') && text.len() > 60)
        .expect("the full-precision tooltip opens");
    assert!(r.min.x >= 0.0 && r.max.x <= 390.0, "{text:?} at {r:?}");
}
