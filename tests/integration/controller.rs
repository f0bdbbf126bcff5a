//! The controllers as a robot's control loop calls them: no allocation per update, the sampled
//! simulation converging to the continuous one as the period shrinks, torque saturation with
//! anti-windup, limit faults, and a run stopped, snapshotted and resumed in another process.

use crate::support::{adaptive, allocations, mm, rtr_scenario, scratch, Rtr20, Tiago};
use mm_runtime::control::{DynamicGains, Robust};
use mm_runtime::controller::Algorithm;
use mm_runtime::controller::{
    AntiWindup, Controller, ControllerSpec, Limits, Measurement, Snapshot,
};
use mm_runtime::fault::Fault;
use mm_runtime::integrate::Integrator;
use mm_runtime::sim::{simulate, Plant, RunLog, SimOptions};
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle, ConstantArm};
use mm_runtime::{ParamSet, RobotModel};

/// Every registered controller on `model`, K(0) = 5, a_hat(0) = 0.6 a (base parameters; the
/// standard ones for the natural law, which needs them).
fn each_controller<M: RobotModel>(
    model: &M,
    platform: &Circle,
    arm: &ConstantArm<Vec<f64>>,
    gains: &DynamicGains,
    robust: &Robust,
    a: &(Vec<f64>, Vec<f64>, Vec<f64>),
    f: &mut dyn for<'c> FnMut(Algorithm, Box<dyn Controller + 'c>),
) {
    let standard = DynamicGains {
        gamma: vec![gains.gamma[0]; model.dims().p],
        params: ParamSet::Standard,
        ..gains.clone()
    };
    let a_std = &a.0;
    let guess_std: Vec<f64> = a_std.iter().map(|x| 0.6 * x).collect();
    for alg in Algorithm::ALL {
        let natural = alg == Algorithm::AdaptiveNatural;
        let spec = ControllerSpec {
            algorithm: alg,
            llt: Default::default(),
            gains: if natural { &standard } else { gains },
            robust,
            a_true: &a.0,
            a_true_set: if natural { a_std } else { &a.1 },
            a_hat0: if natural { &guess_std } else { &a.2 },
            limits: Limits::of_model(model),
        };
        f(alg, alg.build(model, platform, arm, spec).unwrap());
    }
}

/// 2000 updates at 1 kHz of every controller on `model` at states near the reference, after
/// construction and a first update: no allocation.
fn updates_do_not_allocate<M: RobotModel>(model: &M, radius: f64, arm0: Vec<f64>) {
    let d = model.dims();
    let platform = Circle {
        radius,
        ..Default::default()
    };
    let arm = ConstantArm(arm0.clone());
    let gains = DynamicGains {
        lambda: vec![2.0; d.nz - 2],
        k0: vec![5.0; d.nz],
        gamma: vec![1.0; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let robust = Robust::default();
    let plant = Plant::nominal(model, ParamSet::Base);
    let guess: Vec<f64> = plant.a_true_set.iter().map(|a| 0.6 * a).collect();
    let a = (plant.a_true.clone(), plant.a_true_set.clone(), guess);
    let mut q = vec![0.0; d.n];
    q[1] = -radius - 0.1;
    q[5..].copy_from_slice(&arm0);
    let mut z = vec![0.0; d.nz];
    each_controller(
        model,
        &platform,
        &arm,
        &gains,
        &robust,
        &a,
        &mut |alg, mut ctl| {
            let before = allocations();
            let mut checksum = 0.0;
            for k in 0..2000 {
                let t = k as f64 * 1e-3;
                q[0] = 0.01 * t;
                q[5] = arm0[0] + 0.01 * t.sin();
                z[0] = 0.1 * t;
                let cmd = ctl.update(t, &Measurement { q: &q, z: &z }).unwrap();
                checksum += cmd.values()[0];
            }
            let count = allocations() - before;
            assert!(checksum.is_finite());
            assert_eq!(
                count,
                0,
                "{}: {count} allocations in 2000 updates of {alg:?}",
                model.name()
            );
        },
    );
}

#[test]
fn updates_allocate_nothing_on_rtr_2_0_and_tiago() {
    updates_do_not_allocate(&Rtr20, 10.0, vec![1.5, 1.0, 1.5]);
    updates_do_not_allocate(
        &Tiago,
        2.0,
        vec![0.15, 0.0, 0.0, 0.5, -0.5, -1.0, 1.2, 0.0, 0.5, 0.0],
    );
    // The counter counts: building a controller allocates its workspace.
    let before = allocations();
    let v = std::hint::black_box(Vec::<f64>::with_capacity(16));
    assert!(allocations() > before && v.capacity() >= 16);
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The adaptive law's final plant and adaptive state after `t_end` s of the paper's study.
fn final_state(log: &RunLog) -> Vec<f64> {
    let s = log.samples.last().unwrap();
    let mut v = log.final_state.clone();
    v.extend_from_slice(&s.k);
    v.extend_from_slice(&s.a_hat);
    v
}

/// The sampled-data loop (zero-order hold of torques and adaptation rates) converges to the
/// paper's continuous co-integration as the sample period shrinks: first order in the period,
/// to within the integrators' tolerance.
#[test]
fn sampled_control_converges_to_continuous_as_the_period_shrinks() {
    let mut study = CircleStudy::paper();
    study.sim.t_end = 2.0;
    study.sim.log_interval = 0.1;
    study.sim.integrator = Integrator::DormandPrince {
        rtol: 1e-10,
        atol: 1e-12,
        max_step: 0.01,
    };
    let run = |s: &CircleStudy| {
        run_algorithm(
            &Rtr20,
            &Circle::default(),
            &paper_arm(),
            s,
            Algorithm::Adaptive,
        )
        .unwrap()
    };
    let continuous = final_state(&run(&study));
    let scale = continuous.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut errors = Vec::new();
    for rate in [250.0, 1000.0, 4000.0] {
        let mut s = study.clone();
        s.sim.control_rate = Some(rate);
        s.sim.integrator = Integrator::Rk4 { dt: 0.25 / rate };
        errors.push(max_diff(&final_state(&run(&s)), &continuous) / scale);
    }
    eprintln!("relative difference to continuous at 250 Hz, 1 kHz, 4 kHz: {errors:?}");
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (2.5..6.0).contains(&ratio),
            "4x the rate shrinks the difference by {ratio} (first order: 4): {errors:?}"
        );
    }
    assert!(errors[2] < 1e-3, "{errors:?}");
}

/// The paper's study (sampled at 1 kHz) with the arm's torques limited to a fifth of the way
/// from their steady-state need to their unlimited peak: the clip is active through the
/// transient, adaptation frozen while it is (anti-windup), and the loop still converges with K
/// and a_hat bounded; without anti-windup K winds up further. (The wheels stay unlimited: the
/// paper's 10 m/s circle needs most of its peak wheel torque in steady state.)
#[test]
fn saturated_loop_converges_with_k_and_a_hat_bounded() {
    let d = Rtr20.dims();
    let mut study = CircleStudy::paper();
    study.sim = SimOptions {
        t_end: 60.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: Some(1000.0),
        log_interval: 0.01,
    };
    let free = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .unwrap();
    let peak: Vec<f64> = (0..d.nz)
        .map(|i| {
            free.samples
                .iter()
                .map(|s| s.u[i].abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let steady: Vec<f64> = (0..d.nz)
        .map(|i| {
            free.samples
                .iter()
                .filter(|s| s.t > 30.0)
                .map(|s| s.u[i].abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let effort: Vec<f64> = peak
        .iter()
        .zip(&steady)
        .enumerate()
        .map(|(i, (p, s))| {
            if i < 2 {
                f64::INFINITY
            } else {
                s + 0.2 * (p - s)
            }
        })
        .collect();
    let gains = DynamicGains {
        lambda: vec![study.lambda; d.nz - 2],
        k0: (0..d.nz)
            .map(|i| if i < 2 { study.k0_wheels } else { study.k0_arm })
            .collect(),
        gamma: vec![study.gamma; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let plant = Plant::nominal(&Rtr20, ParamSet::Base);
    let guess: Vec<f64> = plant.a_true_set.iter().map(|a| 0.6 * a).collect();
    let robust = Robust::default();
    let mut q0 = vec![0.0; d.n];
    q0[..3].copy_from_slice(&study.root_pose0);
    q0[5..].copy_from_slice(&study.arm0);
    let mut z0 = vec![0.0; d.nz];
    z0[..2].copy_from_slice(&study.eta0);
    let (circle, arm) = (Circle::default(), paper_arm());
    let run = |anti_windup| {
        let spec = ControllerSpec {
            algorithm: Algorithm::Adaptive,
            llt: study.llt,
            gains: &gains,
            robust: &robust,
            a_true: &plant.a_true,
            a_true_set: &plant.a_true_set,
            a_hat0: &guess,
            limits: Limits {
                effort: &effort,
                anti_windup,
                ..Limits::none()
            },
        };
        let mut ctl = Algorithm::Adaptive
            .build(&Rtr20, &circle, &arm, spec)
            .unwrap();
        simulate(&mut *ctl, &plant, &q0, &z0, &study.sim).unwrap()
    };
    let frozen = run(AntiWindup::Freeze);
    let clipped = frozen
        .samples
        .iter()
        .filter(|s| s.u.iter().zip(&effort).any(|(u, e)| u.abs() >= *e))
        .count();
    assert!(clipped > 10, "the limits never clipped ({clipped} samples)");
    for s in &frozen.samples {
        for (u, e) in s.u.iter().zip(&effort) {
            assert!(u.abs() <= *e, "t = {}: |u| = {} above {e}", s.t, u.abs());
        }
    }
    // Converged: the largest errors over the last 10 % of the run below 3 % of the initial
    // errors (the unlimited run's are printed beside them).
    let tail_max = |l: &RunLog| {
        let tail = l.samples.iter().filter(|s| s.t >= 0.9 * study.sim.t_end);
        tail.fold((0.0f64, 0.0f64), |(p, a), s| {
            (
                s.platform_error.iter().fold(p, |m, e| m.max(e.abs())),
                s.arm_error.iter().fold(a, |m, e| m.max(e.abs())),
            )
        })
    };
    let (pf, af) = tail_max(&free);
    let (ps, as_) = tail_max(&frozen);
    eprintln!("max |error| over the last 10 %: unlimited {pf:.2e}, {af:.2e}; saturated {ps:.2e}, {as_:.2e}");
    let s0 = &frozen.samples[0];
    let p0 = s0.platform_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let a0 = s0.arm_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(ps < 0.03 * p0, "platform {ps} from {p0}");
    assert!(as_ < 0.03 * a0, "arm {as_} from {a0}");
    let last = frozen.samples.last().unwrap();
    // K and a_hat stay bounded: K within a few units of the unlimited run's, a_hat within the
    // initial estimate's distance of the truth.
    let k_free = free.samples.last().unwrap().k.clone();
    for (k, kf) in last.k.iter().zip(&k_free) {
        assert!(*k <= kf + 5.0, "K = {k}, unlimited run {kf}");
    }
    let err0 = max_diff(&guess, &plant.a_true_set);
    for s in &frozen.samples {
        let e = max_diff(&s.a_hat, &plant.a_true_set);
        assert!(
            e <= 3.0 * err0,
            "t = {}: |a_hat - a| = {e} (initial {err0})",
            s.t
        );
    }
    let off = run(AntiWindup::Off);
    let wind = |l: &RunLog| l.samples.last().unwrap().k.iter().sum::<f64>();
    eprintln!(
        "sum K: unlimited {}, saturated with freeze {}, without anti-windup {}",
        wind(&free),
        wind(&frozen),
        wind(&off)
    );
    assert!(
        wind(&frozen) < wind(&off),
        "freezing did not reduce wind-up"
    );
}

#[test]
fn measurements_outside_the_limits_are_faults() {
    let d = Rtr20.dims();
    let plant = Plant::nominal(&Rtr20, ParamSet::Base);
    let gains = DynamicGains {
        lambda: vec![2.0; 3],
        k0: vec![5.0; d.nz],
        gamma: vec![1.0; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let (circle, arm) = (Circle::default(), paper_arm());
    let robust = Robust::default();
    let spec = ControllerSpec {
        algorithm: Algorithm::Adaptive,
        llt: Default::default(),
        gains: &gains,
        robust: &robust,
        a_true: &plant.a_true,
        a_true_set: &plant.a_true_set,
        a_hat0: &plant.a_true_set,
        limits: Limits::of_model(&Rtr20),
    };
    let mut ctl = Algorithm::Adaptive
        .build(&Rtr20, &circle, &arm, spec)
        .unwrap();
    // rtr_2_0's prismatic joint (q[6]) is limited to [0, 1.5] m, its speed to 1 m/s.
    let mut q = vec![0.0, -10.0, 0.0, 0.0, 0.0, 1.5, 1.0, 1.5];
    let mut z = vec![0.0; d.nz];
    assert!(ctl.update(0.0, &Measurement { q: &q, z: &z }).is_ok());
    q[6] = 1.6;
    let e = ctl.update(1e-3, &Measurement { q: &q, z: &z }).unwrap_err();
    assert!(matches!(e, Fault::PositionLimit { index: 6, .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        "t = 0.001000 s: position limit: q[6] = 1.6 is outside [0, 1.5]"
    );
    assert_eq!(
        mm_runtime::sim::fault_text(&Rtr20, &e),
        "t = 0.001000 s: position limit: q[6] (theta2) = 1.6 is outside [0, 1.5]"
    );
    q[6] = 1.0;
    z[3] = -1.25;
    let e = ctl.update(2e-3, &Measurement { q: &q, z: &z }).unwrap_err();
    assert_eq!(
        e.to_string(),
        "t = 0.002000 s: velocity limit: |z[3]| = 1.25 exceeds 1"
    );
    // The simulator's message names the coordinate.
    assert_eq!(
        mm_runtime::sim::fault_text(&Rtr20, &e),
        "t = 0.002000 s: velocity limit: |z[3] (theta2)| = 1.25 exceeds 1"
    );
    z[3] = f64::NAN;
    let e = ctl.update(3e-3, &Measurement { q: &q, z: &z }).unwrap_err();
    assert_eq!(e.to_string(), "t = 0.003000 s: z[3] = NaN");
    // Time must not run backwards.
    z[3] = 0.0;
    let e = ctl.update(1e-3, &Measurement { q: &q, z: &z }).unwrap_err();
    assert!(matches!(e, Fault::Time { .. }), "{e}");
    // The description's limits reach the model: efforts of the arm joints, none for the wheels.
    assert_eq!(
        Rtr20.effort_limits(),
        &[f64::INFINITY, f64::INFINITY, 200.0, 500.0, 100.0]
    );
    assert_eq!(Rtr20.position_limits()[6], [0.0, 1.5]);
    assert_eq!(Rtr20.velocity_limits()[3], 1.0);
}

/// A controller's snapshot restores only into the same robot, controller and parameter set;
/// a changed value or a broken file is refused.
#[test]
fn mismatched_and_corrupt_snapshots_are_refused() {
    let d = Rtr20.dims();
    let gains = DynamicGains {
        lambda: vec![2.0; 3],
        k0: vec![5.0; d.nz],
        gamma: vec![1.0; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let (circle, arm) = (Circle::default(), paper_arm());
    let a = Rtr20.param_values(ParamSet::Base).to_vec();
    let mut ctl = adaptive(&Rtr20, &circle, &arm, Default::default(), &gains, &a).unwrap();
    let q = vec![0.0, -10.1, 0.0, 0.0, 0.0, 1.5, 1.0, 1.5];
    let z = vec![0.0; d.nz];
    for k in 0..10 {
        ctl.update(k as f64 * 1e-3, &Measurement { q: &q, z: &z })
            .unwrap();
    }
    let snap = Snapshot::of(&Rtr20, &*ctl);
    let json = snap.to_json();
    assert_eq!(Snapshot::from_json(&json).unwrap(), snap);
    // Into a fresh controller: the same state.
    let mut fresh = adaptive(&Rtr20, &circle, &arm, Default::default(), &gains, &a).unwrap();
    Snapshot::from_json(&json)
        .unwrap()
        .restore(&Rtr20, &mut *fresh)
        .unwrap();
    assert_eq!(Snapshot::of(&Rtr20, &*fresh), snap);
    // Another robot.
    let tg = Tiago.dims();
    let tgains = DynamicGains {
        lambda: vec![2.0; tg.nz - 2],
        k0: vec![5.0; tg.nz],
        gamma: vec![1.0; tg.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let tarm = ConstantArm(vec![0.0; tg.nz - 2]);
    let ta = Tiago.param_values(ParamSet::Base).to_vec();
    let mut other = adaptive(&Tiago, &circle, &tarm, Default::default(), &tgains, &ta).unwrap();
    let e = snap.restore(&Tiago, &mut *other).unwrap_err().to_string();
    assert_eq!(
        e,
        "controller snapshot mismatch: robot is 'rtr_2_0' in the snapshot, 'tiago' here"
    );
    // Another parameter set.
    let sgains = DynamicGains {
        gamma: vec![1.0; d.p],
        params: ParamSet::Standard,
        natural_gamma: 1.0,
        ..gains.clone()
    };
    let sa = Rtr20.param_values(ParamSet::Standard).to_vec();
    let mut std_ctl = adaptive(&Rtr20, &circle, &arm, Default::default(), &sgains, &sa).unwrap();
    let e = snap.restore(&Rtr20, &mut *std_ctl).unwrap_err().to_string();
    assert_eq!(
        e,
        "controller snapshot mismatch: params is 'base' in the snapshot, 'standard' here"
    );
    // A value changed on disk: the checksum no longer matches.
    let edited = json.replacen("\"k\": [\n    5.", "\"k\": [\n    6.", 1);
    assert_ne!(edited, json, "the edit applies");
    let e = Snapshot::from_json(&edited)
        .unwrap()
        .restore(&Rtr20, &mut *fresh)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("corrupt controller snapshot: checksum"),
        "{e}"
    );
    // A truncated file.
    let e = Snapshot::from_json(&json[..json.len() / 2])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("corrupt controller snapshot: "), "{e}");
    // A K of the wrong length.
    let mut short = snap.clone();
    short.k.pop();
    short.checksum = short.compute_checksum();
    let e = short.restore(&Rtr20, &mut *fresh).unwrap_err().to_string();
    assert_eq!(
        e,
        "controller snapshot refused: the restored K has 4 entries, the model needs 5"
    );
    // Another controller (computed torque) of the same robot.
    let robust = Robust::default();
    let spec = ControllerSpec {
        algorithm: Algorithm::ExactLinearization,
        llt: Default::default(),
        gains: &gains,
        robust: &robust,
        a_true: Rtr20.param_values(ParamSet::Standard),
        a_true_set: &a,
        a_hat0: &a,
        limits: Limits::none(),
    };
    let mut ct = Algorithm::ExactLinearization
        .build(&Rtr20, &circle, &arm, spec)
        .unwrap();
    let e = snap.restore(&Rtr20, &mut *ct).unwrap_err().to_string();
    assert_eq!(
        e,
        "controller snapshot mismatch: controller is 'adaptive' in the snapshot, 'exact_linearization' here"
    );
    // The same law set up with another K(0).
    let other_k = DynamicGains {
        k0: vec![6.0; d.nz],
        ..gains.clone()
    };
    let mut retuned = adaptive(&Rtr20, &circle, &arm, Default::default(), &other_k, &a).unwrap();
    let e = snap.restore(&Rtr20, &mut *retuned).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "controller snapshot mismatch: settings (gains, a_hat(0), robust options, limits) is '"
        ),
        "{e}"
    );
    assert_eq!(snap.mode, "adapting");
}

fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn ok(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A run stopped at 30 s writes a checkpoint; `mm simulate --resume` in a fresh process
/// continues it, and from 30 s on its log equals the uninterrupted run's to the last bit.
#[test]
fn a_run_resumed_in_another_process_continues_identically() {
    let dir = scratch("controller_restart");
    let arm = "kind = \"constant\"\nposition = [1.5707963267948966, 1.0, 1.5707963267948966]";
    let scenario = rtr_scenario(&dir, arm, 40.0, 0.1, "");
    let s = scenario.to_str().unwrap();
    let csv = dir.join("out/adaptive.csv");
    ok(&mm(&["simulate", "--quiet", s]));
    let whole = csv_rows(&csv);
    let cp = dir.join("checkpoint.json");
    let c = cp.to_str().unwrap();
    ok(&mm(&[
        "simulate",
        "--quiet",
        s,
        "--stop-at",
        "30",
        "--checkpoint",
        c,
    ]));
    let first = csv_rows(&csv);
    assert!(
        (first.last().unwrap()[0] - 30.0).abs() < 1e-9,
        "stopped at {:?}",
        first.last()
    );
    ok(&mm(&["simulate", "--quiet", s, "--resume", c]));
    let resumed = csv_rows(&csv);
    assert!(
        (resumed[0][0] - 30.0).abs() < 1e-9,
        "resumed at {}",
        resumed[0][0]
    );
    let tail: Vec<&Vec<f64>> = whole.iter().filter(|r| r[0] >= 30.0 - 1e-9).collect();
    assert_eq!(tail.len(), resumed.len());
    for (a, b) in tail.iter().zip(&resumed) {
        assert_eq!(*a, b, "the resumed run differs at t = {}", a[0]);
    }
    // The checkpoint refuses another robot's snapshot (here: renamed, its checksum redone) ...
    let text = std::fs::read_to_string(&cp).unwrap();
    let other = dir.join("other.json");
    let mut moved: mm_runtime::sim::Checkpoint = serde_json::from_str(&text).unwrap();
    moved.controller.robot = "rtr_2_0_copy".into();
    moved.controller.checksum = moved.controller.compute_checksum();
    std::fs::write(&other, serde_json::to_string(&moved).unwrap()).unwrap();
    let out = mm(&[
        "simulate",
        "--quiet",
        s,
        "--resume",
        other.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "controller snapshot mismatch: robot is 'rtr_2_0_copy' in the snapshot, 'rtr_2_0' here"
        ),
        "{err}"
    );
    // ... a value edited without its checksum ...
    let edited = dir.join("edited.json");
    let mut bad: mm_runtime::sim::Checkpoint = serde_json::from_str(&text).unwrap();
    bad.controller.k[0] += 1.0;
    std::fs::write(&edited, serde_json::to_string(&bad).unwrap()).unwrap();
    let out = mm(&[
        "simulate",
        "--quiet",
        s,
        "--resume",
        edited.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("corrupt controller snapshot: checksum"),
        "{err}"
    );
    // ... and a truncated file, naming it.
    let broken = dir.join("broken.json");
    std::fs::write(&broken, &text[..text.len() / 3]).unwrap();
    let out = mm(&[
        "simulate",
        "--quiet",
        s,
        "--resume",
        broken.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("broken.json: not a checkpoint"), "{err}");
}

/// A controller of the user's own (a joint-space PD law with gravity compensation D*(q) on the
/// arm, the wheels damped) runs in the simulator through the same trait.
struct ArmPd {
    cmd: mm_runtime::controller::Command,
    t_last: Option<f64>,
    gravity: [f64; 5],
}

impl Controller for ArmPd {
    fn name(&self) -> &'static str {
        "arm_pd"
    }
    fn kind(&self) -> mm_runtime::controller::CommandKind {
        mm_runtime::controller::CommandKind::Torque
    }
    fn advance(&mut self, t: f64) -> Result<(), Fault> {
        self.t_last = Some(t);
        Ok(())
    }
    fn evaluate(
        &mut self,
        _t: f64,
        meas: &Measurement<'_>,
    ) -> Result<&mm_runtime::controller::Command, Fault> {
        let target = [1.5, 1.0, 1.5];
        Rtr20.d_star(
            meas.q,
            Rtr20.param_values(ParamSet::Standard),
            &mut self.gravity,
        );
        // Wheels damped, arm joints PD towards the target; both with gravity compensation.
        let (kp, kd) = (
            [0.0, 0.0, 400.0, 400.0, 400.0],
            [50.0, 50.0, 80.0, 80.0, 80.0],
        );
        let error = [0.0, 0.0, target[0], target[1], target[2]];
        let u = self.cmd.values_mut();
        for (i, u) in u.iter_mut().enumerate() {
            let e = if i < 2 { 0.0 } else { error[i] - meas.q[3 + i] };
            *u = self.gravity[i] + kp[i] * e - kd[i] * meas.z[i];
        }
        Ok(&self.cmd)
    }
    fn report(&self) -> mm_runtime::controller::Report<'_> {
        mm_runtime::controller::Report {
            pose: [0.0; 3],
            desired: [0.0; 3],
            platform_error: [0.0; 3],
            arm_error: &[],
            z_d: &[],
            z_d_dot: &[],
            e_z: &[],
            k: &[],
            a_hat: &[],
            k_dot: &[],
            a_hat_dot: &[],
            gamma: &[],
            params: ParamSet::Standard,
            norm: &[],
            natural: None,
        }
    }
    fn state(&self) -> mm_runtime::controller::ControllerState<'_> {
        mm_runtime::controller::ControllerState::time_only(self.t_last)
    }
    fn restore(&mut self, s: &mm_runtime::controller::ControllerState<'_>) -> Result<(), Fault> {
        self.t_last = s.t;
        Ok(())
    }
    fn reset_clock(&mut self) {
        self.t_last = None;
    }
}

#[test]
fn a_controller_of_your_own_runs_in_the_simulator() {
    let d = Rtr20.dims();
    let mut ctl = ArmPd {
        cmd: mm_runtime::controller::Command::new(
            mm_runtime::controller::CommandKind::Torque,
            d.nz,
        ),
        t_last: None,
        gravity: [0.0; 5],
    };
    let plant = Plant::nominal(&Rtr20, ParamSet::Base);
    let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 1.0];
    let opts = SimOptions {
        t_end: 5.0,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: Some(1000.0),
        log_interval: 0.1,
    };
    let log = simulate(&mut ctl, &plant, &q0, &[0.0; 5], &opts).unwrap();
    assert_eq!(log.controller, "arm_pd");
    assert_eq!(log.algorithm, None);
    let q = &log.samples.last().unwrap().q;
    for (j, target) in [1.5, 1.0, 1.5].iter().enumerate() {
        assert!(
            (q[5 + j] - target).abs() < 1e-3,
            "joint {j} at {} (target {target})",
            q[5 + j]
        );
    }
}

/// The paper's study sampled at 1 kHz with measurement noise: stopped at 3 s, its checkpoint
/// through JSON into a fresh controller, resumed: every logged value from 3 s on equals the
/// uninterrupted run's exactly. A checkpoint changed on disk, from another control rate or past
/// the run's end is refused.
#[test]
fn a_resumed_run_equals_the_uninterrupted_one_exactly() {
    use mm_runtime::sim::{simulate_with, Checkpoint, RunControl};
    let mut study = CircleStudy::paper();
    study.sim = SimOptions {
        t_end: 5.0,
        integrator: Integrator::DormandPrince {
            rtol: 1e-8,
            atol: 1e-10,
            max_step: 1e-3,
        },
        control_rate: Some(1000.0),
        log_interval: 0.05,
    };
    let d = Rtr20.dims();
    let gains = DynamicGains {
        lambda: vec![2.0; 3],
        k0: vec![300.0, 300.0, 20.0, 20.0, 20.0],
        gamma: vec![1.0; d.p_base],
        params: ParamSet::Base,
        natural_gamma: 1.0,
    };
    let mut plant = Plant::nominal(&Rtr20, ParamSet::Base);
    plant.noise = Some(mm_runtime::control::Noise {
        q_std: 1e-3,
        z_std: 1e-2,
        seed: 5,
    });
    let guess: Vec<f64> = plant.a_true_set.iter().map(|a| 0.6 * a).collect();
    let (circle, arm) = (Circle::default(), paper_arm());
    let mut q0 = vec![0.0; d.n];
    q0[..3].copy_from_slice(&study.root_pose0);
    q0[5..].copy_from_slice(&study.arm0);
    let mut z0 = vec![0.0; d.nz];
    z0[..2].copy_from_slice(&study.eta0);
    let run = |rc: &RunControl| {
        let mut ctl = adaptive(&Rtr20, &circle, &arm, study.llt, &gains, &guess).unwrap();
        simulate_with(&mut *ctl, &plant, &q0, &z0, &study.sim, rc, &mut |_| {})
    };
    let whole = run(&RunControl::default()).unwrap();
    // A cancel flag set during the run (here by the progress callback at t >= 1 s) stops it at
    // the next logged sample.
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut ctl = adaptive(&Rtr20, &circle, &arm, study.llt, &gains, &guess).unwrap();
    let rc = RunControl {
        cancel: Some(flag.clone()),
        ..RunControl::default()
    };
    let set = |t: f64| {
        if t >= 1.0 {
            flag.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let err =
        simulate_with(&mut *ctl, &plant, &q0, &z0, &study.sim, &rc, &mut { set }).unwrap_err();
    match err {
        mm_runtime::error::SimError::Cancelled { t } => assert!((1.0..1.2).contains(&t), "{t}"),
        other => panic!("{other}"),
    }
    let stopped = run(&RunControl {
        stop_at: Some(3.0),
        resume: None,
        cancel: None,
    })
    .unwrap();
    let json = serde_json::to_string(stopped.checkpoint.as_ref().unwrap()).unwrap();
    let checkpoint: Checkpoint = serde_json::from_str(&json).unwrap();
    let resumed = run(&RunControl {
        stop_at: None,
        resume: Some(checkpoint.clone()),
        cancel: None,
    })
    .unwrap();
    let tail: Vec<_> = whole.samples.iter().filter(|s| s.t >= 3.0 - 1e-9).collect();
    assert_eq!(tail.len(), resumed.samples.len());
    for (a, b) in tail.iter().zip(&resumed.samples) {
        assert_eq!(a.t, b.t);
        assert_eq!(
            (&a.q, &a.z, &a.u, &a.k, &a.a_hat),
            (&b.q, &b.z, &b.u, &b.k, &b.a_hat)
        );
        assert_eq!(a.v, b.v);
    }
    assert_eq!(whole.final_state, resumed.final_state);
    // Refusals.
    let mut edited = checkpoint.clone();
    edited.plant[0] += 1e-3;
    let e = run(&RunControl {
        stop_at: None,
        resume: Some(edited),
        cancel: None,
    })
    .unwrap_err();
    assert!(
        e.to_string().starts_with("corrupt checkpoint: checksum"),
        "{e}"
    );
    let mut late = checkpoint.clone();
    late.sample = 6000;
    late.checksum = late.compute_checksum();
    let e = run(&RunControl {
        stop_at: None,
        resume: Some(late),
        cancel: None,
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "checkpoint: at t = 6 s, after this run's end t_end = 5 s"
    );
    let mut other_rate = checkpoint;
    other_rate.control_rate = 500.0;
    other_rate.checksum = other_rate.compute_checksum();
    let e = run(&RunControl {
        stop_at: None,
        resume: Some(other_rate),
        cancel: None,
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "checkpoint: taken at a control rate of 500 Hz, this run's is 1000 Hz"
    );
}

/// Settings that would make an update panic are refused when the controller is built.
#[test]
fn bad_settings_are_refused_at_construction() {
    use mm_runtime::controller::{
        Adaptive, AdaptiveConfig, KinematicLayer, RobustOptions, SampledStep,
    };
    use mm_runtime::trajectory::SineArm;
    let d = Rtr20.dims();
    let (lambda, k0, gamma) = ([2.0; 3], [5.0; 5], vec![1.0; d.p_base]);
    let a = Rtr20.param_values(ParamSet::Base).to_vec();
    let (lo, hi) = (vec![1.0; d.p_base], vec![0.0; d.p_base]);
    let circle = Circle::default();
    let build = |arm: &SineArm<Vec<f64>>, robust: RobustOptions<'_>| {
        let cfg = AdaptiveConfig {
            layer: KinematicLayer::new(Default::default(), &Rtr20.platform()).unwrap(),
            lambda: &lambda,
            k0: &k0,
            gamma: &gamma,
            a_hat0: &a,
            params: ParamSet::Base,
            robust,
            limits: Limits::none(),
            adapt: true,
            step: SampledStep::Normalized,
            natural: None,
        };
        let len = Adaptive::<Rtr20, Circle, SineArm<Vec<f64>>, Vec<f64>>::workspace_len(
            d,
            ParamSet::Base,
        );
        Adaptive::new(&Rtr20, &circle, arm, cfg, vec![0.0; len])
            .err()
            .map(|e| e.to_string())
    };
    let good = SineArm {
        centre: vec![1.5, 1.0, 1.5],
        amplitude: vec![0.1; 3],
        rate: vec![1.0; 3],
    };
    assert_eq!(build(&good, RobustOptions::default()), None);
    let short = SineArm {
        amplitude: vec![0.1; 2],
        ..good.clone()
    };
    assert_eq!(
        build(&short, RobustOptions::default()).unwrap(),
        "the sine arm motion needs one centre, amplitude and rate per joint"
    );
    let inverted = RobustOptions {
        projection: Some((&lo, &hi)),
        ..Default::default()
    };
    assert_eq!(
        build(&good, inverted).unwrap(),
        "the projection box[0] = 1: lower must not exceed upper = 0"
    );
    let negative = RobustOptions {
        sigma_k: -1.0,
        ..Default::default()
    };
    assert_eq!(
        build(&good, negative).unwrap(),
        "sigma_k = -1 is outside its bounds: must be finite and >= 0"
    );
}
