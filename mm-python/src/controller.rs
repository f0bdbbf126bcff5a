//! The controllers from Python: one run of a scenario (a TOML file, or a dictionary written as
//! TOML text) built on a loaded model, as `mm simulate` builds it, and called with the
//! measured state at the robot's rate. The controller is the library's own object (no_std, its
//! workspace allocated once when it is built), so `update` gives the command `mm simulate`'s
//! controller gives for the same measurements, bit for bit.

use crate::model::{Backend, NativeModel};
use crate::value_error;
use mm_runtime::control::DynamicGains;
use mm_runtime::controller::{
    Algorithm, CommandKind, Controller, ControllerSpec, ControllerState, Limits, Measurement,
};
use mm_runtime::study::{run_setup, CircleStudy};
use mm_runtime::RobotModel;
use mm_tool::scenario::{AnyArm, AnyTrajectory, Prepared};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

pyo3::create_exception!(
    mobile_manipulators,
    ControllerFault,
    pyo3::exceptions::PyRuntimeError,
    "A controller's fault (a non-finite or out-of-range measurement, a singular B*, a state the law cannot take), with the Rust message."
);

/// What the controller borrows: the model, the trajectories, the settings and the gains.
struct Owner {
    model: Arc<Backend>,
    study: CircleStudy,
    trajectory: AnyTrajectory,
    arm: AnyArm,
    gains: DynamicGains,
    a_true: Vec<f64>,
    a_true_set: Vec<f64>,
    a_hat0: Vec<f64>,
    algorithm: Algorithm,
}

type Ctl<'a> = Box<dyn Controller + 'a>;

self_cell::self_cell!(
    struct Cell {
        owner: Owner,
        #[not_covariant]
        dependent: Ctl,
    }
);

fn build<'a, M: RobotModel>(o: &'a Owner, model: &'a M) -> Result<Ctl<'a>, String> {
    let limits = if o.study.limits {
        Limits::of_model(model)
    } else {
        Limits::none()
    };
    let spec = ControllerSpec {
        algorithm: o.algorithm,
        llt: o.study.llt,
        gains: &o.gains,
        robust: &o.study.robust,
        a_true: &o.a_true,
        a_true_set: &o.a_true_set,
        a_hat0: &o.a_hat0,
        limits,
    };
    o.algorithm
        .build(model, &o.trajectory, &o.arm, spec)
        .map_err(|e| e.to_string())
}

/// What [`prepare`] gives: the study, the run's algorithm, its gains, the true parameters
/// (standard, in the set) and a_hat(0), and the run's name.
type Prepared5 = (CircleStudy, Algorithm, DynamicGains, [Vec<f64>; 3], String);

/// The study (gains from the rule, limits, box), the run, and its gains and estimates.
fn prepare<M: RobotModel>(
    model: &M,
    prep: &Prepared,
    run: Option<&str>,
) -> Result<Prepared5, String> {
    prep.check_platform(model.platform().kind)
        .map_err(|e| e.to_string())?;
    let study = prep.study_for(model).map_err(|e| e.to_string())?;
    let names: Vec<&str> = study.runs.iter().map(|r| r.name.as_str()).collect();
    let spec = match run {
        Some(n) => study.runs.iter().find(|r| r.name == n).ok_or_else(|| {
            format!(
                "run '{n}': the scenario has no such run ({})",
                names.join(", ")
            )
        })?,
        None if study.runs.len() == 1 => &study.runs[0],
        None => {
            return Err(format!(
                "the scenario has {} runs ({}): name one (run=...)",
                study.runs.len(),
                names.join(", ")
            ))
        }
    };
    let setup = run_setup(model, &study, spec).map_err(|e| e.to_string())?;
    let algorithm = spec.algorithm;
    let params = [
        setup.plant.a_true.clone(),
        setup.plant.a_true_set.clone(),
        setup.a_hat0,
    ];
    let name = spec.name.clone();
    Ok((study.clone(), algorithm, setup.gains, params, name))
}

/// One controller of a scenario, on a loaded model (the Python `Controller` wraps it).
#[pyclass(unsendable, module = "mobile_manipulators._native")]
pub struct NativeController {
    cell: Cell,
    nq: usize,
    nz: usize,
    /// The run's name (the scenario's), for the log.
    run: String,
    /// The last update: its time, measurement and command (for `record`), allocated once.
    last: Option<f64>,
    last_q: Vec<f64>,
    last_z: Vec<f64>,
    last_u: Vec<f64>,
    /// |e_z|^2 of the last update, and the sum of (t_k+1 - t_k) |e_z(t_k)|^2 over the updates
    /// (what `mm simulate` logs as the integral of |e_z|^2 under sampled timing).
    last_e_z2: f64,
    e_z_integral: f64,
    updates: usize,
    /// The recorded samples.
    samples: Vec<mm_runtime::control::Sample>,
}

fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

#[pymethods]
impl NativeController {
    /// Builds run `run` of a scenario (`file`, or TOML `text` with paths relative to `dir`) on
    /// `model`, whose description must be the scenario's robot.
    #[new]
    #[pyo3(signature = (model, dir, text=None, file=None, run=None))]
    fn new(
        model: &NativeModel,
        dir: PathBuf,
        text: Option<&str>,
        file: Option<PathBuf>,
        run: Option<&str>,
    ) -> PyResult<Self> {
        let prep = match (text, &file) {
            (Some(t), None) => mm_tool::scenario::from_generated_toml(t, "scenario", &dir),
            (None, Some(f)) => mm_tool::scenario::load(f),
            _ => {
                return Err(value_error(
                    "give a scenario file or a scenario's TOML text",
                ))
            }
        }
        .map_err(value_error)?;
        let origin = file
            .as_ref()
            .map_or("scenario".to_string(), |f| f.display().to_string());
        if !same_file(&prep.robot, model.path()) {
            return Err(value_error(format!(
                "{origin}: robot '{}' is not the model's description '{}'",
                prep.robot.display(),
                model.path().display()
            )));
        }
        let backend = model.backend();
        let prepared = match &*backend {
            Backend::Compiled(m) => prepare(m, &prep, run),
            Backend::Evaluated(m) => prepare(&**m, &prep, run),
        }
        .map_err(|e| value_error(format!("{origin}: {e}")))?;
        let (study, algorithm, gains, [a_true, a_true_set, a_hat0], run) = prepared;
        let owner = Owner {
            model: backend,
            study,
            trajectory: prep.trajectory,
            arm: prep.arm,
            gains,
            a_true,
            a_true_set,
            a_hat0,
            algorithm,
        };
        let cell = Cell::try_new(owner, |o| match &*o.model {
            Backend::Compiled(m) => build(o, m),
            Backend::Evaluated(m) => build(o, &**m),
        })
        .map_err(|e| value_error(format!("{origin}: {e}")))?;
        let d = cell.borrow_owner().model.robot().dims();
        let (nq, nz) = (d.n, d.nz);
        Ok(NativeController {
            cell,
            nq,
            nz,
            run,
            last: None,
            last_q: vec![0.0; d.n],
            last_z: vec![0.0; d.nz],
            last_u: vec![0.0; d.nu],
            last_e_z2: 0.0,
            e_z_integral: 0.0,
            updates: 0,
            samples: Vec::new(),
        })
    }

    /// The controller's name (the algorithm).
    fn algorithm(&self) -> &'static str {
        self.cell.borrow_owner().algorithm.name()
    }

    /// What the command drives: "torque" (u) or "velocity" (eta and the joint rates).
    fn command_kind(&self) -> &'static str {
        self.cell.with_dependent(|_, c| match c.kind() {
            CommandKind::Torque => "torque",
            CommandKind::Velocity => "velocity",
        })
    }

    /// The command at time `t` for the measured q and z, written into `out`.
    fn update(
        &mut self,
        t: f64,
        q: PyReadonlyArray1<'_, f64>,
        z: PyReadonlyArray1<'_, f64>,
        out: &Bound<'_, PyArray1<f64>>,
    ) -> PyResult<()> {
        let (q, z) = (q.as_slice()?, z.as_slice()?);
        if q.len() != self.nq || z.len() != self.nz {
            return Err(value_error(format!(
                "q has {} entries and z {}: the model has {} and {}",
                q.len(),
                z.len(),
                self.nq,
                self.nz
            )));
        }
        let mut out = out
            .try_readwrite()
            .map_err(|_| value_error("out: an array of its own, not q or z, and writeable"))?;
        let out = out.as_slice_mut()?;
        if out.len() != self.last_u.len() {
            return Err(value_error(format!(
                "out has {} entries, the command {}",
                out.len(),
                self.last_u.len()
            )));
        }
        let e_z2 = self.cell.with_dependent_mut(|_, c| {
            let cmd = c
                .update(t, &Measurement { q, z })
                .map_err(|e| ControllerFault::new_err(e.to_string()))?;
            out.copy_from_slice(cmd.values());
            let e = c.report().e_z;
            Ok::<f64, PyErr>(e.iter().map(|v| v * v).sum())
        })?;
        if let Some(t0) = self.last {
            self.e_z_integral += (t - t0) * self.last_e_z2;
        }
        self.last = Some(t);
        self.last_e_z2 = e_z2;
        self.updates += 1;
        self.last_q.copy_from_slice(q);
        self.last_z.copy_from_slice(z);
        self.last_u.copy_from_slice(out);
        Ok(())
    }

    /// Records the last update's sample for the log `write_outputs` writes: the columns of
    /// `mm simulate`'s CSV (errors, e_z, u, K, V, a_hat, ...) at the update's measurement, V and
    /// the powers against the description's parameters.
    fn record(&mut self) -> PyResult<()> {
        let Some(t) = self.last else {
            return Err(value_error(
                "record() before any update(): nothing to record",
            ));
        };
        let (q, z, u) = (&self.last_q, &self.last_z, &self.last_u);
        let sample = self.cell.with_dependent_mut(|o, c| {
            let truth = mm_runtime::sim::TrueParams {
                standard: &o.a_true,
                in_set: &o.a_true_set,
            };
            mm_runtime::sim::sample_of(o.model.robot(), truth, &**c, t, q, z, u)
        });
        self.samples
            .push(sample.map_err(|e| ControllerFault::new_err(e.to_string()))?);
        Ok(())
    }

    /// The command's length.
    fn command_len(&self) -> usize {
        self.cell.borrow_owner().model.robot().dims().nu
    }

    /// The adaptive state: t (None before the first update), K, a_hat, their held rates and the
    /// normalization.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.cell.with_dependent_mut(|_, c| {
            let s = c.state();
            let d = PyDict::new(py);
            d.set_item("t", s.t)?;
            for (k, v) in [
                ("k", s.k),
                ("a_hat", s.a_hat),
                ("k_dot", s.k_dot),
                ("a_hat_dot", s.a_hat_dot),
                ("norm", s.norm),
            ] {
                d.set_item(k, PyArray1::from_slice(py, v))?;
            }
            Ok(d)
        })
    }

    /// Restores a state `state()` gave (checked: lengths, finite values).
    #[allow(clippy::too_many_arguments)]
    fn restore(
        &mut self,
        t: Option<f64>,
        k: PyReadonlyArray1<'_, f64>,
        a_hat: PyReadonlyArray1<'_, f64>,
        k_dot: PyReadonlyArray1<'_, f64>,
        a_hat_dot: PyReadonlyArray1<'_, f64>,
        norm: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<()> {
        let s = ControllerState {
            t,
            k: k.as_slice()?,
            a_hat: a_hat.as_slice()?,
            k_dot: k_dot.as_slice()?,
            a_hat_dot: a_hat_dot.as_slice()?,
            norm: norm.as_slice()?,
        };
        self.cell
            .with_dependent_mut(|_, c| c.restore(&s))
            .map_err(value_error)
    }

    /// Wall seconds of `n` updates at t0, t0 + h, ... with the same measurements, timed in Rust
    /// (the Python overhead benchmark's peer).
    fn _time_updates(
        &mut self,
        t0: f64,
        h: f64,
        q: PyReadonlyArray1<'_, f64>,
        z: PyReadonlyArray1<'_, f64>,
        n: usize,
    ) -> PyResult<f64> {
        let (q, z) = (q.as_slice()?, z.as_slice()?);
        self.cell.with_dependent_mut(|_, c| {
            let start = std::time::Instant::now();
            for i in 0..n {
                let cmd = c
                    .update(t0 + h * i as f64, &Measurement { q, z })
                    .map_err(|e| ControllerFault::new_err(e.to_string()))?;
                std::hint::black_box(cmd);
            }
            Ok(start.elapsed().as_secs_f64())
        })
    }

    /// Forgets the time of the last update (after a pause: the next update integrates nothing).
    fn reset_clock(&mut self) {
        self.cell.with_dependent_mut(|_, c| c.reset_clock());
        self.last = None;
    }
}

/// A recorded run's log, as `mm simulate` makes it.
fn run_log_of(c: &NativeController) -> mm_runtime::sim::RunLog {
    let controller = c.cell.with_dependent(|_, ctl| ctl.name().to_string());
    let o = c.cell.borrow_owner();
    let m = o.model.robot();
    let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    mm_runtime::sim::RunLog {
        name: c.run.clone(),
        controller,
        algorithm: Some(o.algorithm),
        q_names: owned(m.q_names()),
        z_names: owned(m.z_names()),
        u_names: owned(m.u_names()),
        param_names: owned(m.param_names(o.gains.params)),
        samples: c.samples.clone(),
        final_state: c.last_q.clone(),
        steps: c.updates,
        checkpoint: None,
        e_z_integral: c.e_z_integral,
    }
}

/// Writes the recorded runs of `controllers` (one scenario's, on one model) into `dir`, as
/// `mm simulate` writes its runs: a CSV log per run, the figures and `summary.json` (whose
/// JSON text it returns); `wall` is the wall time to report. The figures take the first
/// controller's scenario.
#[pyfunction]
pub fn write_outputs(
    controllers: Vec<PyRef<'_, NativeController>>,
    dir: PathBuf,
    wall: f64,
) -> PyResult<String> {
    let Some(first) = controllers.first() else {
        return Err(value_error("write_logs: no controller"));
    };
    let model = first.cell.borrow_owner().model.clone();
    let study = first.cell.borrow_owner().study.clone();
    let mut names = std::collections::BTreeSet::new();
    let mut logs = Vec::new();
    for c in controllers.iter() {
        if !Arc::ptr_eq(&c.cell.borrow_owner().model, &model) {
            return Err(value_error(format!(
                "write_logs: run '{}' is on another model than run '{}': give the runs of one model",
                c.run,
                logs.first().map_or("", |l: &mm_runtime::sim::RunLog| l.name.as_str())
            )));
        }
        if !names.insert(c.run.clone()) {
            return Err(value_error(format!(
                "write_logs: two runs are named '{}' (their logs would overwrite each other)",
                c.run
            )));
        }
        if c.samples.is_empty() {
            return Err(value_error(format!(
                "write_logs: run '{}' has no recorded sample (Controller.record)",
                c.run
            )));
        }
        logs.push(run_log_of(c));
    }
    let summary = match &*model {
        Backend::Compiled(m) => mm_runtime::study::write_outputs(m, &study, &logs, &dir, wall),
        Backend::Evaluated(m) => mm_runtime::study::write_outputs(&**m, &study, &logs, &dir, wall),
    }
    .map_err(value_error)?;
    serde_json::to_string(&summary).map_err(value_error)
}
