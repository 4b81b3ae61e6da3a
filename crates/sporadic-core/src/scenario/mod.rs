//! The scenario: the file format ([`spec`]), its parsing, and its validation with a job's
//! overrides into one [`Model`] ([`model`]).
//!
//! Parsing is strict: unknown keys are refused with their path, a JSON array never stands for
//! an object (serde would accept a struct written as a sequence of its fields), syntax errors
//! carry their line and column, and a text beyond [`MAX_SCENARIO_BYTES`] is refused before it
//! is read.

pub mod model;
pub mod process;
pub mod spec;

pub use model::{
    DesignSettings, Dimensions, InternalModelMatrices, Model, Overrides, Plant,
    SimulationOverrides, SimulationSettings, StabilizerMatrices, matrix_of, rows_of,
};
pub(crate) use model::{check_closed_loop_size, positive};
pub use process::SamplingProcess;
pub use spec::*;

use serde_json::Value;

use crate::error::{CoreError, Result};

/// Largest scenario text accepted (1 MiB; the largest valid scenario is a few tens of kB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Parses a scenario from JSON text; errors name the path of the offending key (or the line
/// and column of a syntax error).
pub fn parse_scenario(text: &str) -> Result<Scenario> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(CoreError::invalid(
            "scenario",
            format!(
                "the text is {} bytes; a scenario is at most {MAX_SCENARIO_BYTES} bytes",
                text.len()
            ),
        ));
    }
    // Arrays where the format has objects, named before serde reads a struct from them.
    if let Ok(written) = serde_json::from_str::<Value>(text)
        && let Some(path) = array_for_object(&written, &exemplar(), String::new())
    {
        return Err(CoreError::invalid(
            if path.is_empty() { "scenario" } else { &path },
            "must be a JSON object {…}, not an array",
        ));
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let scenario: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let syntax = matches!(
            inner.classify(),
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof
        );
        CoreError::Invalid {
            field: if syntax || path == "." || path == "?" {
                "scenario".into()
            } else {
                path
            },
            message: describe_json_error(&inner),
        }
    })?;
    // The text parsed, so it is valid JSON; compare its shape with the typed value's.
    let written: Value = serde_json::from_str(text)
        .map_err(|e| CoreError::invalid("scenario", describe_json_error(&e)))?;
    let typed = serde_json::to_value(&scenario)
        .map_err(|e| CoreError::numerical(format!("scenario: {e}")))?;
    if let Some(path) = array_for_object(&written, &typed, String::new()) {
        return Err(CoreError::invalid(
            if path.is_empty() { "scenario" } else { &path },
            "must be a JSON object {…}, not an array",
        ));
    }
    Ok(scenario)
}

/// The first path where the text has an array and the typed value (re-serialized) an object:
/// a struct that serde accepted in its sequence form.
fn array_for_object(written: &Value, typed: &Value, path: String) -> Option<String> {
    match (written, typed) {
        (Value::Array(_), Value::Object(_)) => Some(path),
        (Value::Object(w), Value::Object(t)) => w.iter().find_map(|(k, wv)| {
            let at = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            t.get(k).and_then(|tv| array_for_object(wv, tv, at))
        }),
        (Value::Array(w), Value::Array(t)) => w
            .iter()
            .zip(t)
            .enumerate()
            .find_map(|(i, (wv, tv))| array_for_object(wv, tv, format!("{path}[{i}]"))),
        _ => None,
    }
}

/// A scenario with every optional part present, serialized: where the format has objects.
fn exemplar() -> Value {
    let m = || vec![vec![0.0]];
    let plant = PlantSpec {
        a: m(),
        b: m(),
        e: m(),
        c: m(),
        f: m(),
    };
    let s = Scenario {
        version: FORMAT_VERSION,
        name: Some(String::new()),
        plant: plant.clone(),
        exosystem: ExosystemSpec { s: m() },
        sampling: SamplingSpec { rate: 1.0 },
        internal_model: Some(InternalModelSpec {
            g1: m(),
            g2: m(),
            k: m(),
        }),
        stabilizer: Some(StabilizerSpec {
            a: m(),
            b: m(),
            c: m(),
            d: m(),
        }),
        design: Some(DesignSpec {
            feedthrough: Some(m()),
            ..Default::default()
        }),
        observer: Some(ObserverSpec { q: m(), w: m() }),
        synthesis: Some(SynthesisSpec {
            decay_rate: Some(1.0),
            margin: 0.0,
        }),
        simulation: Some(SimulationSpec {
            process: ProcessSpec {
                kind: ProcessKind::Erlang,
                shape: Some(1.0),
            },
            initial: Some(InitialSpec {
                x_p: Some(vec![0.0]),
                w: Some(vec![0.0]),
            }),
            measurement_noise: Some(0.0),
            true_plant: Some(plant),
            ..Default::default()
        }),
    };
    serde_json::to_value(&s).unwrap_or(Value::Null)
}

fn describe_json_error(e: &serde_json::Error) -> String {
    use serde_json::error::Category;
    let what = match e.classify() {
        Category::Syntax | Category::Eof => "not valid JSON",
        Category::Io => "could not be read",
        Category::Data => "invalid value",
    };
    // serde's message already says "unknown field `X`, expected one of ..." and where.
    format!("{what}: {e}")
}

impl Scenario {
    /// Parses and validates in one step.
    pub fn from_json(text: &str) -> Result<(Scenario, Model)> {
        let s = parse_scenario(text)?;
        let model = s.validate()?;
        Ok((s, model))
    }

    pub fn to_json_pretty(&self) -> String {
        // Serializing plain data with string keys cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
