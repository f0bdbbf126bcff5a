//! The generator's own sampling: a small deterministic random generator and random model
//! inputs (the Property 2 check, the strategy's timing, the tests).

use crate::inputs::Layout;
use crate::mechanism::Mechanism;

/// A small deterministic generator (SplitMix64) for the generator's own sampling.
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator with a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix(seed)
    }

    /// A uniform number in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform number in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Random inputs `[q, z, zd, zd_dot, e_z]`: joints inside their limits, velocities in [-1, 1].
pub fn random_inputs(mech: &Mechanism, layout: Layout, rng: &mut SplitMix) -> Vec<f64> {
    let mut v = Vec::with_capacity(layout.len());
    // x and y, then theta (the platform body) and the joints; a fixed base has no pose.
    let fixed = mech.pose_len() == 0;
    if !fixed {
        v.push(rng.uniform(-2.0, 2.0));
        v.push(rng.uniform(-2.0, 2.0));
    }
    for b in &mech.bodies[usize::from(fixed)..] {
        let (lo, hi) = match b.joint.as_ref().and_then(|j| j.limits) {
            Some([lo, hi]) if lo.is_finite() && hi.is_finite() && hi > lo => (lo, hi),
            _ => (-std::f64::consts::PI, std::f64::consts::PI),
        };
        v.push(rng.uniform(lo, hi));
    }
    while v.len() < layout.len() {
        v.push(rng.uniform(-1.0, 1.0));
    }
    v
}
