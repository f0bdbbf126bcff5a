//! The `[sweep]` table of a scenario ([`SweepSpec`]): what a sweep draws, read with the rest of
//! the scenario (which is why it lives apart from the sweep's planning and running).

use mm_runtime::controller::Algorithm;
use serde::{Deserialize, Serialize};

/// The `[sweep]` table of a scenario.
#[derive(Deserialize, Serialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSpec {
    /// Default run count.
    pub runs: usize,
    /// Default base seed.
    pub seed: u64,
    /// Success threshold on the final error norms.
    pub tolerance: f64,
    /// The controller.
    pub algorithm: String,
    /// Range of the initial-estimate factor.
    pub guess_factor: [f64; 2],
    /// Half-width of the uniform root x, y offset (m).
    pub position_offset: f64,
    /// Half-width of the uniform root heading offset (rad).
    pub heading_offset: f64,
    /// Half-width of the uniform offset of each arm joint.
    pub arm_offset: f64,
    /// Noise levels (q_std, z_std); one drawn uniformly per run.
    pub noise: Vec<[f64; 2]>,
}

impl Default for SweepSpec {
    fn default() -> Self {
        SweepSpec {
            runs: 100,
            seed: 1,
            tolerance: 1e-2,
            algorithm: "adaptive".into(),
            guess_factor: [0.3, 1.5],
            position_offset: 0.5,
            heading_offset: 0.3,
            arm_offset: 0.3,
            noise: vec![[0.0, 0.0], [1e-4, 1e-3], [1e-3, 1e-2]],
        }
    }
}

impl SweepSpec {
    pub(crate) fn validate(&self) -> Result<(), String> {
        let [lo, hi] = self.guess_factor;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!(
                "sweep.guess_factor: need lo <= hi, got [{lo}, {hi}]"
            ));
        }
        for (name, v) in [
            ("position_offset", self.position_offset),
            ("heading_offset", self.heading_offset),
            ("arm_offset", self.arm_offset),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("sweep.{name}: need a finite value >= 0, got {v}"));
            }
        }
        if self
            .noise
            .iter()
            .flatten()
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err("sweep.noise: standard deviations must be finite and >= 0".into());
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!(
                "sweep.tolerance: need a positive value, got {}",
                self.tolerance
            ));
        }
        algorithm(&self.algorithm).map(|_| ())
    }
}

pub(crate) fn algorithm(name: &str) -> Result<Algorithm, String> {
    Algorithm::from_name(name).map_err(|e| format!("sweep.algorithm: {e}"))
}
