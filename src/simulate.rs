//! Running a scenario (`mm simulate`, the Python package's `simulate`): the compiled model when
//! the description is compiled in, the generator's evaluator otherwise.

use crate::compiled::{is_rtr_2_0, Rtr20};
use crate::evaluated::EvaluatedModel;
use crate::scenario::Prepared;
use mm_runtime::sim::{Checkpoint, RunControl, RunLog};
use mm_runtime::study::{record_description, run_study_with, StudySummary};
use std::path::Path;

/// What a scenario's runs produced (also written to its output directory).
pub struct Outcome {
    /// The summary (`summary.json`).
    pub summary: StudySummary,
    /// Each run's log, in the scenario's order.
    pub logs: Vec<RunLog>,
    /// Whether the compiled-in model ran (else the evaluator).
    pub compiled: bool,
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
) -> Result<Outcome, String> {
    let bytes = std::fs::read(&prep.robot)
        .map_err(|e| format!("{}: cannot read file: {e}", prep.robot.display()))?;
    let compiled = is_rtr_2_0(&bytes);
    let (traj, arm, study, out) = (&prep.trajectory, &prep.arm, &prep.study, &prep.output);
    let result = if compiled {
        run_study_with(&Rtr20, traj, arm, study, out, control, progress)
    } else {
        let model = mm_codegen::load_model(&prep.robot).map_err(|e| e.to_string())?;
        let evaluated = EvaluatedModel::new(&model);
        run_study_with(&evaluated, traj, arm, study, out, control, progress)
    };
    let (summary, logs) = result.map_err(|e| format!("{origin}: {e}"))?;
    record_description(out, &prep.robot)?;
    Ok(Outcome {
        summary,
        logs,
        compiled,
    })
}

/// The [`RunControl`] of `mm simulate --stop-at T` and `--resume FILE`: the time checked
/// (finite, >= 0) and the checkpoint read (a file that is not one is refused with its path).
pub fn run_control(stop_at: Option<f64>, resume: Option<&Path>) -> Result<RunControl, String> {
    if let Some(t) = stop_at {
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("--stop-at {t}: must be a finite time >= 0 (s)"));
        }
    }
    let resume = match resume {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("{}: cannot read file: {e}", p.display()))?;
            let c: Checkpoint = serde_json::from_str(&text)
                .map_err(|e| format!("{}: not a checkpoint: {e}", p.display()))?;
            Some(c)
        }
        None => None,
    };
    Ok(RunControl { resume, stop_at })
}

/// Writes the checkpoint of a run stopped by `--stop-at` to `file` (JSON).
pub fn write_checkpoint(outcome: &Outcome, file: &Path) -> Result<(), String> {
    let Some(c) = outcome.logs.first().and_then(|l| l.checkpoint.as_ref()) else {
        return Err(format!(
            "{}: the run ended before --stop-at; no checkpoint written",
            file.display()
        ));
    };
    let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
    std::fs::write(file, json).map_err(|e| format!("{}: {e}", file.display()))
}
