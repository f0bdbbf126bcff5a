//! Numerical faults in the runtime are stopped with an error that names the time, the quantity
//! and its value; nothing non-finite reaches a log. And a long run of the pure law stays
//! bounded and converged with flat memory.

use crate::support::{adaptive, peak_heap_growth, Rtr20};
use mm_runtime::control::DynamicGains;
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::kinematic::{lee_lee_teng, LltGains};
use mm_runtime::real::Dual64;
use mm_runtime::sim::{simulate, Plant, RunLog, SimOptions};
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{desired_platform, paper_arm, Circle, Waypoints};
use mm_runtime::{Dims, ParamSet, PlatformGeometry, RobotModel};

fn opts(t_end: f64) -> SimOptions {
    SimOptions {
        t_end,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: None,
        log_interval: 0.01,
    }
}

fn gains(d: Dims, k0: f64) -> DynamicGains {
    DynamicGains {
        lambda: vec![2.0; d.nz - 2],
        k0: vec![k0; d.nz],
        gamma: vec![1.0; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    }
}

/// Runs the adaptive law (base parameters, a_hat(0) the true values, K(0) = `k0`) on `model`
/// along `platform` and the paper's arm motion, continuous timing, RK4 at 1 ms.
fn run_adaptive<M: RobotModel>(
    model: &M,
    platform: &impl mm_runtime::trajectory::PlatformTrajectory,
    k0: f64,
    t_end: f64,
) -> Result<RunLog, String> {
    let d = model.dims();
    let plant = Plant::nominal(model, ParamSet::Base);
    let g = gains(d, k0);
    let arm = paper_arm();
    let mut cl = adaptive(
        model,
        platform,
        &arm,
        LltGains::default(),
        &g,
        &plant.a_true_set,
    )
    .map_err(|e| e.to_string())?;
    let mut q0 = vec![0.0; d.n];
    q0[1] = -10.0;
    q0[5..].copy_from_slice(&[1.5, 1.0, 1.5]);
    Ok(simulate(
        &mut *cl,
        &plant,
        &q0,
        &vec![0.0; d.nz],
        &opts(t_end),
    )?)
}

#[test]
fn a_trajectory_that_breaks_the_constraint_is_stopped() {
    // The second segment interpolates theta on its own, so the robot would have to slide.
    let w = Waypoints::new(
        &[0.0, 2.0, 5.0],
        &[[0.0, -10.0, 0.0], [1.0, -10.0, 0.0], [3.0, -9.0, 0.5]],
    )
    .unwrap();
    let err = run_adaptive(&Rtr20, &w, 50.0, 5.0).unwrap_err();
    assert!(err.starts_with("t = "), "{err}");
    assert!(
        err.contains("nonholonomic constraint (20)") && err.contains("lateral velocity"),
        "{err}"
    );
}

/// rtr_2_0 with its input matrix scaled by `scale` in the first row (0 makes B* singular).
struct BadInput(f64);

impl RobotModel for BadInput {
    fn name(&self) -> &str {
        "bad_input"
    }
    fn dims(&self) -> Dims {
        Rtr20.dims()
    }
    fn q_names(&self) -> &[&str] {
        Rtr20.q_names()
    }
    fn z_names(&self) -> &[&str] {
        Rtr20.z_names()
    }
    fn u_names(&self) -> &[&str] {
        Rtr20.u_names()
    }
    fn q_units(&self) -> &[&str] {
        Rtr20.q_units()
    }
    fn param_names(&self, s: ParamSet) -> &[&str] {
        Rtr20.param_names(s)
    }
    fn param_values(&self, s: ParamSet) -> &[f64] {
        Rtr20.param_values(s)
    }
    fn base_map(&self) -> &[f64] {
        Rtr20.base_map()
    }
    fn platform(&self) -> PlatformGeometry {
        Rtr20.platform()
    }
    fn gbar(&self, q: &[f64], out: &mut [f64]) {
        Rtr20.gbar(q, out)
    }
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        Rtr20.q_star(q, a, out)
    }
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        Rtr20.c_star(q, z, a, out)
    }
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        Rtr20.d_star(q, a, out)
    }
    fn f_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        Rtr20.f_star(q, z, a, out)
    }
    fn b_star(&self, q: &[f64], out: &mut [f64]) {
        Rtr20.b_star(q, out);
        for v in &mut out[..5] {
            *v *= self.0;
        }
    }
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        Rtr20.c_k(q, z, a, out)
    }
    fn y_k(
        &self,
        s: ParamSet,
        zdd: &[f64],
        zd: &[f64],
        ez: &[f64],
        z: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        Rtr20.y_k(s, zdd, zd, ez, z, q, out)
    }
    fn control_terms(
        &self,
        s: ParamSet,
        q: &[f64],
        z: &[f64],
        zd: &[f64],
        zdd: &[f64],
        ez: &[f64],
        a: &[f64],
        y_a: &mut [f64],
        y_t_e: &mut [f64],
        b_star: &mut [f64],
    ) {
        Rtr20.control_terms(s, q, z, zd, zdd, ez, a, y_a, y_t_e, b_star);
        for v in &mut b_star[..5] {
            *v *= self.0;
        }
    }
    fn plant_terms(&self, q: &[f64], z: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]) {
        // rtr_2_0's B* is the identity: the plant with the scaled B* sees torques B*' u.
        let mut b = [0.0; 25];
        self.b_star(q, &mut b);
        let bu: Vec<f64> = (0..5)
            .map(|r| (0..5).map(|c| b[r * 5 + c] * u[c]).sum())
            .collect();
        Rtr20.plant_terms(q, z, a, &bu, zdot)
    }
}

#[test]
fn singular_and_ill_conditioned_input_matrices_are_stopped() {
    for scale in [0.0, 1e-14] {
        let err = run_adaptive(&BadInput(scale), &Circle::default(), 50.0, 1.0).unwrap_err();
        assert!(
            err.starts_with("t = 0.000000 s: B* is singular or ill-conditioned; pivot ratio = "),
            "{err}"
        );
    }
}

#[test]
fn huge_gains_stop_with_the_time_and_the_state_not_nan_in_a_log() {
    let err = run_adaptive(&Rtr20, &Circle::default(), 1e9, 1.0).unwrap_err();
    assert!(err.starts_with("t = "), "{err}");
    assert!(
        err.contains("diverged") || err.contains("state[") || err.contains("u["),
        "{err}"
    );
}

#[test]
fn the_kinematic_law_is_finite_at_zero_error() {
    // L -> 0: the regularization delta keeps every term (and its AD derivative) finite.
    let c = Circle::default();
    for t in [0.0, 1.0, 2.5] {
        let d = desired_platform(&c, Dual64::new(t, 1.0));
        let pose = [d.x, d.y, d.theta];
        let out = lee_lee_teng(&LltGains::default(), Dual64::new(t, 1.0), pose, &d);
        for v in [out.v_r, out.w_r, out.alpha, out.beta, out.sigma] {
            assert!(v.re.is_finite() && v.eps.is_finite(), "{v:?}");
        }
        assert!((out.v_r.re - 10.0).abs() < 1e-9 && (out.w_r.re - 1.0).abs() < 1e-9);
    }
}

/// 600 s of the circle study with the paper's pure law: K stays bounded (it settles), the errors
/// stay converged, and the heap does not grow with the length of the run beyond its log.
#[test]
fn long_run_stays_bounded_and_converged() {
    let mut study = CircleStudy::paper();
    study.sim.log_interval = 1.0;
    study.sim.t_end = 100.0;
    let (short, heap_short) = peak_heap_growth(|| {
        run_algorithm(
            &Rtr20,
            &Circle::default(),
            &paper_arm(),
            &study,
            Algorithm::Adaptive,
        )
        .unwrap()
    });
    study.sim.t_end = 600.0;
    let (long, heap_long) = peak_heap_growth(|| {
        run_algorithm(
            &Rtr20,
            &Circle::default(),
            &paper_arm(),
            &study,
            Algorithm::Adaptive,
        )
        .unwrap()
    });
    let s = &long.samples;
    let end = s.last().unwrap();
    let mid = s.iter().find(|x| x.t >= 300.0).unwrap();
    for (a, b) in end.k.iter().zip(&mid.k) {
        assert!(
            (a - b) / a < 1e-4,
            "K grew from {b} to {a} over the second half"
        );
    }
    for t in s.iter().filter(|x| x.t >= 200.0) {
        assert!(
            t.platform_error.iter().all(|e| e.abs() < 1e-3),
            "t = {}: {:?}",
            t.t,
            t.platform_error
        );
        assert!(
            t.arm_error.iter().all(|e| e.abs() < 1e-3),
            "t = {}: {:?}",
            t.t,
            t.arm_error
        );
    }
    // Still below the 60 s study's level at the end (no slow drift away).
    assert!(
        end.platform_error.iter().all(|e| e.abs() < 6e-4),
        "{:?}",
        end.platform_error
    );
    assert_eq!(short.samples.len(), 101);
    assert_eq!(long.samples.len(), 601);
    // The peak heap of the 600 s run is the 100 s run's plus its longer log (500 samples of
    // about 1 KiB), not a growth with the number of steps.
    let per_sample = (heap_long - heap_short) / 500;
    eprintln!("peak heap of the run: {heap_short} B over 100 s, {heap_long} B over 600 s");
    assert!(heap_short > 0);
    assert!(
        per_sample < 4096,
        "the peak heap grew by {per_sample} B per extra logged sample ({heap_short} -> {heap_long})"
    );
}
