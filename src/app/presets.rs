//! The presets shipped in `assets/presets/`, compiled in (the browser has no file system).

use sporadic_core::scenario::Scenario;

/// (key, menu title)
pub const LIST: &[(&str, &str)] = &[
    (
        "example1",
        "Example 1: servomotor, harmonic reference (paper)",
    ),
    (
        "example1-published",
        "Example 1 with the printed Q, W (verify the published design)",
    ),
    ("example2", "Example 2: surge tank, constant + ramp (paper)"),
    (
        "example2-published",
        "Example 2 with the printed Q, W (verify the published design)",
    ),
    (
        "ramp-double-integrator",
        "Ramp tracking by a double integrator (automatic design)",
    ),
    ("two-output", "Two inputs, two outputs (automatic design)"),
];

fn text(key: &str) -> Option<&'static str> {
    Some(match key {
        "example1" => include_str!("../../assets/presets/example1.json"),
        "example1-published" => include_str!("../../assets/presets/example1-published.json"),
        "example2" => include_str!("../../assets/presets/example2.json"),
        "example2-published" => include_str!("../../assets/presets/example2-published.json"),
        "ramp-double-integrator" => {
            include_str!("../../assets/presets/ramp-double-integrator.json")
        }
        "two-output" => include_str!("../../assets/presets/two-output.json"),
        _ => return None,
    })
}

/// A preset by key; the shipped files are valid (a test checks every one).
pub fn by_key(key: &str) -> Option<Scenario> {
    Scenario::from_json(text(key)?).ok().map(|(s, _)| s)
}

/// What a lecturer should know about a preset, shown beside its verdict. The Example 2
/// figure is measured (test `example2_printed_design_stays_unstable_under_every_rounding_of_its_digits`
/// in sporadic-core, docs/math.md §10), not assumed.
pub fn note(key: &str) -> Option<&'static str> {
    Some(match key {
        "example2-published" => {
            "Why: the paper prints Q and W with four or five digits. Moving every printed \
             entry anywhere within half a unit of its last digit (400 such roundings) keeps \
             the exact mean-square rate at λ = 4.5 between −2.814 and −2.810, so rounding \
             cannot explain the instability; reading Q's rows in another state order gives \
             −2.46 … −3.03, not stable either. The printed design is an erratum of the paper \
             (docs/math.md §10). Synthesize computes a design that works at the same (λ, γ)."
        }
        "example1-published" => {
            "The paper's printed Q, W for Example 1, verified exactly as printed."
        }
        _ => return None,
    })
}

/// The scenario still has the preset's observer (its note is about that observer).
pub fn observer_is_the_presets(key: &str, scenario: &Scenario) -> bool {
    by_key(key).is_some_and(|p| p.observer.is_some() && p.observer == scenario.observer)
}

/// The paper's Example 1, the scenario a new window opens with.
pub fn example1() -> Scenario {
    by_key("example1").unwrap_or_else(|| {
        // The shipped preset is checked by a test; this fallback keeps the app alive if not.
        Scenario::from_json(r#"{"plant":{"A":[[-2,1],[0,0.8]],"B":[[0],[1]],"E":[[1,0],[0,0]],"C":[[0.1,0]],"F":[[0,2]]},"exosystem":{"S":[[0,1],[-1,0]]},"sampling":{"rate":2},"synthesis":{"decay_rate":0.1,"margin":0.001}}"#)
            .map(|(s, _)| s)
            .unwrap_or_else(|e| panic!("built-in scenario: {e}"))
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_preset_parses_and_validates() {
        for (key, _) in super::LIST {
            assert!(super::by_key(key).is_some(), "{key}");
        }
    }
}
