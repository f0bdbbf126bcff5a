//! The natural adaptation law on the bodies' pseudo-inertias (`adaptive_natural`): every body's
//! estimate positive definite at every sample of the noise study and of TIAGo's circle sampled
//! at 250 Hz with one scalar gain, TIAGo converging, and the law's Lyapunov function
//! `1/2 e_z' Q* e_z + gamma sum_b d(J_b || J_hat_b)` never increasing under continuous timing.

use crate::support::{root, Rtr20, Tiago};
use mm_runtime::controller::natural::min_eigenvalue;
use mm_runtime::controller::{Algorithm, Limits, Measurement};
use mm_runtime::integrate::Integrator;
use mm_runtime::noise::{min_pseudo_inertia, noise_variants, noisy_study, run_noise_study};
use mm_runtime::sim::{PlantStepper, SimOptions};
use mm_runtime::study::{run_algorithm, run_setup, CircleStudy, RunSpec};
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ParamSet, RobotModel};

/// The number of bodies (ten standard parameters each, before the actuator terms).
fn bodies<M: RobotModel>(model: &M) -> usize {
    (model.dims().p - model.actuator_params().len()) / 10
}

#[test]
fn every_body_estimate_stays_physical_at_every_sample_of_the_noise_study() {
    let mut study = noisy_study(60.0, 1000.0);
    // Every control sample in the log.
    study.sim.log_interval = 1e-3;
    let variants: Vec<_> = noise_variants(&Rtr20)
        .into_iter()
        .filter(|v| v.name == "natural law" || v.name == "pure law")
        .collect();
    assert_eq!(variants.len(), 2);
    let results =
        run_noise_study(&Rtr20, &Circle::default(), &paper_arm(), &study, &variants).unwrap();
    for (r, log) in &results {
        eprintln!(
            "{}: smallest pseudo-inertia eigenvalue {:.3e} over {} samples and {} bodies; \
             platform rms {:.2e}, arm rms {:.2e}",
            r.name,
            r.min_pseudo_inertia,
            log.samples.len(),
            bodies(&Rtr20),
            r.platform_rms_last_tenth,
            r.arm_rms_last_tenth
        );
        assert_eq!(log.samples.len(), 60_001);
        assert_eq!(
            r.min_pseudo_inertia,
            min_pseudo_inertia(&Rtr20, ParamSet::Standard, log)
        );
    }
    let (natural, pure) = (&results[0].0, &results[1].0);
    assert_eq!((&*natural.name, &*pure.name), ("natural law", "pure law"));
    assert!(natural.min_pseudo_inertia > 0.0, "{natural:?}");
    // Theorem 1's law under the same noise takes some body's estimate out of the physical set.
    assert!(pure.min_pseudo_inertia < 0.0, "{pure:?}");
    // The natural law still tracks: the platform as well as the pure law within a factor of
    // 2, the arm (whose light bodies' estimates move slowly under the natural metric) within
    // 3e-2 rad rms.
    assert!(
        natural.platform_rms_last_tenth < 2.0 * pure.platform_rms_last_tenth,
        "natural {natural:?}, pure {pure:?}"
    );
    assert!(natural.arm_rms_last_tenth < 3e-2, "{natural:?}");
}

/// TIAGo's circle scenario sampled at 250 Hz (the harder of the control-loop page's two rates; its block
/// `sampled` has both) with the standard parameters and the natural law's one scalar gain: every
/// body's estimate positive definite at every sample, and the run converges (largest errors
/// over the last 10 % below 1e-3 m or rad for the platform and 1e-2 for the arm).
#[test]
fn tiago_converges_with_one_scalar_gain_and_physical_estimates_at_every_sample() {
    let model = &Tiago;
    let mut prep = mm_tool::scenario::load(&root().join("scenarios/tiago_circle.toml")).unwrap();
    // The gain rule sizes K(0) and its bound for the control rate.
    prep.study.sim.control_rate = Some(250.0);
    let mut study: CircleStudy = prep.study_for(model).unwrap();
    study.params = ParamSet::Standard;
    study.gamma_entries = None;
    study.gamma = 1.0;
    study.natural_gamma = 1.0;
    study.robust.projection = None;
    study.sim = SimOptions {
        t_end: 60.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: Some(250.0),
        log_interval: 0.01,
    };
    let setup = run_setup(model, &study, &RunSpec::of(Algorithm::AdaptiveNatural)).unwrap();
    let (traj, arm) = (&prep.trajectory, &prep.arm);
    let mut ctl = setup
        .controller(
            &study,
            traj,
            arm,
            Algorithm::AdaptiveNatural,
            Limits::none(),
        )
        .unwrap();
    assert_eq!(ctl.name(), "adaptive_natural");
    let mut plant = PlantStepper::new(&setup.plant, &setup.q0, &setup.z0).unwrap();
    let (h, t_end) = (4e-3, study.sim.t_end);
    let nb = bodies(model);
    let (mut lowest, mut tail) = (f64::INFINITY, (0.0f64, 0.0f64));
    for k in 0..=(t_end / h).round() as usize {
        let t = k as f64 * h;
        let (q, z) = (plant.q().to_vec(), plant.z().to_vec());
        let u = ctl
            .update(t, &Measurement { q: &q, z: &z })
            .unwrap()
            .values()
            .to_vec();
        let r = ctl.report();
        for b in 0..nb {
            lowest = lowest.min(min_eigenvalue(&r.a_hat[10 * b..10 * b + 10]));
        }
        if t >= 0.9 * t_end {
            let pe = r.platform_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
            let ae = r.arm_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
            tail = (tail.0.max(pe), tail.1.max(ae));
        }
        plant.step(&u, h, 1e-3).unwrap();
    }
    eprintln!(
        "TIAGo, natural law, gamma = 1, 250 Hz: smallest pseudo-inertia eigenvalue {lowest:.3e} \
         over {nb} bodies and every sample; largest errors over the last 10 %: platform \
         {:.3e}, arm {:.3e}",
        tail.0, tail.1
    );
    assert!(lowest > 0.0);
    assert!(tail.0 < 1e-3 && tail.1 < 1e-2, "{tail:?}");
}

/// Under continuous timing (Dormand-Prince co-integration) the natural law's V, as the log
/// computes it, does not increase from one logged sample to the next beyond the integrator's
/// tolerance (1e-6 V(0), as for Theorem 1's V), and the tracking converges.
#[test]
fn the_natural_law_lyapunov_function_never_increases() {
    let mut study = CircleStudy::paper();
    study.params = ParamSet::Standard;
    study.sim.t_end = 20.0;
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::AdaptiveNatural,
    )
    .unwrap();
    let s = &log.samples;
    let (first, last) = (&s[0], s.last().unwrap());
    let worst = s
        .windows(2)
        .map(|w| w[1].v - w[0].v)
        .fold(f64::MIN, f64::max);
    eprintln!(
        "natural law: V(0) = {:.4e}, V(T) = {:.4e}, largest increase {worst:.3e}",
        first.v, last.v
    );
    assert!(first.v.is_finite() && first.v > 0.0);
    assert!(
        worst <= 1e-6 * first.v,
        "V increased by {worst} (V(0) = {})",
        first.v
    );
    assert!(last.v < first.v);
    let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(n(&last.e_z) < 1e-2 * n(&first.e_z), "e_z {:?}", last.e_z);
    assert!(min_pseudo_inertia(&Rtr20, ParamSet::Standard, &log) > 0.0);
}
