//! A scenario ready to run: the study, the trajectories, and what is applied on the model
//! (the gain rule, the projection box, the limits' default).

use super::format::MeasuredSpec;
use mm_runtime::study::CircleStudy;
use mm_runtime::trajectory::Segment;
use mm_runtime::trajectory::{
    ArmTrajectory, Circle, ConstantArm, FigureEight, Line, PlatformTrajectory, SineArm, Waypoints,
};
use mm_runtime::Real;
use std::path::PathBuf;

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
    pub sweep: Option<crate::sweep::spec::SweepSpec>,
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
