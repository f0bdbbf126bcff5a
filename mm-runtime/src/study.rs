//! The paper's simulation study (section 6) as one reusable run: the paper's three algorithms
//! (and an adaptive run from small gains) on one model, trajectory and initial offset, with CSV
//! logs, PNG figures and a summary.
//!
//! The paper gives no masses, gains or initial state; [`CircleStudy::paper`] fixes them here,
//! in one place.

use crate::control::{DynamicGains, Noise, Robust};
use crate::controller::registry::ControllerSpec;
use crate::controller::Algorithm;
use crate::controller::{Controller, Limits};
use crate::error::{OutputError, SimError, StudyError};
use crate::integrate::Integrator;
use crate::kinematic::LltGains;
use crate::report::{summarize, write_csv, AlgorithmSummary};
use crate::sim::{simulate_with, Plant, RunControl, RunLog, SimOptions};
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{ParamSet, RobotModel};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Everything a study run needs besides the model and the trajectories.
#[derive(Clone, Debug, PartialEq)]
pub struct CircleStudy {
    /// Initial root pose (x, y, theta) of the platform (empty for a fixed base).
    pub root_pose0: Vec<f64>,
    /// Initial manipulator joint positions.
    pub arm0: Vec<f64>,
    /// Kinematic gains.
    pub llt: LltGains,
    /// Lambda (one value for every joint).
    pub lambda: f64,
    /// K(0) of the two wheel entries of z.
    pub k0_wheels: f64,
    /// K(0) of the manipulator entries of z.
    pub k0_arm: f64,
    /// K(0) per entry of z, instead of `k0_wheels` and `k0_arm` (for robots whose joints differ
    /// by orders of magnitude in inertia, where one K would make the loop stiff or slow).
    pub k0: Option<Vec<f64>>,
    /// Initial wheel rates eta(0), one per wheel (empty: at rest; the manipulator starts at
    /// rest).
    pub eta0: Vec<f64>,
    /// Gamma (one value for every parameter).
    pub gamma: f64,
    /// Gamma per parameter of `params`, instead of `gamma` (for example from
    /// [`crate::gains::model_gains`]).
    pub gamma_entries: Option<Vec<f64>>,
    /// The scalar gain gamma of the natural adaptation law (`adaptive_natural`).
    pub natural_gamma: f64,
    /// The parameter set of the adaptive law.
    pub params: ParamSet,
    /// The controller's initial estimate is `guess_factor` times the true parameter vector
    /// (unless `a_hat0` gives it).
    pub guess_factor: f64,
    /// The simulated robot's standard parameters, when they differ from the description's
    /// (the controller's model is the description; its regressor depends on the kinematics
    /// alone, which the two share).
    pub a_true: Option<Vec<f64>>,
    /// The controller's initial estimate a_hat(0), in `params`, instead of `guess_factor`
    /// times the truth.
    pub a_hat0: Option<Vec<f64>>,
    /// Run options.
    pub sim: SimOptions,
    /// Opt-in robust modifications of the adaptive law (off in the paper's study).
    pub robust: Robust,
    /// Whether the controllers enforce the description's limits: torque saturation with frozen
    /// adaptation, faults outside the position and velocity limits (off in the paper's study,
    /// whose controllers have no input limits).
    pub limits: bool,
    /// Measurement noise seen by the controller (sampled-data runs only; none in the study).
    pub noise: Option<Noise>,
    /// Amplitudes of an unmodelled disturbance torque d_i(t) = A_i sin(1.3 t + i) on each entry
    /// of z (empty: none).
    pub disturbance: Vec<f64>,
    /// The runs of the study, in order.
    pub runs: Vec<RunSpec>,
}

/// One run of a study: its name in logs and summaries, its algorithm, and the settings it
/// changes from the study's.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Name of the run (its CSV file is `<name>.csv`).
    pub name: String,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// K(0) of the wheels, instead of the study's.
    pub k0_wheels: Option<f64>,
    /// K(0) of the manipulator joints, instead of the study's.
    pub k0_arm: Option<f64>,
    /// Simulated time, instead of the study's.
    pub t_end: Option<f64>,
    /// Log interval, instead of the study's.
    pub log_interval: Option<f64>,
}

impl RunSpec {
    /// A run of `algorithm` with the study's settings, named after the algorithm.
    pub fn of(algorithm: Algorithm) -> RunSpec {
        RunSpec {
            name: algorithm.name().to_string(),
            algorithm,
            k0_wheels: None,
            k0_arm: None,
            t_end: None,
            log_interval: None,
        }
    }

    /// The paper's three algorithms: a) adaptive, b) exact linearization, c) kinematic only.
    pub fn paper_three() -> Vec<RunSpec> {
        [
            Algorithm::Adaptive,
            Algorithm::ExactLinearization,
            Algorithm::Kinematic,
        ]
        .into_iter()
        .map(RunSpec::of)
        .collect()
    }

    /// The adaptive law from small gains, `adaptive_small_gains`: K_i(0) = 1 for the arm joints
    /// (a twentieth of the study's 20) and 100 for the wheels (a third of 300), run for 800 s,
    /// which brings every error's maximum over the last 10 % of the run below 1e-3. With the
    /// wheels at K_i(0) = 1 too, their gains grow only to about 8.5 and the platform error
    /// stays near 2e-3 after 20,000 s: the wheels' large reflected inertia needs a large K.
    pub fn small_gains() -> RunSpec {
        RunSpec {
            name: "adaptive_small_gains".into(),
            algorithm: Algorithm::Adaptive,
            k0_wheels: Some(100.0),
            k0_arm: Some(1.0),
            t_end: Some(800.0),
            log_interval: Some(0.1),
        }
    }
}

impl CircleStudy {
    /// The settings of this project's reproduction of the paper's study.
    pub fn paper() -> CircleStudy {
        CircleStudy {
            // The desired unicycle point starts at (0, -10) heading 0. The root frame starts at
            // (-0.8, -10.4), turned by -0.3 rad; the tracked axle midpoint, 0.3 m ahead of it,
            // starts at (-0.513, -10.489): 0.513 m behind and 0.489 m outside the desired point.
            root_pose0: vec![-0.8, -10.4, -0.3],
            // Desired (pi/2, 1, pi/2); start at (pi/2 - 0.5, 0.7, pi/2 + 0.5).
            arm0: vec![
                std::f64::consts::FRAC_PI_2 - 0.5,
                0.7,
                std::f64::consts::FRAC_PI_2 + 0.5,
            ],
            llt: LltGains {
                k0: 2.0,
                k1: 2.0,
                eps: 0.2,
                gamma: 0.0,
                t0: 0.0,
                delta: 1e-6,
            },
            lambda: 2.0,
            k0_wheels: 300.0,
            k0_arm: 20.0,
            k0: None,
            // Rolling at the desired speed, v = 10 m/s and w = 1 rad/s: with r = 2 and b = 1,
            // eta = ((v + w) / 2, (v - w) / 2).
            eta0: vec![5.5, 4.5],
            // Gamma = 1: with 0.2 the errors still swing by 1e-3 after 300 s.
            gamma: 1.0,
            gamma_entries: None,
            natural_gamma: 1.0,
            params: ParamSet::Base,
            guess_factor: 0.6,
            a_true: None,
            a_hat0: None,
            sim: SimOptions {
                t_end: 200.0,
                integrator: Integrator::DormandPrince {
                    rtol: 1e-7,
                    atol: 1e-10,
                    max_step: 0.05,
                },
                control_rate: None,
                log_interval: 0.02,
            },
            robust: Robust::default(),
            limits: false,
            noise: None,
            disturbance: Vec::new(),
            runs: RunSpec::paper_three()
                .into_iter()
                .chain([RunSpec::small_gains()])
                .collect(),
        }
    }
}

/// The summary the study writes as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct StudySummary {
    /// Per run, by name.
    pub algorithms: BTreeMap<String, AlgorithmSummary>,
    /// The robot description's name.
    pub robot: String,
    /// Wall-clock time of all runs, s.
    pub wall_seconds: f64,
}

/// Runs one algorithm of the study with the study's settings.
pub fn run_algorithm<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    algorithm: Algorithm,
) -> Result<RunLog, SimError> {
    run_spec(
        model,
        platform,
        arm,
        study,
        &RunSpec::of(algorithm),
        &RunControl::default(),
        &mut |_| {},
    )
}

/// The study's initial state q(0), z(0) on `model`: the root pose, the arm posture and the
/// wheel rates of the study, the wheel angles 0 and the arm at rest; the lengths are checked.
pub fn initial_state<M: RobotModel>(
    model: &M,
    study: &CircleStudy,
) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let d = model.dims();
    let mut q0 = vec![0.0; d.n];
    let lay = d.layout;
    if study.root_pose0.len() != lay.pose {
        return Err(SimError::Setup(format!(
            "the initial root pose has {} entries, the model's platform pose {}",
            study.root_pose0.len(),
            lay.pose
        )));
    }
    q0[lay.pose_q()].copy_from_slice(&study.root_pose0);
    if !study.eta0.is_empty() && study.eta0.len() != lay.wheels {
        return Err(SimError::Setup(format!(
            "the initial wheel rates have {} entries, and the model's eta has {} wheel rates",
            study.eta0.len(),
            lay.wheels
        )));
    }
    if study.arm0.len() != lay.arm {
        return Err(SimError::Setup(format!(
            "the initial arm posture has {} joints, the model {}",
            study.arm0.len(),
            lay.arm
        )));
    }
    q0[lay.arm_q()].copy_from_slice(&study.arm0);
    let mut z0 = vec![0.0; d.nz];
    if !study.eta0.is_empty() {
        z0[lay.wheels_z()].copy_from_slice(&study.eta0);
    }
    Ok((q0, z0))
}

/// What one run starts from: the controller's gains, the plant, a_hat(0) and the initial state,
/// as the study and the run's overrides give them ([`run_setup`]).
pub struct RunSetup<'m, M: RobotModel> {
    /// K(0), Gamma, Lambda and the parameter set.
    pub gains: DynamicGains,
    /// The plant (true parameters, disturbance, noise).
    pub plant: Plant<'m, M>,
    /// a_hat(0) in the study's parameter set.
    pub a_hat0: Vec<f64>,
    /// q(0).
    pub q0: Vec<f64>,
    /// z(0).
    pub z0: Vec<f64>,
}

impl<M: RobotModel> RunSetup<'_, M> {
    /// The controller of `algorithm` on this setup, with `limits` (for a control loop of your
    /// own; [`run_spec`] simulates it).
    pub fn controller<'s, T: PlatformTrajectory, A: ArmTrajectory>(
        &'s self,
        study: &'s CircleStudy,
        platform: &'s T,
        arm: &'s A,
        algorithm: Algorithm,
        limits: Limits<'s>,
    ) -> Result<Box<dyn Controller + 's>, SimError> {
        let spec = ControllerSpec {
            algorithm,
            llt: study.llt,
            gains: &self.gains,
            robust: &study.robust,
            a_true: &self.plant.a_true,
            a_true_set: &self.plant.a_true_set,
            a_hat0: &self.a_hat0,
            limits,
        };
        algorithm
            .build(self.plant.model, platform, arm, spec)
            .map_err(|e| SimError::Controller(e.to_string()))
    }
}

/// The gains, plant, a_hat(0) and initial state of one run of a study, the lengths checked.
pub fn run_setup<'m, M: RobotModel>(
    model: &'m M,
    study: &CircleStudy,
    spec: &RunSpec,
) -> Result<RunSetup<'m, M>, SimError> {
    let d = model.dims();
    let p = d.params(study.params);
    let (kw, ka) = (
        spec.k0_wheels.unwrap_or(study.k0_wheels),
        spec.k0_arm.unwrap_or(study.k0_arm),
    );
    let k0 = match (&study.k0, spec.k0_wheels.is_some() || spec.k0_arm.is_some()) {
        (Some(k), false) => {
            if k.len() != d.nz {
                return Err(SimError::Setup(format!(
                    "K(0) has {} entries, z has {}",
                    k.len(),
                    d.nz
                )));
            }
            k.clone()
        }
        _ => d.layout.per_z(kw, ka).collect(),
    };
    let gamma = match &study.gamma_entries {
        Some(g) if g.len() != p => {
            return Err(SimError::Setup(format!(
                "Gamma has {} entries, the parameter set {p}",
                g.len()
            )))
        }
        Some(g) => g.clone(),
        None => vec![study.gamma; p],
    };
    let gains = DynamicGains {
        lambda: vec![study.lambda; d.layout.arm],
        k0,
        gamma,
        params: study.params,
        natural_gamma: study.natural_gamma,
    };
    let mut plant = match &study.a_true {
        None => Plant::nominal(model, study.params),
        Some(a) => Plant::with_params(model, study.params, a.clone())?,
    };
    plant.noise = study.noise.clone();
    if !study.disturbance.is_empty() {
        if study.disturbance.len() != d.nz {
            return Err(SimError::Setup(format!(
                "the disturbance has {} amplitudes, z has {} entries",
                study.disturbance.len(),
                d.nz
            )));
        }
        let amp = study.disturbance.clone();
        plant.disturbance = Some(Box::new(move |t: f64| {
            amp.iter()
                .enumerate()
                .map(|(i, a)| a * (1.3 * t + i as f64).sin())
                .collect()
        }));
    }
    let a_hat0: Vec<f64> = match &study.a_hat0 {
        Some(a) if a.len() == p => a.clone(),
        Some(a) => {
            return Err(SimError::Setup(format!(
                "a_hat(0) has {} entries, the parameter set {p}",
                a.len()
            )))
        }
        None => plant
            .a_true_set
            .iter()
            .map(|a| a * study.guess_factor)
            .collect(),
    };
    let (q0, z0) = initial_state(model, study)?;
    Ok(RunSetup {
        gains,
        plant,
        a_hat0,
        q0,
        z0,
    })
}

/// Runs one run of a study, reporting the simulated time to `progress`.
pub fn run_spec<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    spec: &RunSpec,
    run: &RunControl,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, SimError> {
    let setup = run_setup(model, study, spec)?;
    let limits = if study.limits {
        Limits::of_model(model)
    } else {
        Limits::none()
    };
    let mut ctl = setup.controller(study, platform, arm, spec.algorithm, limits)?;
    let mut sim = study.sim;
    if let Some(t) = spec.t_end {
        sim.t_end = t;
    }
    if let Some(l) = spec.log_interval {
        sim.log_interval = l;
    }
    let mut log = simulate_with(
        &mut *ctl,
        &setup.plant,
        &setup.q0,
        &setup.z0,
        &sim,
        run,
        progress,
    )
    .map_err(|e| e.in_run(&spec.name))?;
    log.name = spec.name.clone();
    Ok(log)
}

/// Runs the study's runs, writes logs, figures and `summary.json` into `out`, and returns the
/// summary.
pub fn run_study<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    out: &Path,
) -> Result<(StudySummary, Vec<RunLog>), StudyError> {
    run_study_with(
        model,
        platform,
        arm,
        study,
        out,
        &RunControl::default(),
        &mut |_, _| {},
    )
}

/// [`run_study`], started and stopped by `run` (a study of one run only: see
/// [`RunControl`]; the stopped run's log holds the checkpoint), reporting (run index, simulated
/// time) to `progress`.
pub fn run_study_with<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    out: &Path,
    run: &RunControl,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(StudySummary, Vec<RunLog>), StudyError> {
    if study.runs.is_empty() {
        return Err(SimError::Setup("no run to do: the study lists no algorithm".into()).into());
    }
    if (run.stop_at.is_some() || run.resume.is_some()) && study.runs.len() != 1 {
        return Err(SimError::Setup(format!(
            "stopping or resuming a run needs a scenario of one run; this one has {}",
            study.runs.len()
        ))
        .into());
    }
    let start = std::time::Instant::now();
    let mut logs = Vec::new();
    for (k, spec) in study.runs.iter().enumerate() {
        logs.push(run_spec(
            model,
            platform,
            arm,
            study,
            spec,
            run,
            &mut |t| progress(k, t),
        )?);
    }
    let wall = start.elapsed().as_secs_f64();
    let summary = write_outputs(model, study, &logs, out, wall)?;
    Ok((summary, logs))
}

/// Writes a study's logs (one CSV per run), figures and `summary.json` into `out`, and returns
/// the summary: what `mm simulate` writes, also for runs whose loop ran elsewhere (a physics
/// engine: [`crate::sim::sample_of`] makes their samples). `wall` is the wall time the summary
/// reports.
pub fn write_outputs<M: RobotModel>(
    model: &M,
    study: &CircleStudy,
    logs: &[RunLog],
    out: &Path,
    wall: f64,
) -> Result<StudySummary, StudyError> {
    let tol = match study.sim.integrator {
        Integrator::DormandPrince { rtol, .. } => 100.0 * rtol,
        Integrator::Rk4 { .. } => 1e-6,
    };
    let summary = StudySummary {
        algorithms: logs
            .iter()
            .map(|l| {
                let mut s = summarize(l, tol);
                s.flag_efforts(model.effort_limits(), model.u_names());
                (l.name.clone(), s)
            })
            .collect(),
        robot: model.name().to_string(),
        wall_seconds: wall,
    };
    std::fs::create_dir_all(out).map_err(|e| OutputError::file(out, e))?;
    for log in logs {
        let p = out.join(format!("{}.csv", log.name));
        write_csv(log, &p).map_err(|e| OutputError::file(&p, e))?;
    }
    crate::figures::write_figures(model, study.params, logs, out)?;
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| OutputError::Encode(e.to_string()))?;
    std::fs::write(out.join("summary.json"), json).map_err(|e| OutputError::file(out, e))?;
    Ok(summary)
}

/// Records the robot description a study ran on in its `summary.json` (field `description`),
/// so that tools that read the outputs (`mm animate`) find the geometry without being told.
pub fn record_description(out: &Path, description: &Path) -> Result<(), OutputError> {
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| OutputError::file(&path, e))?;
    let mut v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| OutputError::file(&path, e))?;
    let abs = std::fs::canonicalize(description).unwrap_or_else(|_| description.to_path_buf());
    v["description"] = serde_json::Value::String(abs.display().to_string());
    let json = serde_json::to_string_pretty(&v).map_err(|e| OutputError::Encode(e.to_string()))?;
    std::fs::write(&path, json).map_err(|e| OutputError::file(&path, e))
}
