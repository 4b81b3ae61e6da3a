//! What the app remembers between visits (eframe storage: a file natively, localStorage in the
//! browser), kept apart from the transient state of a session. The saved form carries a
//! version and the scenario as the documented JSON: a saved state of another version, or one
//! that does not parse or validate, is ignored (and the user told), never half-applied.

use serde::{Deserialize, Serialize};
use sporadic_core::scenario::Scenario;

/// The version of [`Persisted`]; bump it when its meaning changes.
pub const PERSISTED_VERSION: u32 = 2;

/// User preferences that persist with the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Re-run a quick design and Monte-Carlo whenever λ or γ moves.
    pub live: bool,
    pub live_paths: usize,
    pub curve_from: f64,
    pub curve_to: f64,
    pub curve_points: usize,
    /// The curve also finds the exact-optimal λ per γ (slower).
    pub curve_optimized: bool,
    pub tab: Tab,
    pub theme: Theme,
    /// The GUI zoom factor (1 = egui's default size).
    pub zoom: f32,
    /// The welcome card was dismissed (it shows on a first visit only; Help reopens it).
    pub welcome_seen: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            live: false,
            live_paths: 60,
            curve_from: 0.02,
            curve_to: 0.12,
            curve_points: 25,
            curve_optimized: false,
            tab: Tab::Plots,
            theme: Theme::Light,
            zoom: 1.0,
            welcome_seen: false,
        }
    }
}

/// The page shown in the centre (and, on a phone, the one shown at all).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tab {
    /// The scenario editor (its own tab only in the narrow layout).
    Scenario,
    Plots,
    Results,
}

/// Light by default: projectors wash out dark themes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Theme {
    Light,
    Dark,
    System,
}

impl Theme {
    pub fn preference(self) -> egui::ThemePreference {
        match self {
            Theme::Light => egui::ThemePreference::Light,
            Theme::Dark => egui::ThemePreference::Dark,
            Theme::System => egui::ThemePreference::System,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Theme::Light => "Light",
            Theme::Dark => "Dark",
            Theme::System => "Follow the system",
        }
    }
}

/// The saved form.
#[derive(Serialize, Deserialize)]
pub struct Persisted {
    pub version: u32,
    /// The last valid scenario, as the scenario JSON of docs/scenario.md.
    pub scenario_json: String,
    pub settings: Settings,
}

/// What was found in storage.
pub enum Stored {
    /// Nothing: a first visit.
    Nothing,
    Restored(Box<Scenario>, Settings),
    /// Something that could not be used, and why (the app starts fresh and says so).
    Unusable(String),
}

impl Persisted {
    pub fn new(scenario: &Scenario, settings: &Settings) -> Self {
        Self {
            version: PERSISTED_VERSION,
            scenario_json: scenario.to_json_pretty(),
            settings: settings.clone(),
        }
    }

    /// Reads what [`eframe::set_value`] wrote (RON), checking version and scenario.
    pub fn read(storage: Option<&dyn eframe::Storage>) -> Stored {
        let Some(text) = storage.and_then(|s| s.get_string(eframe::APP_KEY)) else {
            return Stored::Nothing;
        };
        Self::parse(&text)
    }

    /// [`Self::read`] on the stored text.
    pub fn parse(text: &str) -> Stored {
        // The version is read first, on its own, so a saved state of another shape is
        // recognized as such rather than as corrupt.
        #[derive(Deserialize)]
        struct VersionOnly {
            #[serde(default)]
            version: u32,
        }
        let version = ron::from_str::<VersionOnly>(text).map(|v| v.version);
        match version {
            Ok(PERSISTED_VERSION) => {}
            Ok(_) => {
                return Stored::Unusable(
                    "the saved state is from another version of Sporadic and was not loaded".into(),
                );
            }
            Err(_) => {
                return Stored::Unusable("the saved state is unreadable and was reset".into());
            }
        }
        let persisted: Persisted = match ron::from_str(text) {
            Ok(p) => p,
            Err(_) => {
                return Stored::Unusable("the saved state is unreadable and was reset".into());
            }
        };
        match Scenario::from_json(&persisted.scenario_json) {
            Ok((scenario, _)) => Stored::Restored(Box::new(scenario), persisted.settings),
            Err(e) => Stored::Unusable(format!("the saved scenario was not loaded: {e}")),
        }
    }

    /// The stored text, as eframe writes it.
    pub fn to_ron(&self) -> String {
        ron::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_state_round_trips_and_anything_else_is_refused_with_a_reason() {
        let scenario = crate::app::presets::example1();
        let settings = Settings {
            live: true,
            ..Default::default()
        };
        let text = Persisted::new(&scenario, &settings).to_ron();
        let Stored::Restored(back, s) = Persisted::parse(&text) else {
            panic!("round trip")
        };
        assert_eq!(*back, scenario);
        assert_eq!(s, settings);
        for bad in [
            "",
            "garbage(",
            "(scenario: (plant: ()), settings: ())",
            "(version: 1, scenario: (), settings: ())",
        ] {
            assert!(
                matches!(Persisted::parse(bad), Stored::Unusable(_)),
                "{bad:?} is refused"
            );
        }
        let broken = Persisted {
            version: PERSISTED_VERSION,
            scenario_json: r#"{"plant": []}"#.into(),
            settings: Settings::default(),
        };
        let Stored::Unusable(why) = Persisted::parse(&broken.to_ron()) else {
            panic!("an invalid scenario is refused")
        };
        assert!(why.contains("plant"), "{why}");
    }
}
