//! Theorem 1's certificates on every adaptive run, as `summary.json` reports them
//! (`mm_runtime::report::Certificate`): the bound (19), continuous and sampled, on rtr_2_0 and
//! TIAGo; and with friction terms, dV/dt = -e_z' K e_z - e_z' (F*(z) - F*(z_d)) <= 0.

use crate::support::{Rtr20, RtrFriction, Tiago};
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::report::summarize;
use mm_runtime::sim::RunLog;
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ParamSet, RobotModel};

/// The certificate of a run, with its checks: the gains grew by the integral of |e_z|^2
/// (`equal`: to 1e-9 relative; else at most that, where a bound on K holds them), and the
/// integral is within `factor` times V(0) / lambda_min(K(0)).
fn check_certificate(log: &RunLog, equal: bool, factor: f64) -> f64 {
    let c = summarize(log, 1e-6).certificate.expect("an adaptive run");
    eprintln!(
        "{}: gain growth {:.6e}, integral of |e_z|^2 {:.6e}, V(0) / lambda_min(K(0)) {:.6e}",
        log.name, c.gain_growth, c.e_z_integral, c.bound
    );
    let rel = (c.gain_growth - c.e_z_integral).abs() / c.e_z_integral;
    if equal {
        assert!(
            rel < 1e-9,
            "gain growth {:e} vs {:e}",
            c.gain_growth,
            c.e_z_integral
        );
    } else {
        assert!(c.gain_growth <= c.e_z_integral * (1.0 + 1e-9), "{c:?}");
    }
    let ratio = c.ratio.expect("V(0) > 0");
    assert!(ratio <= factor, "the integral is {ratio} times the bound");
    ratio
}

/// Continuous timing (the paper's study, 20 s): the gains' ODE and the integral's are one
/// integration, equal to round-off, and the integral stays below V(0) / lambda_min(K(0)).
#[test]
fn bound_19_holds_on_the_continuous_study() {
    let mut study = CircleStudy::paper();
    study.sim.t_end = 20.0;
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let ratio = check_certificate(&log, true, 1.0);
    assert!(ratio > 0.0);
}

/// Sampled at 1 kHz with the normalized step: `K += h e_z^2` adds up the integral exactly, and
/// the integral stays below twice V(0) / lambda_min(K(0)) (the discrete V's
/// `-(1 - b/2) h e'K e` per period gives 1.82 times, b = 0.9, up to O(h): docs/controller.md),
/// on rtr_2_0 and on TIAGo (whose rule bounds K: the growth may fall short of the integral there).
#[test]
fn bound_19_holds_sampled_on_rtr_2_0_and_tiago() {
    let mut study = CircleStudy::paper();
    study.sim.t_end = 20.0;
    study.sim.control_rate = Some(1000.0);
    study.sim.integrator = Integrator::Rk4 { dt: 1e-3 };
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    check_certificate(&log, true, 2.0);
    let root = crate::support::root();
    let prep = mm_tool::scenario::load(&root.join("scenarios/tiago_circle.toml")).unwrap();
    let mut study = prep.study_for(&Tiago).unwrap();
    study.sim.t_end = 20.0;
    let log = run_algorithm(
        &Tiago,
        &prep.trajectory,
        &prep.arm,
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    check_certificate(&log, false, 2.0);
}

/// With friction and armature terms (rtr_2_0_friction, continuous timing, the estimates of them
/// started at 0): between logged samples, the change of V equals the integral of
/// `-e_z' K e_z - e_z' (F*(z) - F*(z_d))` (trapezoidal rule over the 0.5 ms log interval, to
/// 1e-3 of V's change plus 1e-9 of V), and that rate is never positive: the friction's part is
/// dissipative because each joint's friction is non-decreasing in its rate.
#[test]
fn with_friction_dv_dt_is_minus_e_k_e_minus_the_friction_difference() {
    let d = RtrFriction.dims();
    let a_true = RtrFriction.param_values(ParamSet::Standard).to_vec();
    let mut study = CircleStudy::paper();
    study.sim.t_end = 10.0;
    study.sim.log_interval = 0.0005;
    study.sim.integrator = Integrator::DormandPrince {
        rtol: 1e-10,
        atol: 1e-12,
        max_step: 0.0005,
    };
    let log = run_algorithm(
        &RtrFriction,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let rate = |s: &mm_runtime::control::Sample| {
        let zd: Vec<f64> = s.z.iter().zip(&s.e_z).map(|(z, e)| z - e).collect();
        let (mut fz, mut fzd) = (vec![0.0; d.nz], vec![0.0; d.nz]);
        RtrFriction.f_star(&s.q, &s.z, &a_true, &mut fz);
        RtrFriction.f_star(&s.q, &zd, &a_true, &mut fzd);
        let kee: f64 = (0..d.nz).map(|i| s.k[i] * s.e_z[i] * s.e_z[i]).sum();
        let fric: f64 = (0..d.nz).map(|i| s.e_z[i] * (fz[i] - fzd[i])).sum();
        assert!(
            fric >= -1e-12,
            "t = {}: e_z' (F*(z) - F*(z_d)) = {fric}",
            s.t
        );
        -kee - fric
    };
    let mut worst = 0.0f64;
    for w in log.samples.windows(2) {
        let (r0, r1) = (rate(&w[0]), rate(&w[1]));
        assert!(r0 <= 0.0 && r1 <= 0.0);
        let predicted = 0.5 * (r0 + r1) * (w[1].t - w[0].t);
        let dv = w[1].v - w[0].v;
        let err = (dv - predicted).abs();
        worst = worst.max(err / (dv.abs() + 1e-9 * w[0].v));
        assert!(
            err <= 1e-3 * dv.abs() + 1e-9 * w[0].v,
            "t = {}: V changed by {dv:e}, the rate's integral is {predicted:e}",
            w[0].t
        );
    }
    eprintln!("largest relative mismatch of dV and its predicted integral: {worst:.2e}");
}
