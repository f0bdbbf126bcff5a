//! Running a scenario (`mm simulate`, the Python package's `simulate`): the compiled model when
//! the description is compiled in, the generator's evaluator otherwise.

use crate::compiled::{is_rtr_2_0, Rtr20};
use crate::evaluated::EvaluatedModel;
use crate::scenario::Prepared;
use mm_runtime::sim::RunLog;
use mm_runtime::study::{record_description, run_study_with, StudySummary};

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
/// that does not load is the description's own error.
pub fn run(
    prep: &Prepared,
    origin: &str,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Outcome, String> {
    let bytes = std::fs::read(&prep.robot)
        .map_err(|e| format!("{}: cannot read file: {e}", prep.robot.display()))?;
    let compiled = is_rtr_2_0(&bytes);
    let (traj, arm, study, out) = (&prep.trajectory, &prep.arm, &prep.study, &prep.output);
    let result = if compiled {
        run_study_with(&Rtr20, traj, arm, study, out, progress)
    } else {
        let model = mm_codegen::load_model(&prep.robot).map_err(|e| e.to_string())?;
        let evaluated = EvaluatedModel::new(&model);
        run_study_with(&evaluated, traj, arm, study, out, progress)
    };
    let (summary, logs) = result.map_err(|e| format!("{origin}: {e}"))?;
    record_description(out, &prep.robot)?;
    Ok(Outcome {
        summary,
        logs,
        compiled,
    })
}
