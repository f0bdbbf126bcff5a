//! `mm`: the mobile-manipulator toolkit's command-line tool.
//!
//! - `mm inspect ROBOT [--json]`: what the generator derived from a description.
//! - `mm generate ROBOT -o FILE`: the generated model as a standalone Rust file.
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
