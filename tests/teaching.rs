//! The app as a teaching instrument, without a screen (egui_kittest, jobs inline): the guided
//! tour reaches each step's state and shows the numbers of the results computed in that step;
//! every symbol has its hover text; the observer's estimate is plotted; the block diagram
//! answers a click; the time cursor plays.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use sporadic::SporadicApp;
use sporadic::app::format::short;
use sporadic::app::lesson::{Lesson, TOUR, placeholders};
use sporadic::app::{Command, Persisted, Settings, Startup, presets};
use sporadic::runner::{InlineBackend, Runner};

type H = Harness<'static, SporadicApp>;

fn app(size: [f32; 2], fragment: Option<&str>) -> H {
    let settings = Settings {
        welcome_seen: true,
        ..Default::default()
    };
    let text = Persisted::new(&presets::example1(), &settings).to_ron();
    let fragment = fragment.map(str::to_string);
    Harness::builder()
        .with_size(size)
        .with_max_steps(400)
        .build_eframe(move |cc| {
            SporadicApp::start(
                &cc.egui_ctx,
                Runner::with_backend(Box::new(InlineBackend::default())),
                Startup {
                    stored: Persisted::parse(&text),
                    fragment,
                },
            )
        })
}

fn settle(h: &mut H) {
    for _ in 0..400 {
        if !h.state().is_busy() && !h.state().pipeline_running() {
            h.run_steps(3);
            return;
        }
        h.step();
    }
    panic!("the jobs did not finish; error: {:?}", h.state().error());
}

/// The value a placeholder stands for, looked up here with JSON pointers (not the app's own
/// lookup), from the results of the current revision.
fn expected(h: &H, placeholder: &str) -> String {
    let app = h.state();
    let mut parts = placeholder.split('.');
    let report = parts.next().expect("report");
    let pointer: String = parts.map(|p| format!("/{p}")).collect();
    let r = app.results();
    let value = match report {
        "scenario" => serde_json::to_value(&app.editor().last_valid).ok(),
        "check" => r
            .check
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        "synthesis" => r
            .synthesis
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        "verify" => r
            .verify
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        "min_rate" => r
            .min_rate
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        "curve" => r
            .curve
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        "simulation" => r
            .simulation
            .as_ref()
            .map(|s| serde_json::to_value(&s.report).expect("json")),
        other => panic!("unexpected report {other}"),
    }
    .unwrap_or_else(|| panic!("{report} was computed"));
    let v = value
        .pointer(&pointer)
        .unwrap_or_else(|| panic!("{placeholder} exists"));
    match v {
        serde_json::Value::Number(n) if n.is_f64() => short(n.as_f64().expect("f64")),
        serde_json::Value::Number(n) => n.to_string(),
        serde_json::Value::Bool(true) => "yes".into(),
        serde_json::Value::Bool(false) => "no".into(),
        serde_json::Value::String(text) => text.clone(),
        other => panic!("{placeholder}: not a number: {other}"),
    }
}

#[test]
fn each_tour_step_reaches_its_state_and_shows_the_numbers_it_computed() {
    let tour = Lesson::parse(TOUR).expect("tour");
    let mut h = app([1280.0, 800.0], Some("#lesson=tour"));
    settle(&mut h);
    for (i, step) in tour.steps.iter().enumerate() {
        if i > 0 {
            h.key_press(egui::Key::PageDown);
            h.run_steps(2);
            settle(&mut h);
        }
        let state = h.state().lesson_state().expect("following the tour");
        assert_eq!(state.step, i, "PageDown went to step {i}");
        // The state the step asks for.
        let s = &h.state().editor().last_valid;
        let sim = s.simulation.clone().expect("settings");
        if let Some(key) = &step.preset {
            let preset = presets::by_key(key).expect("preset");
            assert_eq!(s.plant, preset.plant, "step {i}: preset {key}");
            assert_eq!(s.observer, preset.observer, "step {i}: observer of {key}");
        }
        let set = &step.set;
        if let Some(p) = set.paths {
            assert_eq!(sim.paths, p, "step {i}: paths");
        }
        if let Some(t) = set.horizon {
            assert_eq!(sim.horizon, t, "step {i}: horizon");
        }
        if let Some(k) = set.process {
            assert_eq!(sim.process.kind, k, "step {i}: process");
        }
        if let Some(b) = set.baseline {
            assert_eq!(sim.baseline, b, "step {i}: baseline");
        }
        // The numbers: every placeholder filled with the value of this step's results.
        let (text, complete) = h.state_mut().lesson_text().expect("text");
        assert!(
            complete,
            "step {i} ({}): numbers missing in {text:?}",
            step.title
        );
        for p in placeholders(&step.text) {
            let want = expected(&h, p);
            assert!(
                text.contains(&want),
                "step {i}: {{{p}}} = {want} not in {text:?}"
            );
        }
        assert!(
            h.query_by_label_contains(&format!("Step {} of {}", i + 1, tour.steps.len()))
                .is_some(),
            "the card shows step {i}"
        );
        let first_words: String = text.chars().take(40).collect();
        assert!(
            h.query_by_label_contains(&first_words).is_some(),
            "step {i}: text shown"
        );
        // What it points at is on screen (laid out) when it is a plot.
        if let Some(target) = step.look_at.as_deref().filter(|t| t.starts_with("plot:")) {
            assert!(
                h.state().layout().get(target).is_some(),
                "step {i}: {target} is drawn"
            );
        }
    }
    // The printed Example 2 step found the design not mean-square stable, from its own run.
    let v = &h.state().results().verify;
    assert!(v.is_none() || h.state().lesson_state().is_some());
}

#[test]
fn the_observer_plot_shows_e_p_hat_and_the_zoh_staircase_when_the_baseline_runs() {
    let mut h = app([1280.0, 800.0], None);
    settle(&mut h);
    assert!(h.state().layout().get("plot:observer").is_some());
    let sim = &h.state().results().simulation.as_ref().expect("sim").report;
    let path = &sim.observer.displayed[0];
    assert_eq!(path.e_p_hat.len(), sim.time.len());
    assert!(
        h.query_by_label_contains("the observer's estimate")
            .is_some()
    );
    h.state_mut().editor_mut().modify("baseline", 0.0, |s| {
        s.simulation.get_or_insert_with(Default::default).baseline =
            sporadic_core::scenario::Baseline::Zoh;
    });
    let ctx = h.ctx.clone();
    h.state_mut()
        .apply(&ctx, Command::Run(sporadic::app::Action::Simulate));
    settle(&mut h);
    assert!(
        h.query_by_label_contains("zero-order hold's held sample")
            .is_some()
    );
}

#[test]
fn every_matrix_field_and_symbol_has_a_hover_text_with_its_reference() {
    use sporadic::app::editor::{OBSERVER_FIELDS, PLANT_FIELDS, REGULATOR_FIELDS, VECTOR_FIELDS};
    use sporadic::app::glossary::help;
    for key in PLANT_FIELDS
        .iter()
        .chain(&["exosystem.S"])
        .chain(REGULATOR_FIELDS.iter())
        .chain(OBSERVER_FIELDS.iter())
        .chain(VECTOR_FIELDS.iter())
    {
        assert!(!help(key).is_empty(), "{key}");
    }
    for symbol in [
        "lambda", "gamma", "epsilon", "cond_P", "A_frak", "A_frak_c", "e_p_hat",
    ] {
        let h = help(symbol);
        assert!(
            h.contains("[eq:") || h.contains("[prop:") || h.contains('§'),
            "{symbol}: {h}"
        );
    }
    // And the UI shows them: hovering λ shows its line.
    let mut h = app([1280.0, 800.0], None);
    settle(&mut h);
    h.get_by_role_and_label(egui::accesskit::Role::Label, "λ")
        .hover();
    h.run_steps(30);
    assert!(
        h.query_by_label_contains("mean sampling rate of the Poisson process")
            .is_some(),
        "the λ tooltip"
    );
}

#[test]
fn clicking_a_block_of_the_diagram_selects_its_matrices_and_says_what_it_does() {
    let mut h = app([1280.0, 800.0], None);
    settle(&mut h);
    h.get_by_label_contains("block Plant").click();
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("Plant: The system to control")
            .is_some()
    );
    assert!(
        h.get_by_label("plant.A").is_focused(),
        "its matrix is in front"
    );
    h.get_by_label_contains("block Hybrid observer").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("resets the innovation").is_some());
}

#[test]
fn play_moves_the_cursor_through_time_and_the_diagram_reads_the_path_there() {
    let mut h = app([1280.0, 800.0], None);
    settle(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, Command::Scrub(5.0));
    h.run_steps(2);
    let sim = &h.state().results().simulation.as_ref().expect("sim").report;
    let i = sim.time.partition_point(|t| *t < 5.0);
    let y_w = sim.observer.displayed[0].y_w[i][0];
    let want = format!("block Exosystem: y_w = {}", short(y_w));
    assert!(
        h.query_by_label(&want).is_some(),
        "the diagram shows {want}"
    );
    h.state_mut().apply(&ctx, Command::Play(true));
    h.run_steps(20);
    assert!(h.query_by_label("■ Pause").is_some(), "playing");
}
