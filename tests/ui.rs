//! The app without a screen (egui_kittest, no display, no GPU): load a preset, press
//! Synthesize, find the result; an invalid matrix shows the core's error next to the field
//! and keeps the user's text; the jobs run on the real worker thread.

use std::time::{Duration, Instant};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use sporadic::SporadicApp;
use sporadic::app::{Settings, presets};

fn harness() -> Harness<'static, SporadicApp> {
    Harness::builder()
        .with_size([1400.0, 900.0])
        .with_max_steps(64)
        .build_eframe(|cc| {
            SporadicApp::with_scenario(
                cc.egui_ctx.clone(),
                presets::example1(),
                Settings::default(),
            )
        })
}

/// Steps frames until `done` holds (the job runs on a background thread).
fn wait_until(
    h: &mut Harness<'static, SporadicApp>,
    what: &str,
    done: impl Fn(&SporadicApp) -> bool,
) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}; error: {:?}",
            h.state().error()
        );
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(3);
}

#[test]
fn synthesize_button_runs_lmi_23_and_shows_the_verified_design() {
    let mut h = harness();
    h.run_steps(2);
    h.get_by_label("Synthesize").click();
    h.run_steps(2);
    wait_until(&mut h, "the synthesis", |app| {
        app.results().synthesis.is_some() && !app.is_busy()
    });
    let s = h.state().results().synthesis.as_ref().expect("result");
    assert!(s.feasible && s.verified, "{s:?}");
    h.get_by_label("Results").click();
    h.run_steps(3);
    let shown = h.get_by_label_contains("feasible at the requested");
    assert!(format!("{shown:?}").contains("γ = 0.1"));
    assert!(
        h.query_by_label_contains("verified by the exact rate")
            .is_some()
    );
}

#[test]
fn an_invalid_matrix_shows_the_error_and_keeps_the_users_text() {
    let mut h = harness();
    h.run_steps(2);
    h.get_by_label("plant.C")
        .set_text_value_accesskit("[0.1 0 0]");
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("plant.C: expected 1×2 (p × n_p), got 1×3")
            .is_some(),
        "error shown next to the field"
    );
    let editor = h.state().editor();
    assert_eq!(
        editor.text("plant.C").map(String::as_str),
        Some("[0.1 0 0]"),
        "the text is kept"
    );
    assert_eq!(
        editor.last_valid.plant.c,
        vec![vec![0.1, 0.0]],
        "the last valid scenario survives"
    );
    // Jobs still run, on the last valid scenario.
    h.get_by_label("Check").click();
    h.run_steps(2);
    wait_until(&mut h, "the check", |app| {
        app.results().check.is_some() && !app.is_busy()
    });
    assert!(
        h.state()
            .results()
            .check
            .as_ref()
            .expect("check")
            .assumptions
            .iter()
            .all(|c| c.holds)
    );
}

#[test]
fn a_monte_carlo_draws_the_plots() {
    let mut h = harness();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Button, "Monte-Carlo")
        .click();
    h.run_steps(2);
    wait_until(&mut h, "the Monte-Carlo", |app| {
        app.results().simulation.is_some() && !app.is_busy()
    });
    assert!(h.query_by_label_contains("Regulated error e_p").is_some());
    assert!(h.query_by_label_contains("Inter-sample gaps").is_some());
}

#[test]
fn a_failing_job_reports_its_error_and_keeps_the_edits() {
    let mut h = harness();
    h.run_steps(2);
    // γ beyond what λ = 2 allows for any design: the synthesis is infeasible, and the
    // Monte-Carlo (which needs an observer) fails with a message; the edits stay.
    h.state_mut().editor_mut().modify("gamma", 0.0, |s| {
        s.synthesis = Some(sporadic_core::scenario::SynthesisSpec {
            decay_rate: Some(5.0),
            margin: 1e-3,
        });
    });
    h.state_mut().start(sporadic::app::Action::Simulate);
    h.run_steps(2);
    wait_until(&mut h, "the failing job", |app| {
        !app.is_busy() && app.error().is_some()
    });
    assert!(
        h.state().error().expect("error").contains("infeasible"),
        "{:?}",
        h.state().error()
    );
    assert_eq!(h.state().editor().last_valid.sampling.rate, 2.0);
}
