//! `mm`: the mobile-manipulator toolkit's command-line tool.
//!
//! - `mm inspect ROBOT [--json]`: what the generator derived from a description.
//! - `mm generate ROBOT -o FILE`: the generated model as a standalone Rust file.
//! - `mm export ROBOT --mjcf -o robot.xml`: the robot as a MuJoCo model.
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

use clap::Parser;
use std::io::Write as _;
use std::process::ExitCode;

mod cli {
    //! The command line's parts (the binary's own modules, not the library's).
    pub(crate) mod args;
    pub(crate) mod commands;
    pub(crate) use super::{parse_terms, write_stdout};
}

use cli::args::*;
use cli::commands::*;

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
        Command::Export {
            robot,
            mjcf,
            output,
            held,
            timestep,
        } => export(&robot, mjcf, &output, held, timestep),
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
                    data_text: None,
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
