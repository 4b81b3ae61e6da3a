//! What the UI asks for. Panels draw and return commands; the app applies them after the
//! frame is drawn, so no action fires mid-draw and every action has one place where it runs.

/// The computations a user can start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Check,
    Synthesize,
    MaxDecay,
    MinRate,
    Curve,
    Verify,
    Simulate,
    /// The best observer of the structure: maximize the exact rate (docs/math.md §12).
    Optimize,
    /// The design's exact rate as the true rate and the process vary (docs/math.md §13).
    Robustness,
    /// A quick synthesis and small Monte-Carlo after λ or γ moved.
    Live,
}

impl Action {
    /// The button's label.
    pub fn label(self) -> &'static str {
        match self {
            Action::Check => "Check",
            Action::Synthesize => "Synthesize",
            Action::MaxDecay => "Max γ",
            Action::MinRate => "Min λ",
            Action::Curve => "λ(γ) curve",
            Action::Verify => "Verify",
            Action::Simulate => "Monte-Carlo",
            Action::Optimize => "Optimize",
            Action::Robustness => "Robustness",
            Action::Live => "Live step",
        }
    }

    /// The key that starts it when no text field has the keyboard.
    pub fn key(self) -> Option<egui::Key> {
        Some(match self {
            Action::Check => egui::Key::C,
            Action::Synthesize => egui::Key::S,
            Action::MaxDecay => egui::Key::G,
            Action::MinRate => egui::Key::L,
            Action::Curve => egui::Key::K,
            Action::Verify => egui::Key::V,
            Action::Simulate => egui::Key::M,
            Action::Optimize => egui::Key::O,
            Action::Robustness => egui::Key::B,
            Action::Live => return None,
        })
    }

    /// What it does, one line.
    pub fn help(self) -> &'static str {
        match self {
            Action::Check => "assumptions, regulator equations, regulator and 𝔄_c",
            Action::Synthesize => "Q, W from LMI (23) at (λ, γ), verified by the exact rate",
            Action::MaxDecay => "largest certified γ at λ",
            Action::MinRate => "smallest certified λ for γ",
            Action::Curve => "λ_min over a γ grid, with the bound every design obeys",
            Action::Verify => "exact mean-square verdict for the given (Q, W)",
            Action::Simulate => {
                "simulate paths exactly; the observer is the given one or a synthesized one"
            }
            Action::Optimize => {
                "maximize the exact mean-square rate over (Q, W) from the LMI design, under the scenario's sampling process"
            }
            Action::Robustness => {
                "the design's exact rate for true mean rates from λ/10 to 10λ, for every sampling process"
            }
            Action::Live => "re-synthesize and simulate a few paths after λ or γ moved",
        }
    }

    /// The buttons of the actions panel, in order.
    pub const BUTTONS: [Action; 9] = [
        Action::Check,
        Action::Synthesize,
        Action::Optimize,
        Action::Verify,
        Action::Simulate,
        Action::MaxDecay,
        Action::MinRate,
        Action::Curve,
        Action::Robustness,
    ];
}

/// Everything a panel can ask the app to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Run(Action),
    /// Check, then Verify (a given design) or Synthesize, then a Monte-Carlo.
    RunAll,
    Cancel,
    LoadPreset(&'static str),
    OpenFile,
    SaveScenario,
    CopyShareLink,
    ExportPlottedSeries,
    ExportSimulation,
    Screenshot,
    Undo,
    Redo,
    ResetLayout,
    SetTheme(super::settings::Theme),
    ShowWelcome(bool),
    ShowShortcuts(bool),
    /// Close the welcome card and put the keyboard in the first matrix.
    EditMatrices,
    ShowTab(super::settings::Tab),
    DismissError,
    /// Start the built-in tour of the paper.
    StartTour,
    /// Go to step i of the lesson being followed.
    LessonGo(usize),
    LessonEnd,
    /// Play (or pause) the first displayed path through time.
    Play(bool),
    /// Put the time cursor at t (seconds).
    Scrub(f64),
    SelectBlock(super::diagram::Block),
    ShowMath(bool),
}

/// Keyboard shortcuts of the menus, shown beside their entries.
pub mod shortcuts {
    use egui::{Key, KeyboardShortcut, Modifiers};

    pub const UNDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
    pub const REDO: KeyboardShortcut =
        KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z);
    pub const REDO_Y: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
    pub const OPEN: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
    pub const RUN_ALL: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::R);
    pub const CANCEL: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::Escape);
    /// A presenter's remote sends PageDown / PageUp.
    pub const NEXT_STEP: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::PageDown);
    pub const PREVIOUS_STEP: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::PageUp);
    pub const NEXT_STEP_ARROW: KeyboardShortcut =
        KeyboardShortcut::new(Modifiers::NONE, Key::ArrowRight);
    pub const PREVIOUS_STEP_ARROW: KeyboardShortcut =
        KeyboardShortcut::new(Modifiers::NONE, Key::ArrowLeft);
    pub const PLAY: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::P);
}
