//! `mm`: the mobile-manipulator toolkit's command-line tool.
//!
//! - `mm inspect ROBOT [--json]`: what the generator derived from a description.
//! - `mm generate ROBOT -o FILE`: the generated model as a standalone Rust file.
//! - `mm simulate SCENARIO.toml`: run controllers on a robot and write logs, figures, summary.
//! - `mm scenario init ROBOT -o S.toml [--trajectory circle|line|figure_eight]`: a scenario for
//!   a robot, scaled to it, that `mm simulate` runs as written.
//! - `mm sweep SCENARIO.toml --runs N [--shard K/N]`: Monte Carlo over the initial estimate,
//!   the initial offset and the noise level, in parallel; `mm sweep merge` combines slices.
//! - `mm animate RUN.csv -o run.gif [--robot ROBOT]`: a top view of a run as a GIF.
//! - `mm eval ROBOT --states FILE [--params standard|base]`: the model's quantities at states, as
//!   JSON, for external checks.
//!
//! Errors print one line on standard error and exit with status 2.

use clap::{Parser, Subcommand, ValueEnum};
use mm_codegen::{report, ParamSet};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mm",
    version,
    about = "Mobile-manipulator dynamics generator and tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Params {
    /// The standard parameters (10 per body, then any friction and actuator parameters).
    Standard,
    /// The base (minimal) parameters.
    Base,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Ordinary least squares.
    Ols,
    /// Weighted least squares (per joint, by the residual deviation of a first OLS fit).
    Wls,
    /// Physically consistent: every body's pseudo-inertia positive semidefinite.
    Consistent,
}

#[derive(Clone, Copy, ValueEnum)]
enum StrategyArg {
    /// Per quantity, the form with fewer counted operations.
    Auto,
    /// The expanded closed form of the Lagrangian for every quantity.
    Closed,
    /// The recursive algorithms for every quantity.
    Recursive,
}

impl From<StrategyArg> for mm_codegen::Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::Auto => mm_codegen::Strategy::Auto,
            StrategyArg::Closed => mm_codegen::Strategy::Closed,
            StrategyArg::Recursive => mm_codegen::Strategy::Recursive,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Print coordinates, wheels, locked joints, parameters, Property 2, op counts and timings.
    Inspect {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Print the description itself in the project's JSON format instead (self-contained:
        /// links, joints and options; it reads back as the same description). One that does not
        /// build as it is (a URDF that needs platform options) is written with a warning.
        #[arg(long, conflicts_with_all = ["json", "strategy"])]
        emit_json: bool,
        /// Closed form, recursion, or per quantity the cheaper (both counts are printed).
        #[arg(long, value_enum, default_value = "auto")]
        strategy: StrategyArg,
    },
    /// Write the generated model as a standalone Rust file (what `robot_model!` expands to).
    Generate {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// Output file.
        #[arg(short, long)]
        output: PathBuf,
        /// Name of the model type (default: from the robot's name, rtr_2_0 -> Rtr20).
        #[arg(long)]
        name: Option<String>,
        /// Closed form, recursion, or per quantity the cheaper.
        #[arg(long, value_enum, default_value = "auto")]
        strategy: StrategyArg,
    },
    /// Run a simulation scenario (robot, trajectory, controllers, gains, initial state) and
    /// write CSV logs, PNG figures and summary.json.
    Simulate {
        /// Scenario file (TOML); see scenarios/circle.toml.
        scenario: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Stop the run at the first control sample at or after this time (s) and write its
        /// checkpoint to --checkpoint (a sampled-data scenario of one run).
        #[arg(long, requires = "checkpoint")]
        stop_at: Option<f64>,
        /// The checkpoint file --stop-at writes (JSON: the plant state and the controller's
        /// snapshot).
        #[arg(long, requires = "stop_at")]
        checkpoint: Option<PathBuf>,
        /// Continue the scenario's run from a checkpoint that --stop-at wrote; its log starts
        /// at the checkpoint's sample.
        #[arg(long, conflicts_with = "stop_at")]
        resume: Option<PathBuf>,
    },
    /// Write scenario files (`mm scenario init ROBOT -o S.toml`).
    Scenario {
        #[command(subcommand)]
        command: ScenarioCommand,
    },
    /// Monte Carlo over the initial parameter estimate, initial offset and noise level: the
    /// success rate and the distribution of final errors (`mm sweep merge` combines slices).
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep {
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// Scenario file (TOML), optionally with a [sweep] table; see scenarios/sweep_circle.toml.
        #[arg(required = true)]
        scenario: Option<PathBuf>,
        /// Number of runs (default: the [sweep] table's runs, else 100).
        #[arg(long)]
        runs: Option<usize>,
        /// Run one slice K/N (1-based): the runs with index % N == K - 1.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Base seed (default: the [sweep] table's seed, else 1).
        #[arg(long)]
        seed: Option<u64>,
        /// Success threshold on the final |platform error| and |arm error| (default 1e-2).
        #[arg(long)]
        tolerance: Option<f64>,
        /// Simulated time per run (default: the scenario's t_end).
        #[arg(long)]
        t_end: Option<f64>,
        /// Output directory (default: `<scenario output>/sweep`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Animate a run: a top view of the platform and the arm, drawn from the description's
    /// geometry at the logged coordinates, over the desired path (a GIF).
    Animate {
        /// A run's CSV log (from `mm simulate` or the circle study).
        run: PathBuf,
        /// Output GIF.
        #[arg(short, long)]
        output: PathBuf,
        /// The robot description (default: the one the run's summary.json records).
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Seconds of the run to show, from its start.
        #[arg(long, default_value_t = 12.0)]
        seconds: f64,
        /// Frames per second.
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// Simulated seconds per second of animation.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Side of the square image, pixels.
        #[arg(long, default_value_t = 480)]
        size: u32,
    },
    /// Identify the base inertial parameters from measured data (a CSV of t, q:, qd:, qdd:,
    /// tau: columns): least squares with standard deviations, unidentifiable parameters and
    /// torque RMSE (see mm_tool::identify).
    Identify {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// The measured data (CSV).
        #[arg(long)]
        data: PathBuf,
        /// ols: ordinary least squares; wls: each joint weighted by its residual deviation;
        /// consistent: every body physical (positive semidefinite pseudo-inertia).
        #[arg(long, value_enum, default_value = "ols")]
        method: MethodArg,
        /// Low-pass cut-off (Hz) of the derivatives computed from positions (default: 10 Hz or
        /// a fifth of the sampling rate, the lower).
        #[arg(long)]
        cutoff: Option<f64>,
        /// Write the identified description (the project's JSON format: the description with
        /// inertial overrides) to this file.
        #[arg(short, long, conflicts_with = "validate")]
        output: Option<PathBuf>,
        /// Check an identified description (from -o) against the data instead of fitting.
        #[arg(long)]
        validate: Option<PathBuf>,
        /// Friction and actuator terms to identify with the inertial parameters, a
        /// comma-separated list of viscous, coulomb, offset, armature, or none (default: the
        /// description's, none unless its `actuators` block lists some).
        #[arg(long, value_parser = parse_terms)]
        friction: Option<mm_codegen::actuation::Terms>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Design an exciting periodic motion for identification: a Fourier series per joint that
    /// minimizes the condition number of the base regressor within the joints' limits; writes
    /// t, q:, qd:, qdd: over one period (see mm_tool::excite).
    Excite {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// The joints to move, comma-separated.
        #[arg(long, value_delimiter = ',', required = true)]
        joints: Vec<String>,
        /// The period, s.
        #[arg(long)]
        period: f64,
        /// The output CSV.
        #[arg(short, long)]
        output: PathBuf,
        /// Harmonics per joint.
        #[arg(long, default_value_t = 5)]
        harmonics: usize,
        /// Samples per second of the output.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Acceleration limit of every joint (rad/s^2 or m/s^2).
        #[arg(long, default_value_t = 10.0)]
        accel_limit: f64,
        /// Candidates the search evaluates.
        #[arg(long, default_value_t = 300)]
        evaluations: usize,
        /// Seed of the random start.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Evaluate G, Q*, C*, D*, F*, B*, C_k and Y_k at the states of a JSON file.
    Eval {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// JSON file {"states": [{"q": [..], "z": [..], "zd": [..], "zd_dot": [..]}, ...]}.
        #[arg(long)]
        states: PathBuf,
        /// Parameter set of Y_k and param_values.
        #[arg(long, value_enum, default_value = "standard")]
        params: Params,
    },
}

#[derive(Subcommand)]
enum ScenarioCommand {
    /// Write a scenario for a robot that `mm simulate` runs as written: the joint names and
    /// lengths from the description, a posture within the joints' limits, a platform path scaled
    /// to the base and within the wheels' velocity limits (a mobile base) or a sine of the arm (a
    /// fixed base), the initial state slightly off, the gains from the model
    /// (`gains = "model"`), sampled at 1 kHz, the description's limits on where it gives effort
    /// limits.
    Init {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// The scenario file to write (its robot path is relative to the file's directory).
        #[arg(short, long)]
        output: PathBuf,
        /// The platform's path: circle (the default), line or figure_eight (a mobile base).
        #[arg(long)]
        trajectory: Option<String>,
        /// The circle's radius or the figure eight's size, m (default: 5 times the base's size).
        #[arg(long, allow_negative_numbers = true)]
        radius: Option<f64>,
        /// The circle's or figure eight's rate, rad/s (default: 0.25, or lower to keep the
        /// wheels within half their velocity limits).
        #[arg(long, allow_negative_numbers = true)]
        rate: Option<f64>,
        /// The line's speed, m/s (default: the circle's speed, within the same limits).
        #[arg(long, allow_negative_numbers = true)]
        speed: Option<f64>,
        /// Simulated time, s (default 60).
        #[arg(long, allow_negative_numbers = true)]
        t_end: Option<f64>,
    },
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Combine shard files (or directories of shard-*.jsonl) into the sweep's report.
    Merge {
        /// Shard files or directories.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Where report.json and histogram.png go (default: the first file's directory).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Inspect {
            robot,
            emit_json: true,
            ..
        } => emit_json(&robot),
        Command::Inspect {
            robot,
            json,
            strategy,
            ..
        } => inspect(&robot, json, strategy),
        Command::Generate {
            robot,
            output,
            name,
            strategy,
        } => generate(&robot, &output, name, strategy),
        Command::Simulate {
            scenario,
            quiet,
            stop_at,
            checkpoint,
            resume,
        } => simulate(
            &scenario,
            quiet,
            stop_at,
            checkpoint.as_deref(),
            resume.as_deref(),
        ),
        Command::Scenario { command } => scenario(command),
        Command::Sweep {
            merge: Some(SweepCommand::Merge { paths, out }),
            ..
        } => {
            let (header, tally, dir) = mm_tool::sweep::merge(&paths)?;
            let dir = out.unwrap_or(dir);
            let r = mm_tool::sweep::write_report(&dir, &header, &tally)?;
            Ok(format!(
                "{}report and histogram in {}",
                mm_tool::sweep::to_text(&r),
                dir.display()
            ))
        }
        Command::Sweep {
            merge: None,
            scenario,
            runs,
            shard,
            seed,
            tolerance,
            t_end,
            out,
            quiet,
        } => {
            let opts = mm_tool::sweep::Options {
                runs,
                shard: shard
                    .as_deref()
                    .map(mm_tool::sweep::Shard::parse)
                    .transpose()?,
                seed,
                tolerance,
                t_end,
                out,
            };
            let scenario = scenario.ok_or("sweep: a scenario file is needed")?;
            sweep(&scenario, &opts, quiet)
        }
        Command::Animate {
            run,
            output,
            robot,
            seconds,
            fps,
            speed,
            size,
        } => {
            let opts = mm_tool::animate::Options {
                seconds,
                fps,
                speed,
                size,
            };
            animate(&run, &output, robot, &opts)
        }
        Command::Identify {
            robot,
            data,
            method,
            cutoff,
            output,
            validate,
            friction,
            json,
        } => {
            let method = match method {
                MethodArg::Ols => mm_tool::identify::Method::Ols,
                MethodArg::Wls => mm_tool::identify::Method::Wls,
                MethodArg::Consistent => mm_tool::identify::Method::Consistent,
            };
            identify(
                &mm_tool::identify::Request {
                    robot: &robot,
                    data: &data,
                    method,
                    cutoff,
                    output: output.as_deref(),
                    validate: validate.as_deref(),
                    friction,
                },
                json,
            )
        }
        Command::Excite {
            robot,
            joints,
            period,
            output,
            harmonics,
            rate,
            accel_limit,
            evaluations,
            seed,
        } => {
            let spec = mm_tool::excite::ExciteSpec {
                joints: Vec::new(),
                period,
                harmonics,
                accel_limit,
                evaluations,
                seed,
            };
            excite(&robot, &joints, spec, rate, &output)
        }
        Command::Eval {
            robot,
            states,
            params,
        } => eval(&robot, &states, params),
    }
}

/// `mm generate`.
fn generate(
    robot: &std::path::Path,
    output: &std::path::Path,
    name: Option<String>,
    strategy: StrategyArg,
) -> Result<String, String> {
    let opts = mm_codegen::GenerateOptions {
        type_name: name,
        strategy: strategy.into(),
        ..Default::default()
    };
    let code = mm_codegen::generate_file(robot, &opts).map_err(|e| e.to_string())?;
    std::fs::write(output, code)
        .map_err(|e| format!("{}: cannot write file: {e}", output.display()))?;
    Ok(format!("wrote {}", output.display()))
}

/// `mm eval`.
fn eval(
    robot: &std::path::Path,
    states: &std::path::Path,
    params: Params,
) -> Result<String, String> {
    let text = std::fs::read_to_string(states)
        .map_err(|e| format!("{}: cannot read file: {e}", states.display()))?;
    let parsed = report::parse_states(&text, states).map_err(|e| e.to_string())?;
    let model = mm_codegen::load_model(robot).map_err(|e| e.to_string())?;
    let set = match params {
        Params::Standard => ParamSet::Standard,
        Params::Base => ParamSet::Base,
    };
    let out = report::evaluate(&model, &parsed, set, states).map_err(|e| e.to_string())?;
    serde_json::to_string(&out).map_err(|e| e.to_string())
}

/// `mm inspect --emit-json`: the description in the project's JSON format. A description
/// that parses but does not build as it is (a URDF that needs a JSON file's platform options,
/// say) is written all the same, with the reason on standard error, so that the JSON file can
/// be completed; the mechanism's warnings go to standard error too.
fn emit_json(robot: &std::path::Path) -> Result<String, String> {
    let desc = mm_codegen::load_description(robot).map_err(|e| e.to_string())?;
    match mm_codegen::mechanism::build(&desc) {
        Ok(m) => {
            for w in &m.warnings {
                eprintln!("warning: {w}");
            }
        }
        Err(e) => eprintln!(
            "warning: {e} (written as it is: complete the JSON file, then `mm inspect` it)"
        ),
    }
    mm_codegen::json_write::to_json_string(&desc).map_err(|e| format!("{}: {e}", robot.display()))
}

/// `mm inspect`.
fn inspect(robot: &std::path::Path, json: bool, strategy: StrategyArg) -> Result<String, String> {
    let mech = mm_codegen::load_mechanism(robot).map_err(|e| e.to_string())?;
    let model = mm_codegen::Model::build_with(mech, strategy.into());
    let r = report::inspect(&model);
    let text = if json {
        serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?
    } else {
        r.to_text()
    };
    if !r.property2.holds {
        // The report is printed, then the failure is an error (exit status 2).
        write_stdout(text.trim_end())?;
        return Err(format!(
            "{}: Property 2 fails for the emitted factorization: residual {:.3e} exceeds {:.0e}",
            robot.display(),
            r.property2.residual,
            r.property2.tolerance
        ));
    }
    Ok(text)
}

/// `mm animate`: the run's robot from `--robot` or its summary.
fn animate(
    run: &std::path::Path,
    output: &std::path::Path,
    robot: Option<PathBuf>,
    opts: &mm_tool::animate::Options,
) -> Result<String, String> {
    let robot = robot
        .or_else(|| mm_tool::animate::recorded_description(run))
        .ok_or_else(|| {
            format!(
                "{}: no robot description: give --robot (the run's summary.json records none)",
                run.display()
            )
        })?;
    let mech = mm_codegen::load_mechanism(&robot).map_err(|e| e.to_string())?;
    let csv = mm_tool::animate::RunCsv::read(run)?;
    let anim = mm_tool::animate::animation(&mech, &csv, run, opts)?;
    anim.write_gif(output)?;
    Ok(format!(
        "wrote {} ({} frames)",
        output.display(),
        anim.frames.len()
    ))
}

/// `mm excite`: `spec` without its joints, which come by name.
fn excite(
    robot: &std::path::Path,
    joints: &[String],
    spec: mm_tool::excite::ExciteSpec,
    rate: f64,
    output: &std::path::Path,
) -> Result<String, String> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(format!("--rate {rate}: must be a number > 0 (Hz)"));
    }
    let model = mm_codegen::load_model(robot).map_err(|e| e.to_string())?;
    let m = model.evaluator();
    let z_names = mm_runtime::RobotModel::z_names(&m);
    let joints = joints
        .iter()
        .map(|j| {
            z_names.iter().position(|n| n == j).ok_or_else(|| {
                format!(
                    "--joints: no joint '{j}' in the model ({})",
                    z_names.join(", ")
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let spec = mm_tool::excite::ExciteSpec { joints, ..spec };
    let e = mm_tool::excite::design(&m, &spec)?;
    std::fs::write(output, e.to_csv(&m, rate))
        .map_err(|err| format!("{}: cannot write file: {err}", output.display()))?;
    Ok(format!(
        "condition number {:.4e} over the {} base parameters these joints excite (random start {:.4e}); one period of {} s written to {}",
        e.condition,
        e.excitable,
        e.initial_condition,
        spec.period,
        output.display()
    ))
}

fn simulate(
    path: &std::path::Path,
    quiet: bool,
    stop_at: Option<f64>,
    checkpoint: Option<&std::path::Path>,
    resume: Option<&std::path::Path>,
) -> Result<String, String> {
    let prep = mm_tool::scenario::load(path)?;
    let control = mm_tool::simulate::run_control(stop_at, resume)?;
    let runs = &prep.study.runs;
    let lengths: Vec<f64> = runs
        .iter()
        .map(|r| r.t_end.unwrap_or(prep.study.sim.t_end))
        .collect();
    let total: f64 = lengths.iter().sum();
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(1000)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {msg:<22} [{bar:40}] {percent:>3}% {elapsed_precise}",
        )
        .map_err(|e| e.to_string())?
        .progress_chars("=> "),
    );
    // Not on a terminal (a log file, CI), the bar does not draw: one line every 5 s instead
    // (MM_PROGRESS_SECONDS sets the interval).
    use std::io::IsTerminal;
    let lines = !quiet && !std::io::stderr().is_terminal();
    let every = std::env::var("MM_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(5.0);
    let start = std::time::Instant::now();
    let mut next_line = every;
    let mut progress = |k: usize, t: f64| {
        let before: f64 = lengths[..k].iter().sum();
        bar.set_message(runs[k].name.clone());
        bar.set_position((1000.0 * (before + t) / total) as u64);
        let elapsed = start.elapsed().as_secs_f64();
        if lines && elapsed >= next_line {
            next_line = elapsed + every;
            // A closed stderr (a reader gone) must not stop the run.
            let _ = writeln!(
                std::io::stderr(),
                "{}: run '{}' at t = {t:.1} s of {} s ({:.0} % of all runs), {elapsed:.0} s elapsed",
                path.display(),
                runs[k].name,
                lengths[k],
                100.0 * (before + t) / total
            );
        }
    };
    let result =
        mm_tool::simulate::run(&prep, &path.display().to_string(), &control, &mut progress);
    bar.finish_and_clear();
    let outcome = result?;
    if let Some(file) = checkpoint {
        mm_tool::simulate::write_checkpoint(&outcome, file)?;
    }
    let (summary, compiled) = (&outcome.summary, outcome.compiled);
    let mut out = format!(
        "{} ({}), {} run{} in {:.3} s\n",
        prep.robot.display(),
        if compiled {
            "compiled in"
        } else {
            "evaluated from the description"
        },
        runs.len(),
        if runs.len() == 1 { "" } else { "s" },
        summary.wall_seconds
    );
    // A fixed base (no platform trajectory) has no platform errors to show.
    let mobile = !matches!(prep.trajectory, mm_tool::scenario::AnyTrajectory::Standing);
    out.push_str("largest |error| over the last 10 % of each run:\n");
    out.push_str(&if mobile {
        format!(
            "{:<22} {:>8} {:>10} {:>10} {:>10} {:>12} {:>12}\n",
            "run", "t_end", "|e_x|", "|e_y|", "|e_theta|", "max|e_arm|", "max|u|"
        )
    } else {
        format!(
            "{:<22} {:>8} {:>12} {:>12}\n",
            "run", "t_end", "max|e_arm|", "max|u|"
        )
    });
    for (name, a) in &summary.algorithms {
        let f = &a.max_abs_error_last_10pct;
        let arm = f.arm.iter().cloned().fold(0.0, f64::max);
        let umax = a.max_abs_torque.iter().cloned().fold(0.0, f64::max);
        out.push_str(&if mobile {
            format!(
                "{:<22} {:>8} {:>10.2e} {:>10.2e} {:>10.2e} {:>12.2e} {:>12.3}\n",
                name, a.t_end, f.x, f.y, f.theta, arm, umax
            )
        } else {
            format!(
                "{:<22} {:>8} {:>12.2e} {:>12.3}\n",
                name, a.t_end, arm, umax
            )
        });
    }
    out.push_str(&format!("outputs in {}", prep.output.display()));
    for (name, a) in &summary.algorithms {
        for x in &a.effort_exceeded {
            out.push_str(&format!(
                "\nnote: run '{name}': |u| of {} reached {:.3}, above its effort limit {:.3} in the description{}",
                x.actuator,
                x.peak,
                x.limit,
                if outcome.limits {
                    ""
                } else {
                    " (limits are off in this scenario: simulation.limits = true clips the torques)"
                }
            ));
        }
    }
    Ok(out)
}

fn sweep(
    path: &std::path::Path,
    opts: &mm_tool::sweep::Options,
    quiet: bool,
) -> Result<String, String> {
    use mm_tool::sweep;
    let mut prep = mm_tool::scenario::load(path)?;
    let bytes = std::fs::read(&prep.robot)
        .map_err(|e| format!("{}: cannot read file: {e}", prep.robot.display()))?;
    let compiled = mm_tool::compiled::is_rtr_2_0(&bytes);
    let evaluated = if compiled {
        None
    } else {
        let model = mm_codegen::load_model(&prep.robot).map_err(|e| e.to_string())?;
        Some(model.evaluator())
    };
    // The gain rule, the box and the limits' default are applied once, on the model, before the
    // plan: every run of the sweep (and every shard) starts from the same settings.
    if prep.gain_rule.is_some() || prep.projection.is_some() || prep.limits.is_none() {
        let study = match &evaluated {
            None => prep.study_for(&mm_tool::compiled::Rtr20),
            Some(m) => prep.study_for(m),
        }
        .map_err(|e| format!("{}: {e}", path.display()))?;
        prep.limits = Some(study.limits);
        prep.study = study;
        prep.gain_rule = None;
        prep.projection = None;
    }
    let plan = sweep::plan(path, &prep, &bytes, opts)?;
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(0)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} runs [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
        )
        .map_err(|e| e.to_string())?
        .progress_chars("=> "),
    );
    let start = std::time::Instant::now();
    let kind = match &evaluated {
        None => mm_runtime::RobotModel::platform(&mm_tool::compiled::Rtr20).kind,
        Some(m) => mm_runtime::RobotModel::platform(m).kind,
    };
    prep.check_platform(kind)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    // Each run's line is written as it finishes, in index order; the report is tallied from the
    // file as written, so that it equals a merge's to the last digit.
    let mut writer = sweep::ShardWriter::create(&plan.out, &plan.header)?;
    let write = |r: sweep::RunRecord| writer.write(&r);
    match &evaluated {
        None => sweep::execute(&mm_tool::compiled::Rtr20, &prep, &plan, &bar, write)?,
        Some(m) => sweep::execute(m, &prep, &plan, &bar, write)?,
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let file = writer.finish()?;
    let mut tally = sweep::Tally::default();
    for r in sweep::ShardReader::open(&file)? {
        tally.add(&r?);
    }
    let mut text = String::new();
    if let Some(n) = &plan.note {
        text.push_str(&format!("note: {n}\n"));
    }
    let h = &plan.header;
    if h.shards == 1 {
        let r = sweep::write_report(&plan.out, h, &tally)?;
        text.push_str(&sweep::to_text(&r));
        text.push_str(&format!(
            "{} runs in {wall:.2} s; runs in {}, report and histogram in {}",
            tally.runs(),
            file.display(),
            plan.out.display()
        ));
    } else {
        let r = tally.report(h);
        text.push_str(&format!("shard {}/{}: ", h.shard, h.shards));
        text.push_str(&sweep::to_text(&r));
        text.push_str(&format!(
            "{} runs in {wall:.2} s; runs in {}; combine the shards with `mm sweep merge {}`",
            tally.runs(),
            file.display(),
            plan.out.display()
        ));
    }
    Ok(text)
}

/// `mm scenario init`: writes a scenario scaled to the robot (`mm_tool::scenario_init`), its
/// header quoting the command line.
fn scenario(command: ScenarioCommand) -> Result<String, String> {
    let ScenarioCommand::Init {
        robot,
        output,
        trajectory,
        radius,
        rate,
        speed,
        t_end,
    } = command;
    let opts = mm_tool::scenario_init::InitOptions {
        trajectory: trajectory
            .as_deref()
            .map(mm_tool::scenario_init::TrajectoryKind::parse)
            .transpose()?,
        radius,
        rate,
        speed,
        t_end,
    };
    let mut words: Vec<String> = std::env::args().skip(1).collect();
    words.insert(0, "mm".into());
    Ok(mm_tool::scenario_init::init(
        &robot,
        &output,
        &opts,
        &words.join(" "),
    )?)
}

/// `mm identify`: the fit's table (or JSON); where `-o` could not write the description, the
/// table is printed and then the refusal is the error.
fn identify(req: &mm_tool::identify::Request<'_>, json: bool) -> Result<String, String> {
    let r = mm_tool::identify::run(req)?;
    let text = if json {
        serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?
    } else {
        mm_tool::identify::to_text(&r)
    };
    match &r.write_error {
        Some(e) => {
            write_stdout(text.trim_end())?;
            Err(e.clone())
        }
        None => Ok(text),
    }
}

/// The exit status of a command whose reader closed the pipe early (`mm inspect | head -1`):
/// 128 + SIGPIPE, as a shell reports a process the signal ended.
const BROKEN_PIPE: u8 = 141;

/// Writes `text` and a newline to stdout; a closed pipe is the error [`QUIET`] (no message), any other
/// failure a one-line error.
fn write_stdout(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")
        .and_then(|()| out.flush())
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => QUIET.to_string(),
            _ => format!("cannot write to stdout: {e}"),
        })
}

/// The error text of a broken pipe: the command ends quietly with [`BROKEN_PIPE`].
const QUIET: &str = "\u{0}broken pipe";

fn main() -> ExitCode {
    // (A standard output closed at the start, `mm ... >&-`, is /dev/null to a Rust program:
    // its runtime reopens closed standard descriptors there, so the output is discarded.)
    let cli = Cli::parse();
    let result = run(cli).and_then(|out| write_stdout(out.trim_end()));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e == QUIET => ExitCode::from(BROKEN_PIPE),
        Err(e) => {
            // stderr may be closed too: nothing more to say then.
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Parses `--friction viscous,coulomb,...`.
fn parse_terms(s: &str) -> Result<mm_codegen::actuation::Terms, String> {
    mm_codegen::actuation::Terms::parse_list(s)
}
