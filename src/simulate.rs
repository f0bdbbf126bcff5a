//! Running a scenario (`mm simulate`, the Python package's `simulate`): the compiled model when
//! the description is compiled in, the generator's evaluator otherwise.

use crate::compiled::{is_rtr_2_0, Rtr20};

use crate::scenario::{MeasuredSpec, Prepared};
use mm_runtime::sim::{Checkpoint, RunControl, RunLog};
use mm_runtime::study::{record_description, run_study_with, StudySummary};
use mm_runtime::RobotModel;
use std::path::Path;

/// What a scenario's runs produced (also written to its output directory).
pub struct Outcome {
    /// The summary (`summary.json`).
    pub summary: StudySummary,
    /// Each run's log, in the scenario's order.
    pub logs: Vec<RunLog>,
    /// Whether the compiled-in model ran (else the evaluator).
    pub compiled: bool,
    /// Whether the runs enforced the description's limits (as written, or the default).
    pub limits: bool,
}

/// Runs every run of a prepared scenario, writes logs, figures and `summary.json` (with the
/// description's path) into its output directory, reporting (run index, simulated time) to
/// `progress`. A run's failure is prefixed with `origin` (the scenario's name); a description
/// that does not load is the description's own error. `control` stops the run early or resumes
/// it from a checkpoint (a scenario of one run).
pub fn run(
    prep: &Prepared,
    origin: &str,
    control: &RunControl,
    progress: &mut dyn FnMut(usize, f64),
) -> crate::Result<Outcome> {
    let bytes =
        std::fs::read(&prep.robot).map_err(crate::Error::io(&prep.robot, "cannot read file"))?;
    let compiled = is_rtr_2_0(&bytes);
    let (summary, logs, limits) = if compiled {
        run_on(&Rtr20, prep, origin, control, progress)?
    } else {
        let model = mm_codegen::load_model(&prep.robot).map_err(|e| e.to_string())?;
        run_on(&model.evaluator(), prep, origin, control, progress)?
    };
    record_description(&prep.output, &prep.robot)?;
    Ok(Outcome {
        summary,
        logs,
        compiled,
        limits,
    })
}

/// The runs of a scenario on `model`, and their measured data if the scenario asks for it; with
/// whether the limits were on.
fn run_on<M: RobotModel>(
    model: &M,
    prep: &Prepared,
    origin: &str,
    control: &RunControl,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(StudySummary, Vec<RunLog>, bool), String> {
    let (traj, arm, out) = (&prep.trajectory, &prep.arm, &prep.output);
    prep.check_platform(model.platform().kind)
        .map_err(|e| format!("{origin}: {e}"))?;
    let study = &prep
        .study_for(model)
        .map_err(|e| format!("{origin}: {e}"))?;
    let (summary, logs) = run_study_with(model, traj, arm, study, out, control, progress)
        .map_err(|e| format!("{origin}: {e}"))?;
    if let Some(spec) = &prep.measured {
        for log in &logs {
            let path = out.join(format!("{}.measured.csv", log.name));
            let a = match &study.a_true {
                Some(a) => a.as_slice(),
                None => model.param_values(mm_runtime::ParamSet::Standard),
            };
            std::fs::write(&path, measured_csv(model, log, spec, a)?)
                .map_err(crate::Error::io(&path, "cannot write file"))?;
        }
    }
    Ok((summary, logs, study.limits))
}

/// A run's logged samples in `mm identify`'s data format: t, q: (every coordinate), qd:, qdd:
/// (the plant's acceleration at the sample, from the plant's standard parameters `a` and the
/// logged command) and tau: (the command), each with Gaussian noise of the spec's deviation.
pub fn measured_csv<M: RobotModel>(
    model: &M,
    log: &RunLog,
    spec: &MeasuredSpec,
    a: &[f64],
) -> crate::Result<String> {
    let (qn, zn, un) = (model.q_names(), model.z_names(), model.u_names());
    let mut head = vec!["t".to_string()];
    head.extend(qn.iter().map(|n| format!("q:{n}")));
    head.extend(zn.iter().map(|n| format!("qd:{n}")));
    if spec.accelerations {
        head.extend(zn.iter().map(|n| format!("qdd:{n}")));
    }
    head.extend(un.iter().map(|n| format!("tau:{n}")));
    let mut out = head.join(",") + "\n";
    let mut rng = mm_runtime::sim::Gaussian::new(spec.seed);
    let mut zdot = vec![0.0; zn.len()];
    let mut row: Vec<String> = Vec::new();
    for s in &log.samples {
        if s.z.len() != zn.len() {
            return Err(format!(
                "run {}: a velocity-command run logs no measured rates to write",
                log.name
            )
            .into());
        }
        row.clear();
        row.push(format!("{:.17e}", s.t));
        let mut push = |v: f64, std: f64, row: &mut Vec<String>| {
            row.push(format!("{:.17e}", v + std * rng.gaussian()));
        };
        for &v in &s.q {
            push(v, spec.q_std, &mut row);
        }
        for &v in &s.z {
            push(v, spec.qd_std, &mut row);
        }
        if spec.accelerations {
            model.plant_terms(&s.q, &s.z, a, &s.u, &mut zdot);
            for &v in &zdot {
                push(v, spec.qdd_std, &mut row);
            }
        }
        for &v in &s.u {
            push(v, spec.tau_std, &mut row);
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    Ok(out)
}

/// The [`RunControl`] of `mm simulate --stop-at T` and `--resume FILE`: the time checked
/// (finite, >= 0) and the checkpoint read (a file that is not one is refused with its path).
pub fn run_control(stop_at: Option<f64>, resume: Option<&Path>) -> crate::Result<RunControl> {
    if let Some(t) = stop_at {
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("--stop-at {t}: must be a finite time >= 0 (s)").into());
        }
    }
    let resume = match resume {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(crate::Error::io(p, "cannot read file"))?;
            let c: Checkpoint = serde_json::from_str(&text)
                .map_err(|e| format!("{}: not a checkpoint: {e}", p.display()))?;
            Some(c)
        }
        None => None,
    };
    Ok(RunControl {
        resume,
        stop_at,
        cancel: None,
    })
}

/// Writes the checkpoint of a run stopped by `--stop-at` to `file` (JSON).
pub fn write_checkpoint(outcome: &Outcome, file: &Path) -> crate::Result<()> {
    let Some(c) = outcome.logs.first().and_then(|l| l.checkpoint.as_ref()) else {
        return Err(format!(
            "{}: the run ended before --stop-at; no checkpoint written",
            file.display()
        )
        .into());
    };
    let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
    Ok(std::fs::write(file, json).map_err(|e| format!("{}: {e}", file.display()))?)
}
