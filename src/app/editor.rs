//! The scenario being edited: text buffers per matrix, the working scenario they parse into,
//! per-field errors (the parser's or the core's validation message), the last valid scenario
//! (never destroyed by an invalid edit), dimension changes that keep every matrix consistent,
//! and undo/redo. State handling only; the drawing is in `editor_ui.rs`.

use std::collections::BTreeMap;

use sporadic_core::CoreError;
use sporadic_core::scenario::{Rows, Scenario};

use super::matrix_text::{parse_matrix, parse_vector, to_matlab, vector_text};

/// The matrix fields, in display order, with their paths in the scenario.
pub const PLANT_FIELDS: [&str; 5] = ["plant.A", "plant.B", "plant.E", "plant.C", "plant.F"];
pub const REGULATOR_FIELDS: [&str; 7] = [
    "internal_model.G1",
    "internal_model.G2",
    "internal_model.K",
    "stabilizer.A",
    "stabilizer.B",
    "stabilizer.C",
    "stabilizer.D",
];
pub const OBSERVER_FIELDS: [&str; 2] = ["observer.Q", "observer.W"];
pub const VECTOR_FIELDS: [&str; 2] = ["simulation.initial.x_p", "simulation.initial.w"];

/// The matrix at `key` (None when that part of the scenario is absent).
pub fn get_matrix<'a>(s: &'a Scenario, key: &str) -> Option<&'a Rows> {
    Some(match key {
        "plant.A" => &s.plant.a,
        "plant.B" => &s.plant.b,
        "plant.E" => &s.plant.e,
        "plant.C" => &s.plant.c,
        "plant.F" => &s.plant.f,
        "exosystem.S" => &s.exosystem.s,
        "internal_model.G1" => &s.internal_model.as_ref()?.g1,
        "internal_model.G2" => &s.internal_model.as_ref()?.g2,
        "internal_model.K" => &s.internal_model.as_ref()?.k,
        "stabilizer.A" => &s.stabilizer.as_ref()?.a,
        "stabilizer.B" => &s.stabilizer.as_ref()?.b,
        "stabilizer.C" => &s.stabilizer.as_ref()?.c,
        "stabilizer.D" => &s.stabilizer.as_ref()?.d,
        "observer.Q" => &s.observer.as_ref()?.q,
        "observer.W" => &s.observer.as_ref()?.w,
        _ => return None,
    })
}

fn get_matrix_mut<'a>(s: &'a mut Scenario, key: &str) -> Option<&'a mut Rows> {
    Some(match key {
        "plant.A" => &mut s.plant.a,
        "plant.B" => &mut s.plant.b,
        "plant.E" => &mut s.plant.e,
        "plant.C" => &mut s.plant.c,
        "plant.F" => &mut s.plant.f,
        "exosystem.S" => &mut s.exosystem.s,
        "internal_model.G1" => &mut s.internal_model.as_mut()?.g1,
        "internal_model.G2" => &mut s.internal_model.as_mut()?.g2,
        "internal_model.K" => &mut s.internal_model.as_mut()?.k,
        "stabilizer.A" => &mut s.stabilizer.as_mut()?.a,
        "stabilizer.B" => &mut s.stabilizer.as_mut()?.b,
        "stabilizer.C" => &mut s.stabilizer.as_mut()?.c,
        "stabilizer.D" => &mut s.stabilizer.as_mut()?.d,
        "observer.Q" => &mut s.observer.as_mut()?.q,
        "observer.W" => &mut s.observer.as_mut()?.w,
        _ => return None,
    })
}

/// The longest text a matrix field takes (characters): a 24×24 matrix of full-precision
/// numbers is about 13 000. Longer pastes are cut by the field and refused here, so a 10 MB
/// paste costs nothing.
pub const MAX_FIELD_CHARS: usize = 20_000;

/// Everything undo restores.
#[derive(Clone, Debug, PartialEq)]
struct Snapshot {
    scenario: Scenario,
    texts: BTreeMap<String, String>,
    stash: Option<Scenario>,
}

/// The dimensions (n_p, m, p, q) of a scenario's plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    pub n_p: usize,
    pub m: usize,
    pub p: usize,
    pub q: usize,
}

pub fn dims_of(s: &Scenario) -> Dims {
    Dims {
        n_p: s.plant.a.len(),
        m: s.plant.b.first().map_or(0, Vec::len),
        p: s.plant.c.len(),
        q: s.exosystem.s.len(),
    }
}

fn resized(m: &Rows, rows: usize, cols: usize) -> Rows {
    (0..rows)
        .map(|i| {
            (0..cols)
                .map(|j| m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0))
                .collect()
        })
        .collect()
}

pub struct Editor {
    /// The working copy: what the fields say, valid or not.
    pub scenario: Scenario,
    /// The last scenario that passed validation: what jobs run on.
    pub last_valid: Scenario,
    texts: BTreeMap<String, String>,
    parse_errors: BTreeMap<String, String>,
    /// The core's validation error of the working copy, if any.
    pub validation: Option<CoreError>,
    /// Something to tell the user after an edit (e.g. the regulator was reset).
    pub notice: Option<String>,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    last_edit: Option<(String, f64)>,
    /// Given regulator parts set aside when switching to automatic design.
    stash: Option<Scenario>,
    /// Counts the changes of `last_valid` (every job is stamped with it, so a result whose
    /// revision is not the current one is known to be stale).
    revision: u64,
}

impl Editor {
    pub fn new(scenario: Scenario) -> Self {
        let mut e = Self {
            last_valid: scenario.clone(),
            scenario,
            texts: BTreeMap::new(),
            parse_errors: BTreeMap::new(),
            validation: None,
            notice: None,
            undo: Vec::new(),
            redo: Vec::new(),
            last_edit: None,
            stash: None,
            revision: 0,
        };
        e.refresh_texts();
        e.revalidate();
        e
    }

    /// Replaces the whole scenario (preset, import, share link), as one undoable step.
    pub fn load(&mut self, scenario: Scenario) {
        self.push_undo(None, 0.0);
        self.revision += 1;
        self.scenario = scenario;
        self.parse_errors.clear();
        self.stash = None;
        self.refresh_texts();
        self.revalidate();
    }

    fn refresh_texts(&mut self) {
        self.texts.clear();
        let keys = PLANT_FIELDS
            .iter()
            .chain(["exosystem.S"].iter())
            .chain(REGULATOR_FIELDS.iter())
            .chain(OBSERVER_FIELDS.iter());
        for key in keys {
            if let Some(m) = get_matrix(&self.scenario, key) {
                self.texts.insert(key.to_string(), to_matlab(m));
            }
        }
        let init = self
            .scenario
            .simulation
            .as_ref()
            .and_then(|s| s.initial.as_ref());
        let xp = init
            .and_then(|i| i.x_p.clone())
            .unwrap_or_else(|| vec![0.0; dims_of(&self.scenario).n_p]);
        let w = init
            .and_then(|i| i.w.clone())
            .unwrap_or_else(|| vec![0.0; dims_of(&self.scenario).q]);
        self.texts.insert(VECTOR_FIELDS[0].into(), vector_text(&xp));
        self.texts.insert(VECTOR_FIELDS[1].into(), vector_text(&w));
    }

    /// Validates the working copy; a valid one becomes `last_valid`.
    pub fn revalidate(&mut self) {
        self.validation = if self.parse_errors.is_empty() {
            self.scenario.validate().err()
        } else {
            None
        };
        if self.parse_errors.is_empty()
            && self.validation.is_none()
            && self.last_valid != self.scenario
        {
            self.last_valid = self.scenario.clone();
            self.revision += 1;
        }
    }

    /// The revision of `last_valid`: it changes whenever what jobs run on changes.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn is_valid(&self) -> bool {
        self.parse_errors.is_empty() && self.validation.is_none()
    }

    pub fn text(&self, key: &str) -> Option<&String> {
        self.texts.get(key)
    }

    /// The error to show next to `key`: its parse error, or the core's message if it names it.
    pub fn error_for(&self, key: &str) -> Option<String> {
        if let Some(e) = self.parse_errors.get(key) {
            return Some(e.clone());
        }
        match &self.validation {
            Some(CoreError::Shape { field, .. } | CoreError::Invalid { field, .. })
                if field == key
                    || field.starts_with(&format!("{key}."))
                    || key.starts_with(&format!("{field}.")) =>
            {
                self.validation.as_ref().map(|e| e.to_string())
            }
            _ => None,
        }
    }

    /// A validation error that no field shows.
    pub fn unplaced_error(&self) -> Option<String> {
        let e = self.validation.as_ref()?;
        let field = match e {
            CoreError::Shape { field, .. } | CoreError::Invalid { field, .. } => field.clone(),
            _ => String::new(),
        };
        let placed = self.texts.keys().any(|k| {
            k == &field
                || field.starts_with(&format!("{k}."))
                || k.starts_with(&format!("{field}."))
        });
        (!placed).then(|| e.to_string())
    }

    /// The user typed `text` into the field `key` at time `now` (seconds).
    pub fn edit_text(&mut self, key: &str, text: String, now: f64) {
        if text.chars().count() > MAX_FIELD_CHARS {
            self.notice = Some(format!(
                "{key}: the text given ({} characters) is longer than a matrix field takes \
                 ({MAX_FIELD_CHARS}); the field keeps its text",
                text.chars().count()
            ));
            return;
        }
        self.push_undo(Some(key), now);
        self.texts.insert(key.to_string(), text.clone());
        let parsed: Result<(), String> = if VECTOR_FIELDS.contains(&key) {
            parse_vector(&text).map(|v| {
                let sim = self
                    .scenario
                    .simulation
                    .get_or_insert_with(Default::default);
                let init = sim
                    .initial
                    .get_or_insert(sporadic_core::scenario::InitialSpec { x_p: None, w: None });
                if key.ends_with("x_p") {
                    init.x_p = Some(v)
                } else {
                    init.w = Some(v)
                }
            })
        } else {
            parse_matrix(&text).and_then(|m| match get_matrix_mut(&mut self.scenario, key) {
                Some(slot) => {
                    *slot = m;
                    Ok(())
                }
                None => Err(format!("{key} is not part of this scenario")),
            })
        };
        match parsed {
            Ok(()) => {
                self.parse_errors.remove(key);
            }
            Err(e) => {
                self.parse_errors.insert(key.to_string(), e);
            }
        }
        // A field holds at most MAX_FIELD_CHARS: a longer paste arrives cut.
        if text.chars().count() == MAX_FIELD_CHARS {
            self.notice = Some(format!(
                "{key}: the field holds at most {MAX_FIELD_CHARS} characters, so a longer paste \
                 was cut; Undo restores the previous text"
            ));
        }
        self.revalidate();
    }

    /// Applies a change to the working scenario (sliders, settings), as an undoable step
    /// grouped with rapid changes of the same `group`.
    pub fn modify(&mut self, group: &str, now: f64, change: impl FnOnce(&mut Scenario)) {
        self.push_undo(Some(group), now);
        change(&mut self.scenario);
        self.revalidate();
    }

    /// Changes (n_p, m, p, q), padding with zeros or truncating every plant matrix. A given
    /// regulator and observer were designed for the old dimensions: they are dropped (the
    /// regulator is then designed automatically) and the user is told.
    pub fn set_dims(&mut self, d: Dims, now: f64) {
        let old = dims_of(&self.scenario);
        if d == old || d.n_p == 0 || d.m == 0 || d.p == 0 || d.q == 0 {
            return;
        }
        self.push_undo(Some("dims"), now);
        let s = &mut self.scenario;
        s.plant.a = resized(&s.plant.a, d.n_p, d.n_p);
        s.plant.b = resized(&s.plant.b, d.n_p, d.m);
        s.plant.e = resized(&s.plant.e, d.n_p, d.q);
        s.plant.c = resized(&s.plant.c, d.p, d.n_p);
        s.plant.f = resized(&s.plant.f, d.p, d.q);
        s.exosystem.s = resized(&s.exosystem.s, d.q, d.q);
        // A regulator set aside for the old dimensions does not fit the new ones either.
        self.stash = None;
        if s.internal_model.is_some() || s.stabilizer.is_some() || s.observer.is_some() {
            s.internal_model = None;
            s.stabilizer = None;
            s.observer = None;
            self.notice = Some("dimensions changed: the given regulator and observer no longer fit and were removed; the regulator is designed automatically".into());
        }
        if let Some(init) = s.simulation.as_mut().and_then(|x| x.initial.as_mut()) {
            init.x_p = init.x_p.as_ref().map(|v| {
                (0..d.n_p)
                    .map(|i| v.get(i).copied().unwrap_or(0.0))
                    .collect()
            });
            init.w = init
                .w
                .as_ref()
                .map(|v| (0..d.q).map(|i| v.get(i).copied().unwrap_or(0.0)).collect());
        }
        self.parse_errors.clear();
        self.refresh_texts();
        self.revalidate();
    }

    /// Switches between the given regulator (internal model and stabilizer as in the file)
    /// and the automatic design; the given parts are kept aside to switch back.
    pub fn set_automatic_regulator(&mut self, automatic: bool, now: f64) {
        let has_given = self.scenario.internal_model.is_some();
        if automatic != has_given {
            return;
        }
        self.push_undo(Some("regulator"), now);
        if automatic {
            self.stash = Some(self.scenario.clone());
            self.scenario.internal_model = None;
            self.scenario.stabilizer = None;
            self.scenario.observer = None;
        } else if let Some(st) = self.stash.take() {
            self.scenario.internal_model = st.internal_model;
            self.scenario.stabilizer = st.stabilizer;
            self.scenario.observer = st.observer;
        }
        for key in REGULATOR_FIELDS.iter().chain(OBSERVER_FIELDS.iter()) {
            self.parse_errors.remove(*key);
        }
        self.refresh_texts();
        self.revalidate();
    }

    /// Drops a given observer (so jobs synthesize one).
    pub fn clear_observer(&mut self, now: f64) {
        if self.scenario.observer.is_some() {
            self.push_undo(Some("observer"), now);
            self.scenario.observer = None;
            for key in OBSERVER_FIELDS {
                self.parse_errors.remove(key);
                self.texts.remove(key);
            }
            self.revalidate();
        }
    }

    fn push_undo(&mut self, group: Option<&str>, now: f64) {
        let grouped =
            matches!((&self.last_edit, group), (Some((g, t)), Some(k)) if g == k && now - t < 1.0);
        self.last_edit = group.map(|g| (g.to_string(), now));
        if grouped {
            return;
        }
        self.undo.push(self.snapshot());
        if self.undo.len() > 200 {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            scenario: self.scenario.clone(),
            texts: self.texts.clone(),
            stash: self.stash.clone(),
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    pub fn undo(&mut self) {
        if let Some(s) = self.undo.pop() {
            self.redo.push(self.snapshot());
            self.restore(s);
        }
    }

    pub fn redo(&mut self) {
        if let Some(s) = self.redo.pop() {
            self.undo.push(self.snapshot());
            self.restore(s);
        }
    }

    fn restore(&mut self, s: Snapshot) {
        self.scenario = s.scenario;
        self.texts = s.texts;
        self.stash = s.stash;
        self.last_edit = None;
        // Re-derive the parse errors of the restored texts.
        self.parse_errors.clear();
        for (k, t) in &self.texts {
            let bad = if VECTOR_FIELDS.contains(&k.as_str()) {
                parse_vector(t).err()
            } else {
                parse_matrix(t).err()
            };
            if let Some(e) = bad {
                self.parse_errors.insert(k.clone(), e);
            }
        }
        self.revalidate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example1() -> Scenario {
        Scenario::from_json(include_str!("../../assets/presets/example1.json"))
            .expect("preset")
            .0
    }

    #[test]
    fn an_invalid_edit_keeps_the_text_and_the_last_valid_scenario() {
        let mut e = Editor::new(example1());
        let before = e.last_valid.clone();
        e.edit_text("plant.C", "[0.1 0 0]".into(), 0.0);
        assert_eq!(e.text("plant.C").map(String::as_str), Some("[0.1 0 0]"));
        assert_eq!(
            e.error_for("plant.C").as_deref(),
            Some("plant.C: expected 1×2 (p × n_p), got 1×3")
        );
        assert_eq!(e.last_valid, before);
        e.edit_text("plant.C", "[0.1 x]".into(), 5.0);
        assert_eq!(
            e.error_for("plant.C").as_deref(),
            Some("'x' is not a number")
        );
        e.edit_text("plant.C", "[0.2 0]".into(), 10.0);
        assert!(e.is_valid());
        assert_eq!(e.last_valid.plant.c, vec![vec![0.2, 0.0]]);
    }

    #[test]
    fn undo_and_redo_restore_texts_and_errors() {
        let mut e = Editor::new(example1());
        e.edit_text("plant.A", "[-3 1; 0 0.8]".into(), 0.0);
        e.edit_text("plant.C", "oops".into(), 5.0);
        assert!(!e.is_valid());
        e.undo();
        assert!(e.is_valid());
        assert_eq!(e.scenario.plant.a[0][0], -3.0);
        e.undo();
        assert_eq!(e.scenario.plant.a[0][0], -2.0);
        e.redo();
        e.redo();
        assert_eq!(e.text("plant.C").map(String::as_str), Some("oops"));
        assert!(e.error_for("plant.C").is_some());
    }

    #[test]
    fn the_given_regulator_comes_back_after_undo_but_not_after_a_dimension_change() {
        let mut e = Editor::new(example1());
        e.set_automatic_regulator(true, 0.0);
        e.set_automatic_regulator(false, 5.0);
        assert!(e.scenario.internal_model.is_some());
        e.undo();
        assert!(e.scenario.internal_model.is_none());
        e.set_automatic_regulator(false, 10.0);
        assert!(
            e.scenario.internal_model.is_some(),
            "the set-aside regulator survives undo"
        );
        e.set_automatic_regulator(true, 15.0);
        e.set_dims(
            Dims {
                n_p: 3,
                m: 1,
                p: 1,
                q: 2,
            },
            20.0,
        );
        e.set_automatic_regulator(false, 25.0);
        assert!(
            e.scenario.internal_model.is_none(),
            "a regulator for the old size is not restored"
        );
        assert!(e.is_valid());
    }

    #[test]
    fn changing_dimensions_keeps_every_matrix_consistent() {
        let mut e = Editor::new(example1());
        e.set_dims(
            Dims {
                n_p: 3,
                m: 1,
                p: 1,
                q: 2,
            },
            0.0,
        );
        assert!(e.is_valid(), "{:?}", e.validation);
        assert_eq!(e.scenario.plant.a.len(), 3);
        assert_eq!(e.scenario.plant.c[0].len(), 3);
        assert!(e.scenario.internal_model.is_none() && e.notice.is_some());
    }
}
