//! The arm's part of an initial scenario: each joint's desired position, initial offset and
//! (on a fixed base) sine, within its limits and its gravity load.

use super::*;
use mm_runtime::{PlatformKind, RobotModel};

/// The arm's part of the scenario: names, desired posture, initial posture and, on a fixed base,
/// the sine's amplitudes and rates.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmPlan {
    /// The arm joints' names (q order).
    pub names: Vec<String>,
    /// The desired posture (the sine's centre on a fixed base).
    pub posture: Vec<f64>,
    /// The initial posture.
    pub initial: Vec<f64>,
    /// The sine's amplitudes and rates (a fixed base), else none.
    pub sine: Option<(Vec<f64>, Vec<f64>)>,
}

/// One arm joint's limits: position range and velocity limit (infinite where none), and the
/// offset scale of its unit (0.1 rad, 0.02 m).
pub(super) struct JointBox {
    lo: f64,
    hi: f64,
    vmax: f64,
    step: f64,
}

/// The arm's plan on `model`: see the module's documentation.
pub fn arm_plan<M: RobotModel>(model: &M) -> ArmPlan {
    let d = model.dims();
    let lay = d.layout;
    let fixed = model.platform().kind == PlatformKind::Fixed;
    let (pos, vel, units) = (
        model.position_limits(),
        model.velocity_limits(),
        model.q_units(),
    );
    let mut plan = ArmPlan {
        names: model.q_names()[lay.arm_q()]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        posture: Vec::new(),
        initial: Vec::new(),
        sine: None,
    };
    let (mut amplitude, mut rate) = (Vec::new(), Vec::new());
    let mut boxes = Vec::new();
    for (j, qi) in lay.arm_q().enumerate() {
        let [lo, hi] = pos
            .get(qi)
            .copied()
            .unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        let b = JointBox {
            lo,
            hi,
            vmax: vel.get(lay.wheels + j).copied().unwrap_or(f64::INFINITY),
            step: if units.get(qi) == Some(&"m") {
                0.02
            } else {
                0.1
            },
        };
        let (c, a, w) = joint_plan(&b, j, fixed);
        plan.posture.push(c);
        amplitude.push(a);
        rate.push(w);
        boxes.push(b);
    }
    // The gravity load at the posture (D*, the description's parameters): each loaded joint
    // starts displaced the way gravity pulls it, so that the law lifts it into the posture and
    // its reference rate opposes the sag that a_hat(0) < a leaves.
    let mut q = vec![0.0; d.n];
    q[lay.arm_q()].copy_from_slice(&plan.posture);
    let mut gravity = vec![0.0; d.nz];
    model.d_star(
        &q,
        model.param_values(mm_runtime::ParamSet::Standard),
        &mut gravity,
    );
    let offsets: Vec<f64> = boxes
        .iter()
        .enumerate()
        .map(|(j, b)| joint_offset(b, plan.posture[j], gravity[lay.wheels + j], j))
        .collect();
    let scale = offset_scale(model, &q, &gravity, &offsets);
    plan.initial = plan
        .posture
        .iter()
        .zip(&offsets)
        .map(|(c, o)| round(c + round(scale * o)))
        .collect();
    if fixed {
        plan.sine = Some((amplitude, rate));
    }
    plan
}

/// One joint's posture, and its sine's amplitude and rate (used on a fixed base, where the arm
/// moves).
pub(super) fn joint_plan(b: &JointBox, j: usize, moving: bool) -> (f64, f64, f64) {
    let (lo, hi) = inner(b);
    let w = 0.5 + 0.2 * (j % 3) as f64;
    if lo > hi {
        return (round(0.5 * (b.lo + b.hi)), 0.0, w);
    }
    if !moving {
        return (round(0.0f64.clamp(lo, hi)), 0.0, w);
    }
    // The sine's amplitude fits in the middle of the range, and its centre is 0 moved in by it.
    let a = round_down(
        (3.0 * b.step)
            .min(0.5 * (hi - lo))
            .min(ARM_VELOCITY_FRACTION * b.vmax / w),
    );
    (round(0.0f64.clamp(lo + a, hi - a)), a, w)
}

/// The middle 80 % of a joint's range (the range less 2 offset steps at an open end).
pub(super) fn inner(b: &JointBox) -> (f64, f64) {
    let margin = if b.lo.is_finite() && b.hi.is_finite() {
        0.1 * (b.hi - b.lo)
    } else {
        2.0 * b.step
    };
    (b.lo + margin, b.hi - margin)
}

/// The largest of 1, 1/2, .. 1/64 by which the arm's offsets change no joint's gravity load
/// (D*, from `gravity` at the posture `q`) by more than [`GRAVITY_CHANGE`] of its effort limit:
/// on a long chain the offsets add up along it, and the law starts from a_hat(0) < a.
pub(super) fn offset_scale<M: RobotModel>(
    model: &M,
    q: &[f64],
    gravity: &[f64],
    offsets: &[f64],
) -> f64 {
    let lay = model.dims().layout;
    let efforts = model.effort_limits();
    let mut q0 = q.to_vec();
    let mut g0 = vec![0.0; gravity.len()];
    let a = model.param_values(mm_runtime::ParamSet::Standard);
    let mut scale = 1.0;
    for _ in 0..6 {
        for (j, qi) in lay.arm_q().enumerate() {
            q0[qi] = q[qi] + scale * offsets[j];
        }
        model.d_star(&q0, a, &mut g0);
        let within = (0..lay.arm).all(|j| {
            let limit = efforts.get(lay.arm_u().start + j).copied();
            let change = (g0[lay.wheels + j] - gravity[lay.wheels + j]).abs();
            limit.is_none_or(|l| !l.is_finite() || change <= GRAVITY_CHANGE * l)
        });
        if within {
            break;
        }
        scale *= 0.5;
    }
    scale
}

/// A joint's initial offset from its posture `c`: a step of its unit, at most half the room to
/// the limit on that side and `ARM_VELOCITY_FRACTION` of its velocity limit over lambda; the way
/// gravity pulls it where it carries a load (`gravity`, its entry of D*), else alternating with
/// the joint's index, towards the side with room.
pub(super) fn joint_offset(b: &JointBox, c: f64, gravity: f64, j: usize) -> f64 {
    let (up, down) = (b.hi - c, c - b.lo);
    let preferred = if gravity.abs() > 1e-9 {
        -gravity.signum()
    } else if j.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    };
    let sign = if (preferred > 0.0 && up > 0.0) || down <= 0.0 {
        1.0
    } else {
        -1.0
    };
    let room = if sign > 0.0 { up } else { down };
    sign * round_down(
        b.step
            .min(0.5 * room.max(0.0))
            .min(ARM_VELOCITY_FRACTION * b.vmax / LAMBDA),
    )
}
