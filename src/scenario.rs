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
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::sim::SimOptions;
use mm_runtime::study::{CircleStudy, RunSpec};
use mm_runtime::trajectory::{Circle, ConstantArm, FigureEight, Line, SineArm, Waypoints};
use mm_runtime::ParamSet;
use std::path::{Path, PathBuf};

mod format;
mod prepared;
mod table;
mod validate;

pub use format::*;
pub use prepared::*;
use table::read_table;
pub use table::*;
use validate::validate;

/// The control rate of a sampled-data scenario that names none, Hz.
pub const DEFAULT_CONTROL_RATE: f64 = 1000.0;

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
    Ok(prepare(s, origin, dir, stem, dynamic_given)?)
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
    Ok(prepare(s, origin, dir, "scenario", dynamic_given)?)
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
/// `dynamic_given`: whether the scenario's text gave its `[dynamic]` table.
fn prepare(
    s: Scenario,
    origin: &str,
    dir: &Path,
    stem: &str,
    dynamic_given: bool,
) -> Result<Prepared, String> {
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
    let study = CircleStudy {
        root_pose0: s.initial.root_pose.clone(),
        arm0: s.initial.arm.clone(),
        llt: s.kinematic,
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
        dynamic_given,
    })
}
