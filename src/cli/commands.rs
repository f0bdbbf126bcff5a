//! The `mm` binary's subcommands: each reads its inputs, calls the library (`mm_tool`,
//! `mm_codegen`) and returns the text to print.

use super::args::*;
use super::write_stdout;
use mm_codegen::{report, ParamSet};
use std::io::Write as _;
use std::path::PathBuf;

/// `mm generate`.
pub(crate) fn generate(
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

/// `mm export`.
pub(crate) fn export(
    robot: &std::path::Path,
    mjcf: bool,
    output: &std::path::Path,
    held: bool,
    timestep: f64,
) -> Result<String, String> {
    if !mjcf {
        return Err("mm export: name the format to write (--mjcf: a MuJoCo model)".into());
    }
    let opts = mm_codegen::mjcf::MjcfOptions::new(held, timestep)
        .map_err(|e| format!("--timestep: {e}"))?;
    let m = mm_codegen::mjcf_with_options(robot, &Default::default(), &opts)
        .map_err(|e| e.to_string())?;
    for w in &m.warnings {
        eprintln!("warning: {w}");
    }
    std::fs::write(output, m.xml)
        .map_err(|e| format!("{}: cannot write file: {e}", output.display()))?;
    Ok(format!("wrote {}", output.display()))
}

/// `mm eval`.
pub(crate) fn eval(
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
pub(crate) fn emit_json(robot: &std::path::Path) -> Result<String, String> {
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
pub(crate) fn inspect(
    robot: &std::path::Path,
    json: bool,
    strategy: StrategyArg,
) -> Result<String, String> {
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
pub(crate) fn animate(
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

/// A progress bar of `len` steps drawn with `template` (hidden with `--quiet`).
fn progress_bar(quiet: bool, len: u64, template: &str) -> Result<indicatif::ProgressBar, String> {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(len)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    );
    Ok(bar)
}

/// `mm excite`: `spec` without its joints, which come by name.
pub(crate) fn excite(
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

pub(crate) fn simulate(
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
    let bar = progress_bar(
        quiet,
        1000,
        "{spinner} {msg:<22} [{bar:40}] {percent:>3}% {elapsed_precise}",
    )?;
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

pub(crate) fn sweep(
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
    let bar = progress_bar(
        quiet,
        0,
        "{spinner} runs [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
    )?;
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
pub(crate) fn scenario(command: ScenarioCommand) -> Result<String, String> {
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
pub(crate) fn identify(req: &mm_tool::identify::Request<'_>, json: bool) -> Result<String, String> {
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
