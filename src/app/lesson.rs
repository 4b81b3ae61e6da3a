//! Lessons: a path through the app as data (docs/lessons.md), so a lecturer can write and
//! share one. A lesson is JSON — a title and steps; each step sets the app's state (a preset
//! or a scenario, λ, γ and Monte-Carlo options), runs what it needs, shows a page, points at
//! a plot, and tells its part of the story in text whose numbers are placeholders filled from
//! the results computed in that step (`{simulation.max_gap}`), never typed in.
//!
//! This module parses and validates lessons and resolves placeholders; it draws nothing
//! (`lesson_ui.rs` does) and computes nothing (the step's actions run on the core).

use serde::{Deserialize, Serialize};
use sporadic_core::scenario::{Baseline, ProcessKind, Scenario};

use super::commands::Action;
use super::results::Results;
use super::settings::Tab;

/// The `format` field every lesson file carries.
pub const FORMAT: &str = "sporadic-lesson";
/// Lesson files are small; a larger one is refused before it is parsed.
pub const MAX_LESSON_BYTES: usize = 256 * 1024;
pub const MAX_STEPS: usize = 40;

/// The built-in tour of the paper.
pub const TOUR: &str = include_str!("../../assets/lessons/tour.json");

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lesson {
    pub format: String,
    pub version: u32,
    pub title: String,
    pub steps: Vec<Step>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Step {
    pub title: String,
    /// The step's text; `{report.field.path}` is replaced by that number of a result
    /// computed in this step, with four significant digits.
    pub text: String,
    /// Load a preset first (a key of the Presets menu)…
    pub preset: Option<String>,
    /// …or a whole scenario, as in a scenario file.
    pub scenario: Option<serde_json::Value>,
    /// Then change these settings.
    pub set: Settings,
    /// What to run, in order: `all` (check, verify or synthesize, Monte-Carlo), `check`,
    /// `design` (verify a given observer, else synthesize), `synthesize`, `verify`,
    /// `simulate`, `max_decay`, `min_rate`, `curve`.
    pub run: Vec<String>,
    /// The page to show: `plots` or `results`.
    pub show: Option<String>,
    /// What to point at: a plot (`plot:e_p`, `plot:observer`, `plot:tracking`,
    /// `plot:second_moment`, `plot:gaps`, `plot:input_states`, `plot:curve`), `verdict`,
    /// `diagram` or `results`.
    pub look_at: Option<String>,
}

/// Settings a step may change; absent ones keep their value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    pub sampling_rate: Option<f64>,
    pub decay_rate: Option<f64>,
    pub paths: Option<usize>,
    pub horizon: Option<f64>,
    pub process: Option<ProcessKind>,
    pub shape: Option<f64>,
    pub baseline: Option<Baseline>,
    pub measurement_noise: Option<f64>,
    pub curve_from: Option<f64>,
    pub curve_to: Option<f64>,
    pub curve_points: Option<usize>,
}

/// A run entry: an action, or the design step of Run all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStep {
    All,
    Design,
    Action(Action),
}

pub fn run_step(name: &str) -> Option<RunStep> {
    Some(match name {
        "all" => RunStep::All,
        "design" => RunStep::Design,
        "check" => RunStep::Action(Action::Check),
        "synthesize" => RunStep::Action(Action::Synthesize),
        "verify" => RunStep::Action(Action::Verify),
        "simulate" => RunStep::Action(Action::Simulate),
        "max_decay" => RunStep::Action(Action::MaxDecay),
        "min_rate" => RunStep::Action(Action::MinRate),
        "curve" => RunStep::Action(Action::Curve),
        _ => return None,
    })
}

pub fn tab_of(show: Option<&str>) -> Option<Tab> {
    match show? {
        "plots" => Some(Tab::Plots),
        "results" => Some(Tab::Results),
        _ => None,
    }
}

const LOOK_AT: &[&str] = &[
    "plot:e_p",
    "plot:observer",
    "plot:tracking",
    "plot:second_moment",
    "plot:gaps",
    "plot:input_states",
    "plot:curve",
    "verdict",
    "diagram",
    "results",
];

const REPORTS: &[&str] = &[
    "check",
    "synthesis",
    "verify",
    "max_decay",
    "min_rate",
    "curve",
    "simulation",
];

impl Lesson {
    /// Parses and checks a lesson; the error names the step and field.
    pub fn parse(text: &str) -> Result<Lesson, String> {
        if text.len() > MAX_LESSON_BYTES {
            return Err(format!(
                "lesson: {} bytes, more than the {MAX_LESSON_BYTES} a lesson may have",
                text.len()
            ));
        }
        let lesson: Lesson = serde_json::from_str(text).map_err(|e| format!("lesson: {e}"))?;
        if lesson.format != FORMAT {
            return Err(format!(
                "lesson.format: expected \"{FORMAT}\", got {:?}",
                lesson.format
            ));
        }
        if lesson.version != 1 {
            return Err(format!(
                "lesson.version: expected 1, got {}",
                lesson.version
            ));
        }
        if lesson.steps.is_empty() || lesson.steps.len() > MAX_STEPS {
            return Err(format!(
                "lesson.steps: expected 1 to {MAX_STEPS} steps, got {}",
                lesson.steps.len()
            ));
        }
        for (i, s) in lesson.steps.iter().enumerate() {
            let at = |field: &str| format!("lesson.steps[{i}].{field}");
            if let Some(p) = &s.preset
                && !super::presets::LIST.iter().any(|(k, _)| k == p)
            {
                return Err(format!("{}: unknown preset {p:?}", at("preset")));
            }
            if let Some(v) = &s.scenario {
                let text = serde_json::to_string(v).unwrap_or_default();
                Scenario::from_json(&text).map_err(|e| format!("{}: {e}", at("scenario")))?;
            }
            for r in &s.run {
                if run_step(r).is_none() {
                    return Err(format!("{}: unknown action {r:?}", at("run")));
                }
            }
            if let Some(show) = &s.show
                && tab_of(Some(show)).is_none()
            {
                return Err(format!("{}: expected \"plots\" or \"results\"", at("show")));
            }
            if let Some(l) = &s.look_at
                && !LOOK_AT.contains(&l.as_str())
            {
                return Err(format!("{}: unknown target {l:?}", at("look_at")));
            }
            for p in placeholders(&s.text) {
                let report = p.split('.').next().unwrap_or("");
                if !REPORTS.contains(&report) && report != "scenario" {
                    return Err(format!("{}: unknown report in {{{p}}}", at("text")));
                }
            }
        }
        Ok(lesson)
    }
}

/// The `{…}` placeholders of a text.
pub fn placeholders(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('{') {
        let Some(len) = rest[start..].find('}') else {
            break;
        };
        out.push(&rest[start + 1..start + len]);
        rest = &rest[start + len + 1..];
    }
    out
}

/// A report's answer as JSON, for placeholders, and whether it was computed after `since`
/// (the generation at which the step was entered) on the current scenario revision.
fn report_value(
    results: &Results,
    name: &str,
    revision: u64,
    since: u64,
) -> Option<serde_json::Value> {
    macro_rules! fresh {
        ($slot:expr) => {
            $slot
                .as_ref()
                .filter(|s| s.revision == revision && s.generation > since)
                .and_then(|s| serde_json::to_value(&s.report).ok())
        };
    }
    match name {
        "check" => fresh!(results.check),
        "synthesis" => fresh!(results.synthesis),
        "verify" => fresh!(results.verify),
        "max_decay" => fresh!(results.max_decay),
        "min_rate" => fresh!(results.min_rate),
        "curve" => fresh!(results.curve),
        "simulation" => fresh!(results.simulation),
        _ => None,
    }
}

fn lookup<'a>(mut v: &'a serde_json::Value, path: &[&str]) -> Option<&'a serde_json::Value> {
    for key in path {
        v = match v {
            serde_json::Value::Array(a) => a.get(key.parse::<usize>().ok()?)?,
            serde_json::Value::Object(o) => o.get(*key)?,
            _ => return None,
        };
    }
    Some(v)
}

fn shown(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => super::format::short(x),
            _ => n.to_string(),
        },
        serde_json::Value::Bool(b) => if *b { "yes" } else { "no" }.to_string(),
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Array(a) => format!("{} values", a.len()),
        _ => "—".into(),
    }
}

/// A step's text with its placeholders filled: from the results computed in the step, or
/// from the scenario for `{scenario.…}`. A result not computed yet shows `…`; the second
/// value says whether every placeholder was filled.
pub fn fill(
    text: &str,
    results: &Results,
    scenario: &Scenario,
    revision: u64,
    since: u64,
) -> (String, bool) {
    let mut out = String::with_capacity(text.len());
    let mut complete = true;
    let mut rest = text;
    let scenario_value = serde_json::to_value(scenario).ok();
    let mut cache: Vec<(&str, Option<serde_json::Value>)> = Vec::new();
    while let Some(start) = rest.find('{') {
        let Some(len) = rest[start..].find('}') else {
            break;
        };
        out.push_str(&rest[..start]);
        let path: Vec<&str> = rest[start + 1..start + len].split('.').collect();
        let (report, field) = path.split_first().map_or(("", &[][..]), |(a, b)| (*a, b));
        let value = if report == "scenario" {
            scenario_value
                .as_ref()
                .and_then(|v| lookup(v, field))
                .map(shown)
        } else {
            let index = match cache.iter().position(|(n, _)| *n == report) {
                Some(i) => i,
                None => {
                    cache.push((report, report_value(results, report, revision, since)));
                    cache.len() - 1
                }
            };
            cache[index]
                .1
                .as_ref()
                .and_then(|v| lookup(v, field))
                .map(shown)
        };
        match value {
            Some(v) => out.push_str(&v),
            None => {
                complete = false;
                out.push('…');
            }
        }
        rest = &rest[start + len + 1..];
    }
    out.push_str(rest);
    (out, complete)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_tour_is_a_valid_lesson_of_6_to_10_steps_that_each_run_something() {
        let tour = Lesson::parse(TOUR).expect("the tour parses");
        assert!((6..=10).contains(&tour.steps.len()), "{}", tour.steps.len());
        for (i, s) in tour.steps.iter().enumerate() {
            assert!(!s.run.is_empty(), "step {i} runs what it needs");
            assert!(
                !placeholders(&s.text).is_empty(),
                "step {i} reads its numbers from results"
            );
            // No number typed into the text outside placeholders (years, equation numbers and
            // labels such as "Example 2" aside).
            let mut text = s.text.clone();
            for p in placeholders(&s.text) {
                text = text.replace(&format!("{{{p}}}"), "");
            }
            for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
                let digits = word.trim_matches('.');
                assert!(
                    digits.len() <= 2 && !digits.contains('.'),
                    "step {i} types the number {digits:?}"
                );
            }
        }
    }

    #[test]
    fn broken_lessons_are_refused_with_the_field_named() {
        let cases = [
            (
                r#"{"format":"x","version":1,"title":"t","steps":[{"title":"a"}]}"#,
                "lesson.format",
            ),
            (
                r#"{"format":"sporadic-lesson","version":1,"title":"t","steps":[{"preset":"nope"}]}"#,
                "steps[0].preset",
            ),
            (
                r#"{"format":"sporadic-lesson","version":1,"title":"t","steps":[{"run":["fly"]}]}"#,
                "steps[0].run",
            ),
            (
                r#"{"format":"sporadic-lesson","version":1,"title":"t","steps":[{"text":"{nope.x}"}]}"#,
                "steps[0].text",
            ),
            (
                r#"{"format":"sporadic-lesson","version":1,"title":"t","steps":[]}"#,
                "lesson.steps",
            ),
            (r#"[1,2]"#, "lesson"),
        ];
        for (text, field) in cases {
            let e = Lesson::parse(text).expect_err(text);
            assert!(e.contains(field), "{text}: {e}");
        }
        let huge = " ".repeat(MAX_LESSON_BYTES + 1);
        assert!(Lesson::parse(&huge).is_err());
    }
}
