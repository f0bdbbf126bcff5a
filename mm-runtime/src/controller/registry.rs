//! The controllers by name: the one place that lists them. Adding a controller is its own file
//! in [`crate::controller`] and a variant here (its name, its figure label and how it is built
//! from a [`ControllerSpec`]); the simulator, the study, `mm simulate` and `mm sweep` take every
//! controller through the [`Controller`] trait.

use super::{
    Adaptive, AdaptiveConfig, ComputedTorque, ComputedTorqueConfig, Controller, KinematicLayer,
    KinematicOnly, KinematicOnlyConfig, Limits, SampledStep,
};
use crate::control::{DynamicGains, Robust};
use crate::error::UnknownAlgorithm;
use crate::fault::Fault;
use crate::kinematic::LltGains;
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::RobotModel;

/// A registered controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// The adaptive law of Theorem 1 ([`Adaptive`]); sampled, the normalized gradient step of
    /// the estimate ([`SampledStep::Normalized`]).
    Adaptive,
    /// The same law sampled with forward Euler of the held rates ([`SampledStep::Explicit`]),
    /// for comparison: it diverges once `h y^2 / Gamma > K`. Under continuous timing it is
    /// [`Algorithm::Adaptive`].
    AdaptiveExplicit,
    /// Exact linearization: computed torque with the true parameters ([`ComputedTorque`]).
    ExactLinearization,
    /// Theorem 1's law with the true parameters and constant K, without adaptation
    /// (Slotine-Li with known parameters: [`Adaptive`] with adaptation off).
    SlotineLiKnown,
    /// Lee-Lee-Teng alone, a velocity command ([`KinematicOnly`]).
    Kinematic,
    /// The adaptive law with the natural adaptation law on every body's pseudo-inertia
    /// ([`super::natural`], with the scalar gain [`DynamicGains::natural_gamma`]): every body's
    /// estimate stays physical. Standard parameters only.
    AdaptiveNatural,
}

/// Everything a registered controller may need besides the model and the trajectories.
#[derive(Clone, Copy, Debug)]
pub struct ControllerSpec<'a> {
    /// Which controller.
    pub algorithm: Algorithm,
    /// The kinematic gains.
    pub llt: LltGains,
    /// Lambda, K(0), Gamma and the parameter set.
    pub gains: &'a DynamicGains,
    /// Robust options of the adaptive law.
    pub robust: &'a Robust,
    /// The standard parameters the known-parameter laws use.
    pub a_true: &'a [f64],
    /// The same parameters in the gains' parameter set.
    pub a_true_set: &'a [f64],
    /// a_hat(0) of the adaptive law, in the gains' parameter set.
    pub a_hat0: &'a [f64],
    /// Actuator limits.
    pub limits: Limits<'a>,
}

impl Algorithm {
    /// Every algorithm, in the order of the paper's figures (then the Slotine-Li and the
    /// explicit-step variants).
    pub const ALL: [Algorithm; 6] = [
        Algorithm::Adaptive,
        Algorithm::ExactLinearization,
        Algorithm::Kinematic,
        Algorithm::SlotineLiKnown,
        Algorithm::AdaptiveExplicit,
        Algorithm::AdaptiveNatural,
    ];

    /// The algorithm's name in logs, summaries and scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Adaptive => "adaptive",
            Algorithm::AdaptiveExplicit => "adaptive_explicit",
            Algorithm::AdaptiveNatural => "adaptive_natural",
            Algorithm::ExactLinearization => "exact_linearization",
            Algorithm::SlotineLiKnown => "slotine_li_known",
            Algorithm::Kinematic => "kinematic",
        }
    }

    /// The label of a run of this algorithm in the paper's figures.
    pub fn label(self) -> &'static str {
        match self {
            Algorithm::Adaptive => "a) new adaptive control",
            Algorithm::AdaptiveExplicit => "a) adaptive, explicit sampled step",
            Algorithm::AdaptiveNatural => "a) adaptive, natural law on the pseudo-inertias",
            Algorithm::ExactLinearization => "b) exact linearization",
            Algorithm::Kinematic => "c) Lee, Lee & Teng without the dynamics (e_z = 0)",
            Algorithm::SlotineLiKnown => "Slotine-Li with the true parameters",
        }
    }

    /// The label of a run of this algorithm in the figures of a platform kind: the kinematic
    /// run is the holonomic law on a (3,0) platform and the arm's reference on a fixed base.
    pub fn label_for(self, kind: crate::PlatformKind) -> &'static str {
        match (self, kind) {
            (Algorithm::Kinematic, crate::PlatformKind::Omnidirectional) => {
                "c) holonomic pose tracking without the dynamics (e_z = 0)"
            }
            (Algorithm::Kinematic, crate::PlatformKind::Fixed) => {
                "c) the arm's reference without the dynamics (e_z = 0)"
            }
            _ => self.label(),
        }
    }

    /// The label of a run of this algorithm in the results tables (README, `mm simulate`).
    pub fn table_label(self) -> &'static str {
        match self {
            Algorithm::Adaptive => "a) adaptive (Theorem 1)",
            Algorithm::AdaptiveExplicit => "a) adaptive, explicit step",
            Algorithm::AdaptiveNatural => "a) adaptive, natural law",
            Algorithm::ExactLinearization => "b) exact linearization",
            Algorithm::Kinematic => "c) Lee-Lee-Teng alone",
            Algorithm::SlotineLiKnown => "Slotine-Li, true parameters",
        }
    }

    /// The algorithm of a name (see [`Algorithm::name`]); the error lists the known names.
    pub fn from_name(name: &str) -> Result<Algorithm, UnknownAlgorithm> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Algorithm::ALL.iter().map(|a| a.name()).collect();
                UnknownAlgorithm {
                    name: name.to_string(),
                    known: known.join(", "),
                }
            })
    }

    /// Builds the controller, its workspace allocated here once.
    pub fn build<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
        self,
        model: &'a M,
        platform: &'a T,
        arm: &'a A,
        spec: ControllerSpec<'a>,
    ) -> Result<Box<dyn Controller + 'a>, Fault> {
        let layer = KinematicLayer::new(spec.llt, &model.platform())?;
        let d = model.dims();
        let g = spec.gains;
        Ok(match self {
            Algorithm::Adaptive
            | Algorithm::AdaptiveExplicit
            | Algorithm::AdaptiveNatural
            | Algorithm::SlotineLiKnown => {
                let adapt = self != Algorithm::SlotineLiKnown;
                let cfg = AdaptiveConfig {
                    layer,
                    lambda: &g.lambda,
                    k0: &g.k0,
                    gamma: &g.gamma,
                    a_hat0: if adapt { spec.a_hat0 } else { spec.a_true_set },
                    params: g.params,
                    robust: spec.robust.options(),
                    limits: spec.limits,
                    adapt,
                    step: if self == Algorithm::AdaptiveExplicit {
                        SampledStep::Explicit
                    } else {
                        SampledStep::Normalized
                    },
                    natural: (self == Algorithm::AdaptiveNatural).then_some(g.natural_gamma),
                };
                type C<'a, M, T, A> = Adaptive<'a, M, T, A, Vec<f64>>;
                let ws = vec![0.0; C::<M, T, A>::workspace_len(d, g.params)];
                Box::new(C::new(model, platform, arm, cfg, ws)?)
            }
            Algorithm::ExactLinearization => {
                let cfg = ComputedTorqueConfig {
                    layer,
                    lambda: &g.lambda,
                    k: &g.k0,
                    a: spec.a_true,
                    limits: spec.limits,
                };
                type C<'a, M, T, A> = ComputedTorque<'a, M, T, A, Vec<f64>>;
                let ws = vec![0.0; C::<M, T, A>::workspace_len(d)];
                Box::new(C::new(model, platform, arm, cfg, ws)?)
            }
            Algorithm::Kinematic => {
                let cfg = KinematicOnlyConfig {
                    layer,
                    lambda: &g.lambda,
                    limits: spec.limits,
                };
                type C<'a, M, T, A> = KinematicOnly<'a, M, T, A, Vec<f64>>;
                let ws = vec![0.0; C::<M, T, A>::workspace_len(d)];
                Box::new(C::new(model, platform, arm, cfg, ws)?)
            }
        })
    }
}
