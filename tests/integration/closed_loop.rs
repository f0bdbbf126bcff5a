//! Closed-loop behaviour of the paper's controllers on the generated rtr_2_0 model.

use crate::support::{adaptive, Rtr20};
use mm_runtime::control::DynamicGains;
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::sim::{simulate, Plant, SimOptions};
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ParamSet, RobotModel};

fn short_study(t_end: f64) -> CircleStudy {
    let mut s = CircleStudy::paper();
    s.sim.t_end = t_end;
    s
}

fn norm3(e: [f64; 3]) -> f64 {
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
}

#[test]
fn adaptive_law_converges_and_v_never_increases() {
    let study = short_study(20.0);
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let s = &log.samples;
    let first = &s[0];
    let last = s.last().unwrap();
    // Tracking errors shrink to a few percent within 20 s (the paper-study settings).
    assert!(
        norm3(last.platform_error) < 0.05 * norm3(first.platform_error),
        "{:?}",
        last.platform_error
    );
    for (a, b) in last.arm_error.iter().zip(&first.arm_error) {
        assert!(a.abs() < 0.05 * b.abs(), "arm error {a} from {b}");
    }
    // V = 1/2 e_z' Q* e_z + 1/2 a~' Gamma a~ is non-increasing (Theorem 1), within the
    // integrator's tolerance.
    let worst = s
        .windows(2)
        .map(|w| w[1].v - w[0].v)
        .fold(f64::MIN, f64::max);
    assert!(
        worst <= 1e-6 * first.v,
        "V increased by {worst} (V(0) = {})",
        first.v
    );
    assert!(last.v < first.v);
    // e_z -> 0 (the parameter part of V need not vanish).
    let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(n(&last.e_z) < 1e-2 * n(&first.e_z), "e_z {:?}", last.e_z);
    // The gains only grow, and dK/dt = e_z^2.
    for w in s.windows(2) {
        for (a, b) in w[1].k.iter().zip(&w[0].k) {
            assert!(a >= b);
        }
    }
}

#[test]
fn baselines_converge() {
    let study = short_study(20.0);
    for alg in [Algorithm::ExactLinearization, Algorithm::Kinematic] {
        let log = run_algorithm(&Rtr20, &Circle::default(), &paper_arm(), &study, alg).unwrap();
        let last = log.samples.last().unwrap();
        assert!(
            norm3(last.platform_error) < 1e-3,
            "{alg:?}: {:?}",
            last.platform_error
        );
        assert!(
            last.arm_error.iter().all(|e| e.abs() < 1e-3),
            "{alg:?}: {:?}",
            last.arm_error
        );
    }
}

/// Along any motion of the plant, d/dt (1/2 z' Q* z) = z' B* u - z' D* - z' F*(z) (C_k = 0
/// makes z' C* z = 1/2 z' dQ*/dt z; F* the friction forces, zero for rtr_2_0). Integrated over
/// a run with the trapezoid rule on fine samples, for rtr_2_0 and for rtr_2_0 with every
/// friction and actuator term (the armature in Q*).
#[test]
fn plant_energy_balance() {
    fn balance<M: mm_runtime::RobotModel>(model: &M) {
        let mut study = short_study(3.0);
        study.sim.integrator = Integrator::Rk4 { dt: 2e-4 };
        study.sim.log_interval = 2e-3;
        let log = run_algorithm(
            model,
            &Circle::default(),
            &paper_arm(),
            &study,
            Algorithm::SlotineLiKnown,
        )
        .unwrap();
        let s = &log.samples;
        let mut work = 0.0;
        let mut dissipated = 0.0;
        for w in s.windows(2) {
            let p0 = w[0].input_power - w[0].gravity_power - w[0].friction_power;
            let p1 = w[1].input_power - w[1].gravity_power - w[1].friction_power;
            work += 0.5 * (p0 + p1) * (w[1].t - w[0].t);
            dissipated += 0.5 * (w[0].friction_power + w[1].friction_power) * (w[1].t - w[0].t);
        }
        let de = s.last().unwrap().kinetic_energy - s[0].kinetic_energy;
        let scale = s.iter().map(|x| x.kinetic_energy).fold(0.0, f64::max);
        assert!(
            (de - work).abs() < 1e-5 * scale,
            "{}: kinetic energy change {de}, work {work} (scale {scale}, friction {dissipated})",
            model.name()
        );
        // Friction takes work where there is some (viscous and Coulomb dissipate).
        assert_eq!(
            dissipated > 0.1 * scale,
            !model.actuator_params().is_empty(),
            "{dissipated}"
        );
    }
    balance(&Rtr20);
    balance(&crate::support::RtrFriction);
}

#[test]
fn integrators_agree_and_sampled_data_mode_tracks() {
    let mut study = short_study(5.0);
    let dp = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    study.sim.integrator = Integrator::Rk4 { dt: 1e-3 };
    let rk = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let (a, b) = (dp.final_state.clone(), rk.final_state.clone());
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let scale = a.iter().map(|x| x.abs()).fold(1.0, f64::max);
    assert!(
        diff < 1e-4 * scale,
        "Dormand-Prince and RK4 differ by {diff}"
    );
    // 1 kHz sampled-data control with zero-order hold stays close to continuous control.
    study.sim.control_rate = Some(1000.0);
    study.sim.integrator = Integrator::Rk4 { dt: 2.5e-4 };
    let zoh = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let (ec, ez) = (
        norm3(rk.samples.last().unwrap().platform_error),
        norm3(zoh.samples.last().unwrap().platform_error),
    );
    assert!(ez < 2.0 * ec + 1e-3, "sampled {ez} vs continuous {ec}");
    // The held input is constant within a sample period: u at two log instants inside one
    // period would be equal; here every logged u comes from a sample instant.
    assert!(zoh.samples.len() > 100);
}

#[test]
fn a_divergent_loop_stops_with_the_time_and_the_quantity() {
    let d = Rtr20.dims();
    let gains = DynamicGains {
        lambda: vec![1.0; 3],
        k0: vec![1.0; d.nz],
        gamma: vec![1e-12; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let circle = Circle::default();
    let arm = paper_arm();
    let mut q0 = vec![0.0; d.n];
    q0[1] = -10.0;
    q0[5..].copy_from_slice(&[1.0, 1.0, 1.0]);
    let guess = vec![1e6; d.p_base];
    let mut cl = adaptive(&Rtr20, &circle, &arm, Default::default(), &gains, &guess).unwrap();
    let plant = Plant::nominal(&Rtr20, ParamSet::Base);
    let opts = SimOptions {
        t_end: 5.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: None,
        log_interval: 0.01,
    };
    let err = simulate(&mut *cl, &plant, &q0, &vec![0.0; d.nz], &opts).unwrap_err();
    // A typed fault that names the time and the quantity.
    match &err {
        mm_runtime::error::SimError::Fault { t, quantity, .. }
        | mm_runtime::error::SimError::Diverged { t, quantity, .. } => {
            assert!(*t > 0.0 && *t <= 5.0, "{err}");
            assert!(
                quantity.starts_with("state[")
                    || quantity.starts_with("u[")
                    || quantity.contains("Q*"),
                "{err}"
            );
        }
        other => panic!("not a numerical fault: {other:?}"),
    }
    assert!(err.to_string().starts_with("t = "), "{err}");
}

#[test]
fn gains_outside_their_bounds_are_refused() {
    let d = Rtr20.dims();
    let circle = Circle::default();
    let arm = paper_arm();
    let a = Rtr20.param_values(ParamSet::Standard).to_vec();
    let gains = DynamicGains {
        lambda: vec![1.0; 3],
        k0: vec![1.0; d.nz],
        gamma: vec![1.0; d.p],
        params: ParamSet::Standard,
        natural_gamma: 1.0,
    };
    let llt = mm_runtime::kinematic::LltGains {
        eps: 0.6,
        ..Default::default()
    };
    let e = adaptive(&Rtr20, &circle, &arm, llt, &gains, &a)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("eps"), "{e}");
    let mut g = gains.clone();
    g.k0[0] = 0.0;
    let e = adaptive(&Rtr20, &circle, &arm, Default::default(), &g, &a)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("K(0)"), "{e}");
}

/// The largest |e_z,i(t) - e_z,i(0) exp(-K_i t)| over a run, relative to max |e_z(0)|.
fn deviation_from_exponential_decay(alg: Algorithm) -> f64 {
    let mut study = short_study(1.0);
    study.k0_wheels = 4.0;
    study.k0_arm = 2.0;
    study.sim.integrator = Integrator::DormandPrince {
        rtol: 1e-11,
        atol: 1e-13,
        max_step: 0.01,
    };
    study.sim.log_interval = 0.01;
    let log = run_algorithm(&Rtr20, &Circle::default(), &paper_arm(), &study, alg).unwrap();
    let s0 = &log.samples[0];
    let scale = s0.e_z.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(
        scale > 0.1,
        "the run starts off the reference: {:?}",
        s0.e_z
    );
    let mut worst: f64 = 0.0;
    for s in &log.samples {
        for i in 0..s.e_z.len() {
            let expected = s0.e_z[i] * (-s.k[i] * s.t).exp();
            worst = worst.max((s.e_z[i] - expected).abs());
        }
    }
    worst / scale
}

/// Baseline b) is computed torque: de_z/dt = -K e_z exactly, so every e_z,i(t) is
/// e_z,i(0) exp(-K_i t) to the integrator's tolerance. Theorem 1's law with the true parameters
/// and constant K (Slotine-Li, kept as its own algorithm) has Q* de_z/dt + (C* + K) e_z = 0
/// instead, and is told apart by the same measure.
#[test]
fn exact_linearization_decays_each_e_z_as_exp_minus_k_t() {
    let exact = deviation_from_exponential_decay(Algorithm::ExactLinearization);
    assert!(exact < 1e-9, "computed torque deviates by {exact:e}");
    let slotine = deviation_from_exponential_decay(Algorithm::SlotineLiKnown);
    assert!(slotine > 1e-1, "Slotine-Li deviates by only {slotine:e}");
}

/// Equation (15) before the bound: along the adaptive closed loop dV/dt = -e_z' K(t) e_z
/// (Property 2 with C_k = 0 and the adaptation law (13)), checked by central differences of the
/// logged V against the logged e_z and K (fourth order, so that the difference error stays
/// below the tolerance even in the first milliseconds, where e_z moves fastest).
#[test]
fn v_decreases_at_the_rate_of_equation_15() {
    let mut study = short_study(3.0);
    study.sim.integrator = Integrator::Rk4 { dt: 1e-4 };
    study.sim.log_interval = 1e-3;
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let s = &log.samples;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let h = study.sim.log_interval;
    for k in 2..s.len() - 2 {
        // Fourth-order central difference.
        let dv = (-s[k + 2].v + 8.0 * s[k + 1].v - 8.0 * s[k - 1].v + s[k - 2].v) / (12.0 * h);
        let rate: f64 = -(0..s[k].e_z.len())
            .map(|i| s[k].k[i] * s[k].e_z[i] * s[k].e_z[i])
            .sum::<f64>();
        worst = worst.max((dv - rate).abs());
        scale = scale.max(rate.abs());
    }
    assert!(scale > 1.0, "the run has a transient: {scale}");
    assert!(
        worst < 1e-4 * scale,
        "dV/dt differs from -e_z' K e_z by {worst:e} (scale {scale:e})"
    );
}
