//! Robust adaptation under measurement noise and an unmodelled disturbance: the paper's law
//! keeps raising its gains (dK_i/dt = e_z,i^2 never vanishes under persistent noise), while the
//! dead zone stops that growth and the drift of a_hat, sigma-modification bounds both, and
//! projection holds a_hat in its physical box and K under its bound; tracking stays accurate.

use crate::support::Rtr20;
use mm_runtime::noise::{noise_variants, noisy_study, run_noise_study};
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ParamSet, RobotModel};

#[test]
fn robust_options_bound_what_the_pure_law_lets_grow() {
    let study = noisy_study(20.0, 1000.0);
    let all = noise_variants(&Rtr20);
    let pick: Vec<_> = all
        .into_iter()
        .filter(|v| {
            ["pure law", "sigma-modification", "dead zone", "projection"].contains(&v.name.as_str())
        })
        .collect();
    let results = run_noise_study(&Rtr20, &Circle::default(), &paper_arm(), &study, &pick).unwrap();
    let get = |n: &str| &results.iter().find(|(r, _)| r.name == n).unwrap().0;
    let (pure, sigma, dead, proj) = (
        get("pure law"),
        get("sigma-modification"),
        get("dead zone"),
        get("projection"),
    );
    eprintln!("{:#?}", results.iter().map(|(r, _)| r).collect::<Vec<_>>());
    // The pure law's gains keep growing at a steady rate.
    assert!(pure.k_growth_last_quarter > 1e-3, "{pure:?}");
    // The dead zone stops the growth, sigma-modification slows it.
    assert!(
        dead.k_growth_last_quarter < 0.05 * pure.k_growth_last_quarter,
        "{dead:?}"
    );
    assert!(
        sigma.k_growth_last_quarter < pure.k_growth_last_quarter,
        "{sigma:?}"
    );
    // The dead zone also freezes the estimates while the error is within the noise.
    assert!(
        dead.param_drift_last_half < 0.2 * pure.param_drift_last_half,
        "{dead:?} vs {pure:?}"
    );
    // Projection holds each gain at its bound (0.05 above K(0)) ...
    assert!(proj.k_final_max <= 300.05 + 1e-3, "{proj:?}");
    assert!(
        proj.k_growth_last_quarter < 0.05 * pure.k_growth_last_quarter,
        "{proj:?}"
    );
    // ... and keeps the estimates inside their physical box.
    let (lo, hi) = mm_runtime::control::physical_bounds(
        Rtr20.param_values(ParamSet::Standard),
        &[],
        1e-3,
        1.0,
    );
    let (_, plog) = results
        .iter()
        .find(|(r, _)| r.name == "projection")
        .unwrap();
    // The estimates at the end of the run (the controller's own state) stay within their box
    // up to a small overshoot of one sample period.
    let p = lo.len();
    let raw = &plog.samples.last().unwrap().a_hat;
    let mut at_bound = 0;
    for i in 0..p {
        let tol = 1e-3 * (hi[i] - lo[i]).max(1e-6);
        assert!(
            raw[i] >= lo[i] - tol && raw[i] <= hi[i] + tol,
            "a_hat[{i}] = {} outside [{}, {}]",
            raw[i],
            lo[i],
            hi[i]
        );
        if raw[i] <= lo[i] + tol || raw[i] >= hi[i] - tol {
            at_bound += 1;
        }
    }
    // ... and the projection was active: the pure law leaves the same box.
    let (_, pure_log) = results.iter().find(|(r, _)| r.name == "pure law").unwrap();
    let pure_raw = &pure_log.samples.last().unwrap().a_hat;
    let outside = (0..p)
        .filter(|&i| pure_raw[i] < lo[i] || pure_raw[i] > hi[i])
        .count();
    assert!(
        at_bound > 0 && outside > 0,
        "projection never engaged ({at_bound} at a bound, pure law {outside} outside)"
    );
    // Tracking stays accurate with every option (noise floor).
    for r in [pure, sigma, dead, proj] {
        assert!(r.platform_rms_last_tenth < 0.2, "{r:?}");
        assert!(r.arm_rms_last_tenth < 0.1, "{r:?}");
    }
}
