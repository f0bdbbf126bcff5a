//! The `mm` binary's command line as clap reads it: the subcommands, their arguments and their
//! help texts.
// The doc comments below are clap's help texts, where `[sweep]` names a TOML table, not an item.
#![allow(rustdoc::broken_intra_doc_links)]

use super::parse_terms;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// The `mm` command line.
#[derive(Parser)]
#[command(
    name = "mm",
    version,
    about = "Mobile-manipulator dynamics generator and tools"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Params {
    /// The standard parameters (10 per body, then any friction and actuator parameters).
    Standard,
    /// The base (minimal) parameters.
    Base,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum MethodArg {
    /// Ordinary least squares.
    Ols,
    /// Weighted least squares (per joint, by the residual deviation of a first OLS fit).
    Wls,
    /// Physically consistent: every body's pseudo-inertia positive semidefinite.
    Consistent,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum StrategyArg {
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
pub(crate) enum Command {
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
    /// Write the robot as a model for another tool: `--mjcf`, a MuJoCo model (the platform a
    /// free body on wheels in contact with a ground plane; see docs/guide/mujoco.md).
    Export {
        /// Robot description (.urdf or .json).
        robot: PathBuf,
        /// Write MJCF (MuJoCo's XML format); the only format so far.
        #[arg(long)]
        mjcf: bool,
        /// Output file.
        #[arg(short, long)]
        output: PathBuf,
        /// Join the platform to the world by the model's x, y, theta (two slides and a hinge)
        /// instead of a free joint, to compare MuJoCo's mass matrix with the model's.
        #[arg(long)]
        held: bool,
        /// MuJoCo's time step, s.
        #[arg(long, default_value_t = 1e-3)]
        timestep: f64,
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
pub(crate) enum ScenarioCommand {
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
pub(crate) enum SweepCommand {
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
