//! The scenario file's tables as serde reads them (`deny_unknown_fields` in each).

use mm_runtime::kinematic::LltGains;
use serde::Deserialize;
use std::path::PathBuf;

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
    /// Kinematic gains (Lee-Lee-Teng; a missing key takes the law's default).
    #[serde(default)]
    pub kinematic: LltGains,
    /// Dynamic gains.
    pub dynamic: DynamicSpec,
    /// Run options.
    pub simulation: SimulationSpec,
    /// Monte Carlo settings of `mm sweep` (see [`crate::sweep`]).
    #[serde(default)]
    pub sweep: Option<crate::sweep::spec::SweepSpec>,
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
    /// effort limits ([`gives_effort_limits`](super::gives_effort_limits), applied by
    /// [`Prepared::study_for`](super::Prepared::study_for)).
    pub limits: Option<bool>,
    /// Log interval.
    pub log_interval: f64,
}
