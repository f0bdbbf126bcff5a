//! Simulation scenarios (`mm simulate SCENARIO.toml`): a robot description, a desired
//! trajectory, the controllers and their gains, the initial state and the run options.
//!
//! ```toml
//! robot = "../robots/rtr_2_0.urdf"      # relative to the scenario file
//! output = "../target/circle"           # optional; default target/<scenario name>
//! algorithms = ["adaptive", "exact_linearization", "kinematic"]
//!
//! [trajectory]                           # circle | line | figure_eight | waypoints
//!                                        # (a fixed base has none)
//! kind = "circle"
//! radius = 10.0
//! rate = 1.0
//!
//! [arm]                                  # constant | sine | table (file, and position for the
//!                                        # joints the file does not move)
//! kind = "constant"
//! position = [1.5707963267948966, 1.0, 1.5707963267948966]
//!
//! [initial]
//! root_pose = [-0.8, -10.4, -0.3]       # none for a fixed base
//! arm = [1.0707963267948966, 0.7, 2.0707963267948966]
//! eta = [5.5, 4.5]                       # one per wheel (3 on a (3,0) platform); default 0
//!
//! [kinematic]                            # Lee-Lee-Teng gains (the holonomic law of a (3,0)
//!                                        # platform uses k0 and k1)
//! k0 = 2.0
//! k1 = 2.0
//! eps = 0.2
//! gamma = 0.0
//!
//! [dynamic]                              # (a scenario of kinematic runs only may leave it
//!                                        # out: Lambda is then 2)
//! lambda = 2.0
//! k0_wheels = 300.0
//! k0_arm = 20.0
//! # k0 = [..]                          # K(0) per entry of z instead (wheels first)
//! gamma = 0.2
//! params = "base"
//! guess_factor = 0.6
//! # gains = "model"                    # K(0), a bound on K (sampled timing) and Gamma from the
//! #                                    # model (mm_runtime::gains), each unless given above
//! # bandwidth = 100.0                  # the rule's omega, rad/s; adaptation_rate = 1.0 (1/s)
//! # k_max = [..]                       # a bound on K per entry of z (K_i <= k_max[i])
//! # projection = 1.0                   # a_hat within a +- 1.0 |a| of the description's values
//! # natural_gamma = 1.0                # the gain of adaptive_natural (params = "standard")
//!
//! [simulation]
//! t_end = 60.0
//! integrator = "dormand_prince"         # or "rk4" with dt
//! rtol = 1e-7
//! atol = 1e-10
//! max_step = 0.05
//! log_interval = 0.02
//! # timing = "sampled"                  # default: the controller runs at control_rate with the
//! # control_rate = 1000.0               # command held; "continuous" co-integrates controller
//! #                                     # and plant (the paper's study)
//! # limits = true                       # torque saturation, position and velocity faults;
//! #                                     # default: on when the description gives effort limits
//!
//! # [measured]                          # also write <output>/<run>.measured.csv: the data
//! # q_std = 1e-3                        # format of `mm identify` (t, q:, qd:, qdd:, tau:) at
//! # qd_std = 1e-2                       # the log interval, with Gaussian noise of these
//! # tau_std = 0.5                       # deviations (default 0); accelerations = false leaves
//! # accelerations = true                # out the qdd: columns (the exact plant accelerations)
//! # seed = 1
//! ```

use mm_codegen::error::one_line;
use mm_runtime::control::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::kinematic::LltGains;
use mm_runtime::sim::SimOptions;
use mm_runtime::study::{CircleStudy, RunSpec};
use mm_runtime::trajectory::Segment;
use mm_runtime::trajectory::{
    ArmTrajectory, Circle, ConstantArm, FigureEight, Line, PlatformTrajectory, SineArm, Waypoints,
};
use mm_runtime::ParamSet;
use mm_runtime::Real;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The control rate of a sampled-data scenario that names none, Hz.
pub const DEFAULT_CONTROL_RATE: f64 = 1000.0;

/// A whole scenario file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Robot description, relative to the scenario file.
    pub robot: PathBuf,
    /// Output directory, relative to the scenario file.
    pub output: Option<PathBuf>,
    /// Algorithms to run, each with the scenario's settings (the paper's three by default).
    pub algorithms: Option<Vec<String>>,
    /// Runs with their own names and settings (`[[runs]]` tables), instead of `algorithms`.
    pub runs: Option<Vec<RunTable>>,
    /// Desired platform trajectory.
    /// The platform's desired trajectory (absent only for a fixed base).
    #[serde(default)]
    pub trajectory: Option<TrajectorySpec>,
    /// Desired arm trajectory.
    pub arm: ArmSpec,
    /// Initial state.
    pub initial: InitialSpec,
    /// Kinematic gains.
    #[serde(default)]
    pub kinematic: KinematicSpec,
    /// Dynamic gains.
    pub dynamic: DynamicSpec,
    /// Run options.
    pub simulation: SimulationSpec,
    /// Monte Carlo settings of `mm sweep` (see [`crate::sweep`]).
    #[serde(default)]
    pub sweep: Option<crate::sweep::SweepSpec>,
    /// Synthetic measured data written beside each run's log.
    #[serde(default)]
    pub measured: Option<MeasuredSpec>,
}

/// The `[measured]` table: each run's samples as measured data (`mm identify`'s format), with
/// noise.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasuredSpec {
    /// Standard deviation of the noise on q (m or rad).
    #[serde(default)]
    pub q_std: f64,
    /// On the rates z.
    #[serde(default)]
    pub qd_std: f64,
    /// On the accelerations.
    #[serde(default)]
    pub qdd_std: f64,
    /// On the torques (N m or N).
    #[serde(default)]
    pub tau_std: f64,
    /// Whether to write the `qdd:` columns.
    #[serde(default = "yes")]
    pub accelerations: bool,
    /// The noise generator's seed.
    #[serde(default = "one_seed")]
    pub seed: u64,
}

fn yes() -> bool {
    true
}

fn one_seed() -> u64 {
    1
}

/// One `[[runs]]` table: a named run of an algorithm with settings of its own.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RunTable {
    /// Name of the run (its CSV log is `<name>.csv`).
    pub name: String,
    /// The algorithm (`adaptive`, `exact_linearization`, `slotine_li_known`, `kinematic`).
    pub algorithm: String,
    /// K(0) of the wheels, instead of `dynamic.k0_wheels`.
    pub k0_wheels: Option<f64>,
    /// K(0) of the arm joints, instead of `dynamic.k0_arm`.
    pub k0_arm: Option<f64>,
    /// Simulated time, instead of `simulation.t_end`.
    pub t_end: Option<f64>,
    /// Log interval, instead of `simulation.log_interval`.
    pub log_interval: Option<f64>,
}

/// The desired platform trajectory.
#[derive(Deserialize, Debug)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// x = R sin(w t), y = -R cos(w t), theta = w t.
    Circle {
        /// R.
        radius: f64,
        /// w.
        rate: f64,
    },
    /// A straight line.
    Line {
        /// Start point.
        start: [f64; 2],
        /// Heading.
        heading: f64,
        /// Speed.
        speed: f64,
    },
    /// A figure eight.
    FigureEight {
        /// Size.
        size: f64,
        /// Rate.
        rate: f64,
    },
    /// Piecewise quintic through waypoints.
    Waypoints {
        /// Times.
        times: Vec<f64>,
        /// Poses (x, y, theta).
        points: Vec<[f64; 3]>,
    },
}

/// The desired arm trajectory.
#[derive(Deserialize, Debug)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ArmSpec {
    /// A constant posture.
    Constant {
        /// Joint positions.
        position: Vec<f64>,
    },
    /// q_i = c_i + A_i sin(w_i t).
    Sine {
        /// Centres.
        centre: Vec<f64>,
        /// Amplitudes.
        amplitude: Vec<f64>,
        /// Rates.
        rate: Vec<f64>,
    },
    /// A motion played back from a CSV of `t`, `q:<joint>` and `qd:<joint>` columns (what
    /// `mm excite` writes; other columns are ignored), relative to the scenario file, repeated
    /// with its span as the period; joints without columns hold `position`.
    Table {
        /// The CSV file.
        file: PathBuf,
        /// Positions of the joints the file does not move (one per arm joint); not needed when
        /// the file moves every arm joint.
        #[serde(default)]
        position: Option<Vec<f64>>,
    },
}

/// The initial state.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Root pose (x, y, theta); absent for a fixed base.
    #[serde(default)]
    pub root_pose: Vec<f64>,
    /// Manipulator joint positions.
    pub arm: Vec<f64>,
    /// Initial wheel rates, one per wheel (absent: at rest).
    #[serde(default)]
    pub eta: Vec<f64>,
}

/// Lee-Lee-Teng gains (defaults: k0 = k1 = 2, eps = 0.2, gamma = 0, t0 = 0, delta = 1e-6).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct KinematicSpec {
    /// k0.
    pub k0: f64,
    /// k1.
    pub k1: f64,
    /// eps.
    pub eps: f64,
    /// gamma.
    pub gamma: f64,
    /// t0.
    pub t0: f64,
    /// delta.
    pub delta: f64,
}

impl Default for KinematicSpec {
    fn default() -> Self {
        let g = LltGains::default();
        KinematicSpec {
            k0: g.k0,
            k1: g.k1,
            eps: g.eps,
            gamma: g.gamma,
            t0: g.t0,
            delta: g.delta,
        }
    }
}

/// Dynamic gains.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct DynamicSpec {
    /// Lambda.
    pub lambda: f64,
    /// K(0) of the wheels (not needed for a fixed base, which has none).
    pub k0_wheels: Option<f64>,
    /// K(0) of the arm (needed unless `k0` or `gains = "model"` gives it).
    pub k0_arm: Option<f64>,
    /// K(0) per entry of z (wheels first), instead of `k0_wheels` and `k0_arm`.
    pub k0: Option<Vec<f64>>,
    /// Gamma (one value for every parameter; needed unless `gains = "model"` gives it).
    pub gamma: Option<f64>,
    /// `"model"`: K(0), the bound on K (sampled timing) and Gamma from the model
    /// ([`mm_runtime::gains`]), each unless given here; `"given"` (the default): as written.
    #[serde(default)]
    pub gains: Option<String>,
    /// The gain rule's bandwidth omega, rad/s (default 100).
    pub bandwidth: Option<f64>,
    /// The gain rule's adaptation rate omega_a, 1/s (default 1).
    pub adaptation_rate: Option<f64>,
    /// The bound on K per entry of z (`K_i <= k_max[i]`), instead of the gain rule's.
    pub k_max: Option<Vec<f64>>,
    /// Projection of a_hat onto the box `a +- projection |a|` around the description's values
    /// in the parameter set (a relative half-width > 0; none when absent).
    pub projection: Option<f64>,
    /// The scalar gain gamma of the natural adaptation law (`adaptive_natural`; default 1).
    pub natural_gamma: Option<f64>,
    /// "standard" or "base".
    #[serde(default = "base")]
    pub params: String,
    /// a_hat(0) = guess_factor * a.
    pub guess_factor: f64,
}

fn base() -> String {
    "base".into()
}

/// Run options.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// End time.
    pub t_end: f64,
    /// "dormand_prince" or "rk4".
    pub integrator: String,
    /// Relative tolerance (Dormand-Prince).
    pub rtol: Option<f64>,
    /// Absolute tolerance (Dormand-Prince).
    pub atol: Option<f64>,
    /// Largest step (Dormand-Prince).
    pub max_step: Option<f64>,
    /// Step (RK4).
    pub dt: Option<f64>,
    /// Sampled-data control rate, Hz (1000 when absent).
    pub control_rate: Option<f64>,
    /// "sampled" (the default: the controller is called at control_rate, the command held) or
    /// "continuous" (controller and plant one ODE, as the paper's study).
    pub timing: Option<String>,
    /// Whether the controllers enforce the description's limits (torque saturation with frozen
    /// adaptation, position and velocity faults); when absent, on where the description gives
    /// effort limits ([`gives_effort_limits`], applied by [`Prepared::study_for`]).
    pub limits: Option<bool>,
    /// Log interval.
    pub log_interval: f64,
}

/// A platform trajectory of any supported kind.
pub enum AnyTrajectory {
    /// Circle.
    Circle(Circle),
    /// Line.
    Line(Line),
    /// Figure eight.
    FigureEight(FigureEight),
    /// Waypoints.
    Waypoints(Waypoints<Vec<Segment>>),
    /// None given: the platform stands at the origin (what a fixed base follows).
    Standing,
}

impl AnyTrajectory {
    /// Whether the scenario gave a platform trajectory (a mobile platform needs one).
    pub fn is_given(&self) -> bool {
        !matches!(self, AnyTrajectory::Standing)
    }
}

/// An arm trajectory of any supported kind.
pub enum AnyArm {
    /// Constant.
    Constant(ConstantArm<Vec<f64>>),
    /// Sine.
    Sine(SineArm<Vec<f64>>),
    /// Played back from a table.
    Table(mm_runtime::trajectory::TableArm),
}

impl PlatformTrajectory for AnyTrajectory {
    fn pose<D: Real>(&self, t: D) -> [D; 3] {
        match self {
            AnyTrajectory::Circle(c) => c.pose(t),
            AnyTrajectory::Line(l) => l.pose(t),
            AnyTrajectory::FigureEight(e) => e.pose(t),
            AnyTrajectory::Waypoints(w) => w.pose(t),
            AnyTrajectory::Standing => [t * D::from(0.0); 3],
        }
    }
}

impl ArmTrajectory for AnyArm {
    fn len(&self) -> usize {
        match self {
            AnyArm::Constant(c) => c.len(),
            AnyArm::Sine(s) => s.len(),
            AnyArm::Table(s) => s.len(),
        }
    }
    fn position<D: Real>(&self, joint: usize, t: D) -> D {
        match self {
            AnyArm::Constant(c) => c.position(joint, t),
            AnyArm::Sine(s) => s.position(joint, t),
            AnyArm::Table(s) => s.position(joint, t),
        }
    }
}

/// A parsed scenario, ready to run.
pub struct Prepared {
    /// The robot description's path.
    pub robot: PathBuf,
    /// Output directory.
    pub output: PathBuf,
    /// The study settings, with its runs.
    pub study: CircleStudy,
    /// Platform trajectory ([`AnyTrajectory::Standing`] when the scenario gives none).
    pub trajectory: AnyTrajectory,
    /// Arm trajectory.
    pub arm: AnyArm,
    /// The `[sweep]` table, if any.
    pub sweep: Option<crate::sweep::SweepSpec>,
    /// The `[measured]` table, if any.
    pub measured: Option<MeasuredSpec>,
    /// The gain rule, when `gains = "model"` (applied by [`Prepared::study_for`]).
    pub gain_rule: Option<GainRuleUse>,
    /// The relative half-width of the box a_hat is projected onto (applied by
    /// [`Prepared::study_for`]).
    pub projection: Option<f64>,
    /// `simulation.limits` as written. Absent, the study's `limits` is false until
    /// [`Prepared::study_for`] turns them on where the description gives effort limits.
    pub limits: Option<bool>,
    /// Whether the scenario gives its `[dynamic]` table (one whose runs are all kinematic may
    /// leave it out, and then has no gains a dynamic controller could use).
    pub dynamic_given: bool,
}

/// Whether a model's description gives an effort limit on any actuated joint (a finite entry
/// of [`mm_runtime::RobotModel::effort_limits`]): the default of `simulation.limits`.
pub fn gives_effort_limits<M: mm_runtime::RobotModel>(model: &M) -> bool {
    model.effort_limits().iter().any(|v| v.is_finite())
}

/// What the gain rule of a scenario gives: the rule's settings, and which gains the scenario
/// leaves to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRuleUse {
    /// The rule's settings.
    pub rule: mm_runtime::gains::GainRule,
    /// K(0) from the rule (the scenario gives no list `k0`); `k0_wheels` and `k0_arm`, where
    /// given, replace the rule's entries of the wheels and of the arm.
    pub k0: bool,
    /// Gamma from the rule (the scenario gives no `gamma`).
    pub gamma: bool,
    /// The bound on K from the rule (the scenario gives no `k_max`; sampled timing only).
    pub k_max: bool,
}

impl Prepared {
    /// The arm trajectory's, the initial posture's, pose's and wheel rates' lengths against the
    /// model: a mismatch names the table and the entries the model expects.
    fn check_lengths<M: mm_runtime::RobotModel>(&self, model: &M) -> Result<(), String> {
        let lay = model.dims().layout;
        let q_names = model.q_names();
        let (arm_names, wheel_names) = (&q_names[lay.arm_q()], &model.z_names()[lay.wheels_z()]);
        let pose = ["x", "y", "theta"];
        let checks: [(&str, usize, &[&str]); 4] = [
            ("arm: the arm trajectory", self.arm.len(), arm_names),
            ("initial.arm", self.study.arm0.len(), arm_names),
            (
                "initial.root_pose",
                self.study.root_pose0.len(),
                &pose[..lay.pose],
            ),
            ("initial.eta", self.study.eta0.len(), wheel_names),
        ];
        for (what, got, names) in checks {
            // No eta means at rest.
            if what == "initial.eta" && got == 0 {
                continue;
            }
            if got != names.len() {
                let list = if names.is_empty() {
                    "none (a fixed base)".to_string()
                } else {
                    names.join(", ")
                };
                return Err(format!(
                    "{what} has {got} entries, the model needs {}: {list}",
                    names.len()
                ));
            }
        }
        Ok(())
    }

    /// The study's settings on `model`: as written, with the gain rule's K(0), bound on K and
    /// Gamma where the scenario leaves them to it (`gains = "model"`), and the limits on where
    /// the scenario does not say and the description gives effort limits.
    pub fn study_for<M: mm_runtime::RobotModel>(&self, model: &M) -> crate::Result<CircleStudy> {
        self.check_lengths(model)?;
        let mut study = self.study.clone();
        if self.limits.is_none() {
            study.limits = gives_effort_limits(model);
        }
        if let Some(w) = self.projection {
            let a = model.param_values(study.params);
            let lo = a.iter().map(|v| v - w * v.abs()).collect();
            let hi = a.iter().map(|v| v + w * v.abs()).collect();
            study.robust.projection = Some((lo, hi));
        }
        let Some(g) = &self.gain_rule else {
            return Ok(study);
        };
        let (traj, arm) = (&self.trajectory, &self.arm);
        let gains = mm_runtime::gains::model_gains(model, traj, arm, &study, &g.rule)
            .map_err(|e| format!("dynamic.gains = \"model\": {e}"))?;
        if g.k0 {
            // k0_wheels and k0_arm, where the scenario gives them, replace the rule's entries.
            let mut k0 = gains.k0;
            let lay = model.dims().layout;
            for (given, entries) in [
                (study.k0_wheels, lay.wheels_z()),
                (study.k0_arm, lay.arm_z()),
            ] {
                if given > 0.0 {
                    k0[entries].fill(given);
                }
            }
            study.k0 = Some(k0);
        }
        if g.gamma {
            study.gamma_entries = Some(gains.gamma);
        }
        if g.k_max {
            study.robust.gain_bound = gains.k_max;
        }
        Ok(study)
    }

    /// Checks the scenario against the robot's platform kind: a mobile platform needs a desired
    /// trajectory, an initial root pose and K(0) of its wheels (for every run that does not set
    /// its own); a fixed base has no platform trajectory.
    pub fn check_platform(&self, kind: mm_runtime::PlatformKind) -> crate::Result<()> {
        let s = &self.study;
        let k = kind.name();
        if kind == mm_runtime::PlatformKind::Fixed {
            if self.trajectory.is_given() {
                return Err(format!(
                    "trajectory: the robot's base is {k}, so it has no platform trajectory; remove [trajectory]"
                ).into());
            }
            return Ok(());
        }
        if !self.trajectory.is_given() {
            return Err(format!(
                "trajectory: missing; the robot's {k} platform needs a desired trajectory ([trajectory] kind = \"circle\", ...)"
            ).into());
        }
        if s.root_pose0.is_empty() {
            return Err(format!(
                "initial.root_pose: missing; the robot's {k} platform needs its initial pose (x, y, theta)"
            ).into());
        }
        // k0_wheels is positive when given (validated), so 0 means absent.
        let from_rule = self.gain_rule.is_some_and(|g| g.k0);
        let wheel_gain =
            |own: Option<f64>| from_rule || s.k0.is_some() || own.is_some() || s.k0_wheels > 0.0;
        if let Some(r) = s.runs.iter().find(|r| !wheel_gain(r.k0_wheels)) {
            return Err(format!(
                "dynamic.k0_wheels: missing; the robot's {k} platform needs K(0) of its wheels (or dynamic.k0 per entry of z, or k0_wheels in run '{}')",
                r.name
            ).into());
        }
        Ok(())
    }
}

/// A played-back arm motion from a CSV file with `t`, `q:<joint>` and `qd:<joint>` columns for
/// some of the arm joints `names` (what `mm excite` writes).
fn read_table(
    path: &Path,
    names: &[String],
    hold: Option<Vec<f64>>,
) -> Result<mm_runtime::trajectory::TableArm, String> {
    let text = std::fs::read_to_string(path).map_err(crate::Error::io(path, "cannot read file"))?;
    Ok(parse_table(
        &text,
        &path.display().to_string(),
        names,
        hold,
    )?)
}

/// A played-back arm table (`t`, `q:<joint>`, `qd:<joint>` columns, what `mm excite` writes)
/// from text already read: `origin` begins every error, `hold` is the scenario's
/// `arm.position` (the positions of the joints the table does not move).
pub fn parse_table(
    text: &str,
    origin: &str,
    names: &[String],
    hold: Option<Vec<f64>>,
) -> crate::Result<mm_runtime::trajectory::TableArm> {
    let p = origin;
    if let Some(h) = &hold {
        if h.len() != names.len() {
            return Err(format!(
                "arm.position has {} entries, the robot has {} arm joints: {}",
                h.len(),
                names.len(),
                names.join(", ")
            )
            .into());
        }
    }
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{p}: the file is empty"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let t_col = col("t").ok_or_else(|| format!("{p}: line 1: no column `t`"))?;
    let cols: Vec<Option<(usize, usize)>> = names
        .iter()
        .map(
            |n| match (col(&format!("q:{n}")), col(&format!("qd:{n}"))) {
                (Some(a), Some(b)) => Ok(Some((a, b))),
                (None, None) => Ok(None),
                _ => Err(format!(
                    "{p}: line 1: joint {n} needs both q:{n} and qd:{n}"
                )),
            },
        )
        .collect::<Result<_, _>>()?;
    // Without arm.position every arm joint must have its columns.
    let hold = match hold {
        Some(h) => h,
        None => {
            let missing: Vec<&str> = names
                .iter()
                .zip(&cols)
                .filter(|(_, c)| c.is_none())
                .map(|(n, _)| n.as_str())
                .collect();
            if !missing.is_empty() {
                return Err(format!(
                    "arm.position: missing, and {p} has no columns for {}: give the positions of the joints the table does not move, one per arm joint",
                    missing.join(", ")
                ).into());
            }
            vec![0.0; names.len()]
        }
    };
    let mut t = Vec::new();
    let mut data: Vec<Option<(Vec<f64>, Vec<f64>)>> = cols
        .iter()
        .map(|c| c.map(|_| (Vec::new(), Vec::new())))
        .collect();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |c: usize| -> Result<f64, String> {
            f.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!("{p}: line {}, column {}: not a finite number", k + 2, c + 1)
                })
        };
        t.push(num(t_col)?);
        for (c, d) in cols.iter().zip(data.iter_mut()) {
            if let (Some((a, b)), Some((q, qd))) = (c, d) {
                q.push(num(*a)?);
                qd.push(num(*b)?);
            }
        }
    }
    Ok(mm_runtime::trajectory::TableArm::new(t, data, hold).map_err(|e| format!("{p}: {e}"))?)
}

/// The range a numeric scenario key must lie in.
#[derive(Clone, Copy)]
enum Range {
    /// Any finite value.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite and != 0.
    NonZero,
    /// In (0, 1).
    Fraction,
}

/// Checks one numeric key: finite, and within its range. The message names the key.
fn check(key: &str, v: f64, range: Range) -> Result<(), String> {
    let (ok, need) = match range {
        Range::Finite => (v.is_finite(), "a finite number"),
        Range::Positive => (v.is_finite() && v > 0.0, "a finite number > 0"),
        Range::NonNegative => (v.is_finite() && v >= 0.0, "a finite number >= 0"),
        Range::NonZero => (v.is_finite() && v != 0.0, "a finite number other than 0"),
        Range::Fraction => (v.is_finite() && v > 0.0 && v < 1.0, "a number in (0, 1)"),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be {need}"))
    }
}

fn check_all(key: &str, vs: &[f64], range: Range) -> Result<(), String> {
    for (i, &v) in vs.iter().enumerate() {
        check(&format!("{key}[{i}]"), v, range)?;
    }
    Ok(())
}

/// Validates every numeric key of a parsed scenario by name.
fn validate(s: &Scenario) -> Result<(), String> {
    use Range::*;
    match &s.trajectory {
        None => {}
        Some(TrajectorySpec::Circle { radius, rate }) => {
            check("trajectory.radius", *radius, Positive)?;
            check("trajectory.rate", *rate, NonZero)?;
        }
        Some(TrajectorySpec::Line {
            start,
            heading,
            speed,
        }) => {
            check_all("trajectory.start", start, Finite)?;
            check("trajectory.heading", *heading, Finite)?;
            check("trajectory.speed", *speed, Finite)?;
        }
        Some(TrajectorySpec::FigureEight { size, rate }) => {
            check("trajectory.size", *size, NonZero)?;
            check("trajectory.rate", *rate, NonZero)?;
        }
        Some(TrajectorySpec::Waypoints { times, points }) => {
            check_all("trajectory.times", times, Finite)?;
            for (i, p) in points.iter().enumerate() {
                check_all(&format!("trajectory.points[{i}]"), p, Finite)?;
            }
        }
    }
    match &s.arm {
        ArmSpec::Constant { position } => check_all("arm.position", position, Finite)?,
        ArmSpec::Sine {
            centre,
            amplitude,
            rate,
        } => {
            check_all("arm.centre", centre, Finite)?;
            check_all("arm.amplitude", amplitude, Finite)?;
            check_all("arm.rate", rate, Finite)?;
        }
        ArmSpec::Table { position, .. } => {
            if let Some(p) = position {
                check_all("arm.position", p, Finite)?;
            }
        }
    }
    if !matches!(s.initial.root_pose.len(), 0 | 3) {
        return Err(format!(
            "initial.root_pose: {} entries; give x, y and theta (3), or none for a fixed base",
            s.initial.root_pose.len()
        ));
    }
    check_all("initial.root_pose", &s.initial.root_pose, Finite)?;
    check_all("initial.arm", &s.initial.arm, Finite)?;
    check_all("initial.eta", &s.initial.eta, Finite)?;
    let k = &s.kinematic;
    check("kinematic.k0", k.k0, Positive)?;
    check("kinematic.k1", k.k1, Positive)?;
    check("kinematic.eps", k.eps, Positive)?;
    check("kinematic.gamma", k.gamma, NonNegative)?;
    check("kinematic.t0", k.t0, Finite)?;
    check("kinematic.delta", k.delta, Positive)?;
    if let Some(m) = &s.measured {
        check("measured.q_std", m.q_std, NonNegative)?;
        check("measured.qd_std", m.qd_std, NonNegative)?;
        check("measured.qdd_std", m.qdd_std, NonNegative)?;
        check("measured.tau_std", m.tau_std, NonNegative)?;
    }
    let d = &s.dynamic;
    check("dynamic.lambda", d.lambda, Positive)?;
    if let Some(k) = d.k0_wheels {
        check("dynamic.k0_wheels", k, Positive)?;
    }
    let from_model = match d.gains.as_deref() {
        None | Some("given") => false,
        Some("model") => true,
        Some(other) => {
            return Err(format!(
                "dynamic.gains: unknown gains '{other}' (given, model)"
            ))
        }
    };
    if let Some(k) = d.k0_arm {
        check("dynamic.k0_arm", k, Positive)?;
    } else if d.k0.is_none() && !from_model {
        return Err(
            "dynamic.k0_arm: missing (give k0_arm, a list k0 = [..], or gains = \"model\")".into(),
        );
    }
    if let Some(k) = &d.k0 {
        check_all("dynamic.k0", k, Positive)?;
    }
    if let Some(k) = &d.k_max {
        check_all("dynamic.k_max", k, Positive)?;
    }
    if from_model && d.k0.is_none() {
        // A run's own K(0) replaces the rule's as a whole: a half the run does not give comes
        // from [dynamic], so it must be there.
        let half_missing = |r: &RunTable| {
            (r.k0_wheels.is_some() && r.k0_arm.is_none() && d.k0_arm.is_none())
                || (r.k0_arm.is_some() && r.k0_wheels.is_none() && d.k0_wheels.is_none())
        };
        if let Some((i, r)) = s
            .runs
            .iter()
            .flatten()
            .enumerate()
            .find(|(_, r)| half_missing(r))
        {
            return Err(format!(
                "runs[{i}] ('{}'): with gains = \"model\" a run gives both k0_wheels and k0_arm, or neither",
                r.name
            ));
        }
    }
    if let Some(w) = d.projection {
        check("dynamic.projection", w, Positive)?;
    }
    if let Some(g) = d.natural_gamma {
        check("dynamic.natural_gamma", g, Positive)?;
    }
    match d.gamma {
        Some(g) => check("dynamic.gamma", g, Positive)?,
        None if !from_model => {
            return Err("dynamic.gamma: missing (give gamma, or gains = \"model\")".into())
        }
        None => {}
    }
    for (key, v) in [
        ("dynamic.bandwidth", d.bandwidth),
        ("dynamic.adaptation_rate", d.adaptation_rate),
    ] {
        match v {
            Some(v) if !from_model => {
                return Err(format!(
                    "{key} = {v}: only the gain rule takes it (set gains = \"model\")"
                ))
            }
            Some(v) => check(key, v, Positive)?,
            None => {}
        }
    }
    check("dynamic.guess_factor", d.guess_factor, NonNegative)?;
    let m = &s.simulation;
    check("simulation.t_end", m.t_end, Positive)?;
    check("simulation.log_interval", m.log_interval, Positive)?;
    for (key, v, range) in [
        ("simulation.rtol", m.rtol, Fraction),
        ("simulation.atol", m.atol, Positive),
        ("simulation.max_step", m.max_step, Positive),
        ("simulation.dt", m.dt, Positive),
        ("simulation.control_rate", m.control_rate, Positive),
    ] {
        if let Some(v) = v {
            check(key, v, range)?;
        }
    }
    for (i, r) in s.runs.iter().flatten().enumerate() {
        for (key, v) in [
            ("k0_wheels", r.k0_wheels),
            ("k0_arm", r.k0_arm),
            ("t_end", r.t_end),
            ("log_interval", r.log_interval),
        ] {
            if let Some(v) = v {
                check(&format!("runs[{i}].{key}"), v, Positive)?;
            }
        }
    }
    Ok(())
}

/// Reads and checks a scenario file (TOML); errors name the file and the key.
pub fn load(path: &Path) -> crate::Result<Prepared> {
    let origin = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("{origin}: cannot read file: {e}"))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    from_toml(&text, &origin, dir, &stem)
}

/// Checks a scenario given as TOML text: relative paths are relative to `dir`, errors begin
/// with `origin`, and the default output directory is `target/<stem>`.
pub fn from_toml(text: &str, origin: &str, dir: &Path, stem: &str) -> crate::Result<Prepared> {
    let text = with_dynamic(text);
    let dynamic_given = matches!(text, std::borrow::Cow::Borrowed(_));
    let s: Scenario = toml::from_str(&text).map_err(|e| {
        let named = missing_table(&text, e.message());
        format!("{origin}: {}", named.unwrap_or(one_line(&e)))
    })?;
    let mut prep = prepare(s, origin, dir, stem)?;
    prep.dynamic_given = dynamic_given;
    Ok(prep)
}

/// The `[dynamic]` table of a scenario whose runs are all kinematic and that gives none: the
/// arm's Lambda, the only dynamic gain such a run uses, at the paper's 2 (the other entries
/// are there to pass the checks; no kinematic run reads them).
const KINEMATIC_ONLY_DYNAMIC: &str =
    "\n[dynamic]\nlambda = 2.0\nk0_wheels = 1.0\nk0_arm = 1.0\ngamma = 1.0\nguess_factor = 0.6\n";

/// The scenario's text, with [`KINEMATIC_ONLY_DYNAMIC`] added when it has no `[dynamic]` table
/// and every run is kinematic (any other error is left to the parser).
fn with_dynamic(text: &str) -> std::borrow::Cow<'_, str> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return text.into();
    };
    if table.contains_key("dynamic") {
        return text.into();
    }
    let algorithm = |v: &toml::Value| {
        v.get("algorithm")
            .and_then(|a| a.as_str())
            .map(String::from)
    };
    let names: Option<Vec<String>> = match (table.get("runs"), table.get("algorithms")) {
        (Some(toml::Value::Array(runs)), _) => runs.iter().map(algorithm).collect(),
        (None, Some(toml::Value::Array(a))) => {
            a.iter().map(|v| v.as_str().map(String::from)).collect()
        }
        _ => None,
    };
    match names {
        Some(n) if !n.is_empty() && n.iter().all(|a| a == "kinematic") => {
            format!("{text}{KINEMATIC_ONLY_DYNAMIC}").into()
        }
        // The parser says it is missing (named by `missing_table`).
        _ => text.into(),
    }
}

/// The parser's error `message` about a required top-level entry the text lacks, said with the
/// entry's name and purpose (the parser points at line 1 for it, which is often a comment);
/// `None` for any other error.
fn missing_table(text: &str, message: &str) -> Option<String> {
    let table = text.parse::<toml::Table>().ok()?;
    [
        ("robot", "the robot description's path (robot = \"...\")"),
        (
            "arm",
            "the table [arm]: the arm's desired motion (kind = constant, sine or table)",
        ),
        (
            "initial",
            "the table [initial]: the initial root pose and arm posture",
        ),
        (
            "simulation",
            "the table [simulation]: t_end, the integrator and the log interval",
        ),
        (
            "dynamic",
            "the table [dynamic]: the dynamic controllers' gains (lambda, k0_wheels, k0_arm, gamma or gains = \"model\", guess_factor); only a scenario whose runs are all kinematic may leave it out",
        ),
    ]
    .into_iter()
    .find(|(key, _)| {
        !table.contains_key(*key) && message.trim() == format!("missing field `{key}`")
    })
    .map(|(_, what)| format!("missing {what}"))
}

/// [`from_toml`] for text that nobody wrote by hand (the Python package's dictionaries): a
/// syntax or type error gives the parser's message without its position in the text.
pub fn from_generated_toml(text: &str, origin: &str, dir: &Path) -> crate::Result<Prepared> {
    let text = with_dynamic(text);
    let dynamic_given = matches!(text, std::borrow::Cow::Borrowed(_));
    let s: Scenario = toml::from_str(&text).map_err(|e| {
        format!(
            "{origin}: {}",
            missing_table(&text, e.message()).unwrap_or(one_line(e.message()))
        )
    })?;
    let mut prep = prepare(s, origin, dir, "scenario")?;
    prep.dynamic_given = dynamic_given;
    Ok(prep)
}

/// The runs of a scenario: its `[[runs]]` tables, its `algorithms`, or the paper's three.
fn runs_of(s: &Scenario) -> Result<Vec<RunSpec>, String> {
    Ok(match (&s.algorithms, &s.runs) {
        (Some(_), Some(_)) => {
            return Err("give either `algorithms` or `[[runs]]` tables, not both".into())
        }
        (None, Some(tables)) => tables
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let algorithm = Algorithm::from_name(&r.algorithm)
                    .map_err(|e| format!("runs[{i}].algorithm: {e}"))?;
                Ok(RunSpec {
                    name: r.name.clone(),
                    algorithm,
                    k0_wheels: r.k0_wheels,
                    k0_arm: r.k0_arm,
                    t_end: r.t_end,
                    log_interval: r.log_interval,
                })
            })
            .collect::<Result<Vec<_>, String>>()?,
        (Some(names), None) => names
            .iter()
            .map(|a| {
                Algorithm::from_name(a)
                    .map(RunSpec::of)
                    .map_err(|e| format!("algorithms: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?,
        (None, None) => RunSpec::paper_three(),
    })
    .and_then(|runs: Vec<RunSpec>| {
        for (i, r) in runs.iter().enumerate() {
            if runs[..i].iter().any(|o| o.name == r.name) {
                return Err(format!(
                    "two runs are named '{}': their logs would overwrite each other",
                    r.name
                ));
            }
        }
        Ok(runs)
    })
}

/// Turns a parsed scenario into runnable settings; errors begin with `origin` and name the key.
fn prepare(s: Scenario, origin: &str, dir: &Path, stem: &str) -> Result<Prepared, String> {
    let here = |m: String| format!("{origin}: {m}");
    validate(&s).map_err(here)?;
    let runs = runs_of(&s).map_err(here)?;
    let params = match s.dynamic.params.as_str() {
        "standard" => ParamSet::Standard,
        "base" => ParamSet::Base,
        other => {
            return Err(here(format!(
                "dynamic.params: unknown parameter set '{other}' (standard, base)"
            )))
        }
    };
    let sim = &s.simulation;
    let integrator = match sim.integrator.as_str() {
        "dormand_prince" => Integrator::DormandPrince {
            rtol: sim.rtol.unwrap_or(1e-7),
            atol: sim.atol.unwrap_or(1e-10),
            max_step: sim.max_step.unwrap_or(0.05),
        },
        "rk4" => Integrator::Rk4 {
            dt: sim
                .dt
                .ok_or_else(|| here("simulation.dt: the rk4 integrator needs a step".into()))?,
        },
        other => {
            return Err(here(format!(
                "simulation.integrator: unknown integrator '{other}' (dormand_prince, rk4)"
            )))
        }
    };
    let control_rate = match sim.timing.as_deref().unwrap_or("sampled") {
        "sampled" => Some(sim.control_rate.unwrap_or(DEFAULT_CONTROL_RATE)),
        "continuous" if sim.control_rate.is_some() => {
            return Err(here(
                "simulation.control_rate: a continuous run has no control rate (remove it or set timing = \"sampled\")".into(),
            ))
        }
        "continuous" => None,
        other => {
            return Err(here(format!(
                "simulation.timing: unknown timing '{other}' (sampled, continuous)"
            )))
        }
    };
    let k = &s.kinematic;
    let study = CircleStudy {
        root_pose0: s.initial.root_pose.clone(),
        arm0: s.initial.arm.clone(),
        llt: LltGains {
            k0: k.k0,
            k1: k.k1,
            eps: k.eps,
            gamma: k.gamma,
            t0: k.t0,
            delta: k.delta,
        },
        lambda: s.dynamic.lambda,
        // A fixed base has no wheel entries; on a mobile one the controllers refuse K(0) = 0.
        k0_wheels: s.dynamic.k0_wheels.unwrap_or(0.0),
        k0_arm: s.dynamic.k0_arm.unwrap_or(0.0),
        k0: s.dynamic.k0.clone(),
        eta0: s.initial.eta.clone(),
        gamma: s.dynamic.gamma.unwrap_or(1.0),
        gamma_entries: None,
        natural_gamma: s.dynamic.natural_gamma.unwrap_or(1.0),
        params,
        guess_factor: s.dynamic.guess_factor,
        a_true: None,
        a_hat0: None,
        sim: SimOptions {
            t_end: sim.t_end,
            integrator,
            control_rate,
            log_interval: sim.log_interval,
        },
        robust: mm_runtime::control::Robust {
            gain_bound: s.dynamic.k_max.clone(),
            ..Default::default()
        },
        // As written; absent, resolved on the model by `Prepared::study_for`.
        limits: sim.limits.unwrap_or(false),
        noise: None,
        disturbance: Vec::new(),
        runs,
    };
    study
        .llt
        .validate()
        .map_err(|e| here(format!("kinematic: {e}")))?;
    let trajectory = match s.trajectory {
        None => AnyTrajectory::Standing,
        Some(TrajectorySpec::Circle { radius, rate }) => {
            AnyTrajectory::Circle(Circle { radius, rate })
        }
        Some(TrajectorySpec::Line {
            start,
            heading,
            speed,
        }) => AnyTrajectory::Line(Line {
            start,
            heading,
            speed,
        }),
        Some(TrajectorySpec::FigureEight { size, rate }) => {
            AnyTrajectory::FigureEight(FigureEight { size, rate })
        }
        Some(TrajectorySpec::Waypoints { times, points }) => AnyTrajectory::Waypoints(
            Waypoints::new(&times, &points).map_err(|e| here(format!("trajectory: {e}")))?,
        ),
    };
    let arm = match s.arm {
        ArmSpec::Constant { position } => AnyArm::Constant(ConstantArm(position)),
        ArmSpec::Sine {
            centre,
            amplitude,
            rate,
        } => {
            if amplitude.len() != centre.len() || rate.len() != centre.len() {
                return Err(here(
                    "arm: centre, amplitude and rate need one entry per joint".into(),
                ));
            }
            AnyArm::Sine(SineArm {
                centre,
                amplitude,
                rate,
            })
        }
        ArmSpec::Table { file, position } => {
            let robot = dir.join(&s.robot);
            let mech = mm_codegen::load_mechanism(&robot).map_err(|e| e.to_string())?;
            let names = mech.arm_names();
            AnyArm::Table(read_table(&dir.join(&file), &names, position).map_err(here)?)
        }
    };
    let d = &s.dynamic;
    let gain_rule = (d.gains.as_deref() == Some("model")).then(|| {
        let default = mm_runtime::gains::GainRule::default();
        GainRuleUse {
            rule: mm_runtime::gains::GainRule {
                bandwidth: d.bandwidth.unwrap_or(default.bandwidth),
                adaptation_rate: d.adaptation_rate.unwrap_or(default.adaptation_rate),
                horizon: default.horizon,
            },
            k0: d.k0.is_none(),
            gamma: d.gamma.is_none(),
            k_max: d.k_max.is_none(),
        }
    });
    Ok(Prepared {
        robot: dir.join(&s.robot),
        output: s
            .output
            .map(|o| dir.join(o))
            .unwrap_or_else(|| PathBuf::from("target").join(stem)),
        study,
        trajectory,
        arm,
        sweep: s.sweep,
        measured: s.measured,
        gain_rule,
        projection: d.projection,
        limits: sim.limits,
        dynamic_given: true,
    })
}
