//! `mm`: the mobile-manipulator toolkit's command-line tool.
//!
//! - `mm inspect ROBOT [--json]`: what the generator derived from a description.
//! - `mm generate ROBOT -o FILE`: the generated model as a standalone Rust file.
//! - `mm simulate SCENARIO.toml`: run controllers on a robot and write logs, figures, summary.
//! - `mm eval ROBOT --states FILE [--params standard|base]`: the model's quantities at states, as
//!   JSON, for external checks.
//!
//! Errors print one line on standard error and exit with status 2.

use clap::{Parser, Subcommand, ValueEnum};
use mm_codegen::{report, ParamSet};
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
    /// The standard parameters (10 per body).
    Standard,
    /// The base (minimal) parameters.
    Base,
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
    },
    /// Run a simulation scenario (robot, trajectory, controllers, gains, initial state) and
    /// write CSV logs, PNG figures and summary.json.
    Simulate {
        /// Scenario file (TOML); see scenarios/circle.toml.
        scenario: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Evaluate G, Q*, C*, D*, B*, C_k and Y_k at the states of a JSON file.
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

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Inspect { robot, json } => {
            let model = mm_codegen::load_model(&robot).map_err(|e| e.to_string())?;
            let r = report::inspect(&model);
            if json {
                serde_json::to_string_pretty(&r).map_err(|e| e.to_string())
            } else {
                Ok(r.to_text())
            }
        }
        Command::Generate {
            robot,
            output,
            name,
        } => {
            let opts = mm_codegen::GenerateOptions {
                type_name: name,
                ..Default::default()
            };
            let code = mm_codegen::generate_file(&robot, &opts).map_err(|e| e.to_string())?;
            std::fs::write(&output, code)
                .map_err(|e| format!("{}: cannot write file: {e}", output.display()))?;
            Ok(format!("wrote {}", output.display()))
        }
        Command::Simulate { scenario, quiet } => simulate(&scenario, quiet),
        Command::Eval {
            robot,
            states,
            params,
        } => {
            let text = std::fs::read_to_string(&states)
                .map_err(|e| format!("{}: cannot read file: {e}", states.display()))?;
            let parsed = report::parse_states(&text, &states).map_err(|e| e.to_string())?;
            let model = mm_codegen::load_model(&robot).map_err(|e| e.to_string())?;
            let set = match params {
                Params::Standard => ParamSet::Standard,
                Params::Base => ParamSet::Base,
            };
            let out = report::evaluate(&model, &parsed, set, &states).map_err(|e| e.to_string())?;
            serde_json::to_string(&out).map_err(|e| e.to_string())
        }
    }
}

// The paper's robot is compiled in; other descriptions run through the generator's evaluator.
mm_macros::robot_model!("robots/rtr_2_0.urdf");
const RTR_2_0_URDF: &[u8] = include_bytes!("../robots/rtr_2_0.urdf");

fn simulate(path: &std::path::Path, quiet: bool) -> Result<String, String> {
    use mm_tool::scenario::{AnyArm, AnyTrajectory};
    let prep = mm_tool::scenario::load(path)?;
    let bytes = std::fs::read(&prep.robot)
        .map_err(|e| format!("{}: cannot read file: {e}", prep.robot.display()))?;
    let total = prep.study.sim.t_end * prep.algorithms.len() as f64;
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
    let order: Vec<_> = prep.algorithms.clone();
    let mut progress = |alg: mm_runtime::control::Algorithm, t: f64| {
        let k = order.iter().position(|&a| a == alg).unwrap_or(0) as f64;
        bar.set_message(alg.name());
        bar.set_position((1000.0 * (k * prep.study.sim.t_end + t) / total) as u64);
    };
    let compiled = bytes == RTR_2_0_URDF;
    macro_rules! run {
        ($model:expr) => {
            match (&prep.trajectory, &prep.arm) {
                (AnyTrajectory::Circle(t), AnyArm::Constant(a)) => {
                    mm_runtime::study::run_study_with(
                        $model,
                        t,
                        a,
                        &prep.study,
                        &prep.algorithms,
                        &prep.output,
                        &mut progress,
                    )
                }
                (AnyTrajectory::Circle(t), AnyArm::Sine(a)) => mm_runtime::study::run_study_with(
                    $model,
                    t,
                    a,
                    &prep.study,
                    &prep.algorithms,
                    &prep.output,
                    &mut progress,
                ),
                (AnyTrajectory::Line(t), AnyArm::Constant(a)) => mm_runtime::study::run_study_with(
                    $model,
                    t,
                    a,
                    &prep.study,
                    &prep.algorithms,
                    &prep.output,
                    &mut progress,
                ),
                (AnyTrajectory::Line(t), AnyArm::Sine(a)) => mm_runtime::study::run_study_with(
                    $model,
                    t,
                    a,
                    &prep.study,
                    &prep.algorithms,
                    &prep.output,
                    &mut progress,
                ),
                (AnyTrajectory::FigureEight(t), AnyArm::Constant(a)) => {
                    mm_runtime::study::run_study_with(
                        $model,
                        t,
                        a,
                        &prep.study,
                        &prep.algorithms,
                        &prep.output,
                        &mut progress,
                    )
                }
                (AnyTrajectory::FigureEight(t), AnyArm::Sine(a)) => {
                    mm_runtime::study::run_study_with(
                        $model,
                        t,
                        a,
                        &prep.study,
                        &prep.algorithms,
                        &prep.output,
                        &mut progress,
                    )
                }
                (AnyTrajectory::Waypoints(t), AnyArm::Constant(a)) => {
                    mm_runtime::study::run_study_with(
                        $model,
                        t,
                        a,
                        &prep.study,
                        &prep.algorithms,
                        &prep.output,
                        &mut progress,
                    )
                }
                (AnyTrajectory::Waypoints(t), AnyArm::Sine(a)) => {
                    mm_runtime::study::run_study_with(
                        $model,
                        t,
                        a,
                        &prep.study,
                        &prep.algorithms,
                        &prep.output,
                        &mut progress,
                    )
                }
            }
        };
    }
    let result = if compiled {
        run!(&Rtr20)
    } else {
        let model = mm_codegen::load_model(&prep.robot).map_err(|e| e.to_string())?;
        let evaluated = mm_tool::evaluated::EvaluatedModel::new(&model);
        run!(&evaluated)
    };
    bar.finish_and_clear();
    let (summary, _) = result.map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = format!(
        "{} ({}), {} s simulated per algorithm in {:.2} s\n",
        prep.robot.display(),
        if compiled {
            "compiled in"
        } else {
            "evaluated from the description"
        },
        summary.sim_seconds,
        summary.wall_seconds
    );
    out.push_str(&format!(
        "{:<20} {:>10} {:>10} {:>10} {:>12} {:>12}\n",
        "algorithm", "|e_x|", "|e_y|", "|e_theta|", "max|e_arm|", "max|u|"
    ));
    for (name, a) in &summary.algorithms {
        let f = &a.final_abs_error;
        let arm = f.arm.iter().cloned().fold(0.0, f64::max);
        let umax = a.max_abs_torque.iter().cloned().fold(0.0, f64::max);
        out.push_str(&format!(
            "{:<20} {:>10.2e} {:>10.2e} {:>10.2e} {:>12.2e} {:>12.3}\n",
            name, f.x, f.y, f.theta, arm, umax
        ));
    }
    out.push_str(&format!("outputs in {}", prep.output.display()));
    Ok(out)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(out) => {
            println!("{}", out.trim_end());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
