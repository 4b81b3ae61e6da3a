//! `sporadic-cli`: the headless command line over sporadic-core (contract: docs/scenario.md).
//! stdout carries one JSON object; stderr carries human messages. Exit status 0 when the
//! command ran (an infeasible LMI is a result), 2 for invalid input, 1 for an internal
//! failure. A panic is caught and reported as an internal failure.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use serde_json::{Map, Value, json};
use sporadic_core::job::{Job, JobOutput, run, solver_identity};
use sporadic_core::scenario::{Scenario, parse_scenario};
use sporadic_core::{CancelToken, CoreError, ErrorKind, Progress, SimulationOverrides};

#[derive(Parser, Debug)]
#[command(
    name = "sporadic-cli",
    version = long_version(),
    about = "Output regulators for plants sampled at Poisson instants: check, design, verify",
    long_about = "Output regulators for plants whose output is measured at Poisson-distributed instants \
                  (Basu, Ferrante, Fiacchini, EJC 2023). Reads a scenario file (JSON, docs/scenario.md) and \
                  prints one JSON object on stdout. Exit status: 0 ran, 2 invalid input, 1 internal failure."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Assumptions, dimensions, regulator equations and the extended closed loop.
    Check { scenario: PathBuf },
    /// Synthesize Q, W from LMI (23) at (λ, γ) and verify them exactly.
    Synth {
        scenario: PathBuf,
        /// λ, overriding sampling.rate.
        #[arg(long, allow_negative_numbers = true)]
        sampling_rate: Option<f64>,
        /// γ, overriding synthesis.decay_rate.
        #[arg(long, allow_negative_numbers = true)]
        decay_rate: Option<f64>,
    },
    /// Largest certified γ for λ (bisection).
    MaxDecay {
        scenario: PathBuf,
        #[arg(long, allow_negative_numbers = true)]
        sampling_rate: Option<f64>,
    },
    /// Smallest certified λ for γ.
    MinRate {
        scenario: PathBuf,
        #[arg(long, allow_negative_numbers = true)]
        decay_rate: f64,
    },
    /// λ_min(γ) on a uniform γ grid, ends included.
    Curve {
        scenario: PathBuf,
        #[arg(long, allow_negative_numbers = true)]
        decay_from: f64,
        #[arg(long, allow_negative_numbers = true)]
        decay_to: f64,
        #[arg(long)]
        points: usize,
        /// Worker threads (default: all cores). The answer does not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Also the λ at which an observer optimized for the exact rate reaches each γ (an
        /// upper estimate of the exact-optimal λ_min, docs/math.md §12).
        #[arg(long)]
        optimized: bool,
    },
    /// The best observer of this structure: maximize the exact mean-square rate over (Q, W)
    /// at λ under a sampling process, from the LMI design (or the scenario's observer).
    Optimize {
        scenario: PathBuf,
        #[arg(long, allow_negative_numbers = true)]
        sampling_rate: Option<f64>,
        /// The process to design for (default: the scenario's): poisson, periodic, uniform,
        /// erlang, pareto (refused: no exponential rate exists).
        #[arg(long, value_parser = ["poisson", "periodic", "uniform", "erlang", "pareto"])]
        process: Option<String>,
        /// Erlang k or Pareto α.
        #[arg(long, allow_negative_numbers = true)]
        shape: Option<f64>,
        /// ‖(Q, W)‖_F at most this (default: 10 × the start's); needed under periodic
        /// sampling, where deadbeat observers make the rate unbounded.
        #[arg(long, allow_negative_numbers = true)]
        gain_bound: Option<f64>,
    },
    /// A fixed design's exact rate as the true mean sampling rate varies (log grid), for every
    /// process kind at the same mean.
    Robustness {
        scenario: PathBuf,
        #[arg(long, allow_negative_numbers = true)]
        rate_from: f64,
        #[arg(long, allow_negative_numbers = true)]
        rate_to: f64,
        #[arg(long)]
        points: usize,
        #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
        format: String,
    },
    /// Exact verification of the scenario's observer (Q, W).
    Verify { scenario: PathBuf },
    /// Monte-Carlo of the sampled closed loop, exact between samples.
    Simulate {
        scenario: PathBuf,
        #[arg(long)]
        paths: Option<usize>,
        #[arg(long, allow_negative_numbers = true)]
        horizon: Option<f64>,
        #[arg(long)]
        seed: Option<u64>,
        #[arg(long, allow_negative_numbers = true)]
        step: Option<f64>,
        /// poisson (the theory), periodic, uniform, erlang, pareto.
        #[arg(long, value_parser = ["poisson", "periodic", "uniform", "erlang", "pareto"])]
        process: Option<String>,
        /// Erlang k or Pareto α.
        #[arg(long, allow_negative_numbers = true)]
        shape: Option<f64>,
        /// Also run the zero-order-hold baseline on the same sampling sequences.
        #[arg(long, value_parser = ["zoh", "none"])]
        baseline: Option<String>,
        /// Worker threads (default: all cores). The answer does not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Paths whose full trajectories are returned (default 5).
        #[arg(long)]
        displayed_paths: Option<usize>,
        #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
        format: String,
    },
}

fn long_version() -> String {
    format!(
        "{} ({} {})",
        sporadic_core::VERSION,
        sporadic_core::sdp::SOLVER_NAME,
        sporadic_core::sdp::SOLVER_VERSION
    )
}

/// Why the command did not produce an answer.
enum Failure {
    Input(String),
    Internal(String),
}

impl From<CoreError> for Failure {
    fn from(e: CoreError) -> Self {
        match e.kind() {
            ErrorKind::Input => Failure::Input(e.to_string()),
            ErrorKind::Internal | ErrorKind::Cancelled => Failure::Internal(e.to_string()),
        }
    }
}

/// The scenario or job field each flag sets: a core error about that field also names the
/// flag the value came from ("simulation.paths (--paths): …").
const FLAG_FIELDS: &[(&str, &str)] = &[
    ("--sampling-rate", "sampling.rate"),
    ("--decay-rate", "synthesis.decay_rate"),
    ("--decay-from", "curve.decay_from"),
    ("--decay-to", "curve.decay_to"),
    ("--points", "curve.points"),
    ("--threads", "threads"),
    ("--paths", "simulation.paths"),
    ("--horizon", "simulation.horizon"),
    ("--step", "simulation.step"),
    ("--seed", "simulation.seed"),
    ("--shape", "simulation.process.shape"),
    ("--displayed-paths", "simulation.displayed_paths"),
    ("--gain-bound", "gain_bound"),
    ("--rate-from", "rate_from"),
    ("--rate-to", "rate_to"),
    ("--points", "points"),
];

/// The flags of a command that were given.
fn given_flags(command: &Command) -> Vec<&'static str> {
    let mut out = Vec::new();
    let mut add = |given: bool, flag: &'static str| {
        if given {
            out.push(flag)
        }
    };
    match command {
        Command::Check { .. } | Command::Verify { .. } => {}
        Command::Synth {
            sampling_rate,
            decay_rate,
            ..
        } => {
            add(sampling_rate.is_some(), "--sampling-rate");
            add(decay_rate.is_some(), "--decay-rate");
        }
        Command::MaxDecay { sampling_rate, .. } => add(sampling_rate.is_some(), "--sampling-rate"),
        Command::MinRate { .. } => add(true, "--decay-rate"),
        Command::Curve { threads, .. } => {
            add(true, "--decay-from");
            add(true, "--decay-to");
            add(true, "--points");
            add(threads.is_some(), "--threads");
        }
        Command::Optimize {
            sampling_rate,
            shape,
            gain_bound,
            ..
        } => {
            add(sampling_rate.is_some(), "--sampling-rate");
            add(shape.is_some(), "--shape");
            add(gain_bound.is_some(), "--gain-bound");
        }
        Command::Robustness { .. } => {
            add(true, "--rate-from");
            add(true, "--rate-to");
            add(true, "--points");
        }
        Command::Simulate {
            paths,
            horizon,
            seed,
            step,
            shape,
            threads,
            displayed_paths,
            ..
        } => {
            add(paths.is_some(), "--paths");
            add(horizon.is_some(), "--horizon");
            add(seed.is_some(), "--seed");
            add(step.is_some(), "--step");
            add(shape.is_some(), "--shape");
            add(threads.is_some(), "--threads");
            add(displayed_paths.is_some(), "--displayed-paths");
        }
    }
    out
}

/// A core error whose field a given flag set, with the flag added to the field.
fn name_flag(e: CoreError, given: &[&str]) -> CoreError {
    let flag = e.field().and_then(|field| {
        FLAG_FIELDS
            .iter()
            .find(|(flag, f)| *f == field && given.contains(flag))
            .map(|(flag, _)| *flag)
    });
    match (flag, e) {
        (Some(flag), CoreError::Invalid { field, message }) => CoreError::Invalid {
            field: format!("{field} ({flag})"),
            message,
        },
        (
            Some(flag),
            CoreError::Shape {
                field,
                expected,
                got,
            },
        ) => CoreError::Shape {
            field: format!("{field} ({flag})"),
            expected,
            got,
        },
        (_, e) => e,
    }
}

fn load(path: &PathBuf) -> Result<Scenario, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::Input(format!(
            "{}: cannot read the scenario file: {e}",
            path.display()
        ))
    })?;
    parse_scenario(&text).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

fn job_of(command: Command) -> Result<Job, Failure> {
    Ok(match command {
        Command::Check { scenario } => Job::Check {
            scenario: load(&scenario)?,
        },
        Command::Synth {
            scenario,
            sampling_rate,
            decay_rate,
        } => Job::Synthesize {
            scenario: load(&scenario)?,
            sampling_rate,
            decay_rate,
        },
        Command::MaxDecay {
            scenario,
            sampling_rate,
        } => Job::MaxDecay {
            scenario: load(&scenario)?,
            sampling_rate,
        },
        Command::MinRate {
            scenario,
            decay_rate,
        } => Job::MinRate {
            scenario: load(&scenario)?,
            decay_rate,
        },
        Command::Curve {
            scenario,
            decay_from,
            decay_to,
            points,
            threads,
            optimized,
        } => Job::Curve {
            scenario: load(&scenario)?,
            decay_from,
            decay_to,
            points,
            threads,
            optimized,
        },
        Command::Optimize {
            scenario,
            sampling_rate,
            process,
            shape,
            gain_bound,
        } => Job::Optimize {
            scenario: load(&scenario)?,
            sampling_rate,
            // clap has restricted it to the documented values.
            process: process.as_deref().and_then(sporadic_core::job::parse_kind),
            shape,
            gain_bound,
        },
        Command::Robustness {
            scenario,
            rate_from,
            rate_to,
            points,
            ..
        } => Job::Robustness {
            scenario: load(&scenario)?,
            rate_from,
            rate_to,
            points,
        },
        Command::Verify { scenario } => Job::Verify {
            scenario: load(&scenario)?,
        },
        Command::Simulate {
            scenario,
            paths,
            horizon,
            seed,
            step,
            process,
            shape,
            baseline,
            threads,
            displayed_paths,
            ..
        } => {
            // clap has already restricted both to their documented values.
            let process = process
                .map(|k| serde_json::from_value(Value::String(k)))
                .transpose()
                .map_err(|e| Failure::Input(format!("--process: {e}")))?;
            let baseline = baseline
                .map(|k| serde_json::from_value(Value::String(k)))
                .transpose()
                .map_err(|e| Failure::Input(format!("--baseline: {e}")))?;
            let overrides = SimulationOverrides {
                paths,
                horizon,
                seed,
                step,
                process,
                shape,
                baseline,
                threads,
                displayed_paths,
            };
            Job::Simulate {
                scenario: load(&scenario)?,
                overrides,
            }
        }
    })
}

/// The answer object: the report's keys plus `version`, `command` and, where a solver ran, its
/// name and version.
fn answer(job: &Job, output: JobOutput) -> Result<Value, Failure> {
    let (report, used_solver) = match output {
        JobOutput::Check(r) => (serde_json::to_value(r), false),
        JobOutput::Synthesis(r) => (serde_json::to_value(r), true),
        JobOutput::MaxDecay(r) => (serde_json::to_value(r), true),
        JobOutput::MinRate(r) => (serde_json::to_value(r), true),
        JobOutput::Curve(r) => (serde_json::to_value(r), true),
        JobOutput::Verify(r) => (serde_json::to_value(r), false),
        JobOutput::Simulation(r) => (serde_json::to_value(r), false),
        JobOutput::Optimize(r) => (serde_json::to_value(r), false),
        JobOutput::Robustness(r) => (serde_json::to_value(r), false),
    };
    let report = report.map_err(|e| Failure::Internal(format!("serializing the answer: {e}")))?;
    let mut out = Map::new();
    out.insert("version".into(), json!(sporadic_core::VERSION));
    out.insert("command".into(), json!(job.name()));
    if let Some(name) = &job.scenario().name {
        out.insert("scenario".into(), json!(name));
    }
    if let Value::Object(fields) = report {
        for (k, v) in fields {
            out.insert(k, v);
        }
    }
    if used_solver && !out.contains_key("solver") {
        out.insert("solver".into(), json!(solver_identity()));
    }
    Ok(Value::Object(out))
}

/// What the command prints on stdout.
enum Answer {
    Json(Value),
    Text(String),
}

fn execute(cli: Cli) -> Result<Answer, Failure> {
    let csv = matches!(&cli.command, Command::Simulate { format, .. } | Command::Robustness { format, .. } if format == "csv");
    let given = given_flags(&cli.command);
    let job = job_of(cli.command)?;
    let cancel = CancelToken::new();
    let mut progress = |p: Progress| {
        eprintln!("[{:3.0}%] {}", p.fraction * 100.0, p.message);
    };
    let output = run(&job, &cancel, &mut progress).map_err(|e| name_flag(e, &given))?;
    match (csv, &output) {
        (true, JobOutput::Simulation(r)) => return Ok(Answer::Text(r.to_csv())),
        (true, JobOutput::Robustness(r)) => return Ok(Answer::Text(r.to_csv())),
        _ => {}
    }
    answer(&job, output).map(Answer::Json)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are answers; anything else is a usage error (exit 2).
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = std::panic::catch_unwind(|| execute(cli));
    match result {
        Ok(Ok(answer)) => {
            // Buffered: stdout's own buffer is a line's (1 kB), and a Monte-Carlo's answer is
            // megabytes of JSON on one line (a write call per kilobyte otherwise).
            let mut stdout = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
            let written = match answer {
                Answer::Json(value) => serde_json::to_writer(&mut stdout, &value)
                    .map_err(std::io::Error::from)
                    .and_then(|_| writeln!(stdout)),
                Answer::Text(text) => stdout.write_all(text.as_bytes()),
            }
            .and_then(|_| stdout.flush());
            match written {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: writing the answer: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Ok(Err(Failure::Input(msg))) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Ok(Err(Failure::Internal(msg))) => {
            eprintln!("internal error: {msg}");
            ExitCode::from(1)
        }
        Err(_) => {
            eprintln!(
                "internal error: the computation panicked (a bug; please report it with the scenario)"
            );
            ExitCode::from(1)
        }
    }
}
