//! One `Controller::update` of the adaptive law of Theorem 1 (base parameters, the
//! description's actuator limits), for rtr_2_0 and TIAGo, against a 1 kHz loop's 1 ms budget:
//!
//!     cargo bench -p mm-bench --bench controller_update
//!
//! Two measurements per robot:
//! - criterion's estimate of the time of one update (group `controller_update`, function
//!   `<robot>`), with its confidence interval;
//! - a budget pass: 10^6 consecutive updates at t = k ms, each timed on its own with
//!   `Instant` (which adds its own few tens of ns), summarized as median, 99.9th percentile and
//!   maximum, and the count above 1 ms. `MM_BENCH_RECORD=1` writes the summary to
//!   docs/controller_update.csv (the README's table; a test checks the two agree).
//!
//! The measurements follow the reference: the platform 5 cm off the desired pose of a circle
//! that repeats every 25 s (precomputed, so that the timed work is the update alone), the arm
//! 0.1 rad (or m) off its posture, z = 0.01 (inside every velocity limit): the work of an update does not depend on the values.
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use mm_runtime::controller::{
    Adaptive, AdaptiveConfig, Controller, KinematicLayer, Limits, Measurement, RobustOptions,
    SampledStep,
};
use mm_runtime::trajectory::{Circle, ConstantArm, PlatformTrajectory};
use mm_runtime::{ParamSet, RobotModel};

mm_macros::robot_model!("robots/rtr_2_0.urdf");
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);

/// Updates of the budget pass.
const BUDGET_UPDATES: usize = 1_000_000;

/// Everything a controller borrows, for one robot.
struct Setup {
    name: &'static str,
    circle: Circle,
    arm: ConstantArm<Vec<f64>>,
    lambda: Vec<f64>,
    k0: Vec<f64>,
    gamma: Vec<f64>,
    a_hat0: Vec<f64>,
    q: Vec<f64>,
    z: Vec<f64>,
    poses: Vec<[f64; 3]>,
}

/// Samples of the repeating circle per period (25 s at 1 kHz).
const PERIOD_SAMPLES: usize = 25_000;

impl Setup {
    /// The measured q of sample k (into `q`).
    fn measure(&self, k: usize, q: &mut [f64]) {
        let p = self.poses[k % PERIOD_SAMPLES];
        q[0] = p[0] + 0.05;
        q[1] = p[1] - 0.05;
        q[2] = p[2];
    }
}

fn setup<M: RobotModel>(model: &M, radius: f64, arm: Vec<f64>) -> Setup {
    let d = model.dims();
    let a_hat0 = model
        .param_values(ParamSet::Base)
        .iter()
        .map(|a| 0.6 * a)
        .collect();
    let mut q = vec![0.0; d.n];
    q[1] = -radius - 0.1;
    for (i, a) in arm.iter().enumerate() {
        q[5 + i] = a + 0.1;
    }
    let circle = Circle {
        radius,
        rate: 2.0 * std::f64::consts::PI / 25.0,
    };
    let poses = (0..PERIOD_SAMPLES)
        .map(|k| circle.pose(k as f64 * 1e-3))
        .collect();
    Setup {
        name: match model.name() {
            "rtr_2_0" => "rtr_2_0",
            _ => "tiago_no_hand",
        },
        circle,
        poses,
        arm: ConstantArm(arm),
        lambda: vec![2.0; d.nz - 2],
        k0: vec![5.0; d.nz],
        gamma: vec![1.0; d.p_base],
        a_hat0,
        q,
        z: vec![0.01; d.nz],
    }
}

fn controller<'a, M: RobotModel>(
    model: &'a M,
    s: &'a Setup,
) -> Adaptive<'a, M, Circle, ConstantArm<Vec<f64>>, Vec<f64>> {
    let cfg = AdaptiveConfig {
        layer: KinematicLayer::new(Default::default(), &model.platform()).unwrap(),
        lambda: &s.lambda,
        k0: &s.k0,
        gamma: &s.gamma,
        a_hat0: &s.a_hat0,
        params: ParamSet::Base,
        robust: RobustOptions::default(),
        limits: Limits::of_model(model),
        adapt: true,
        step: SampledStep::Normalized,
    };
    let len = Adaptive::<M, Circle, ConstantArm<Vec<f64>>, Vec<f64>>::workspace_len(
        model.dims(),
        ParamSet::Base,
    );
    Adaptive::new(model, &s.circle, &s.arm, cfg, vec![0.0; len]).unwrap()
}

/// The budget pass: (median, 99.9th percentile, maximum) in ns, and the updates over 1 ms.
fn budget<M: RobotModel>(model: &M, s: &Setup) -> (f64, f64, f64, usize) {
    let mut ctl = controller(model, s);
    let mut times = Vec::with_capacity(BUDGET_UPDATES);
    let mut q = s.q.clone();
    for k in 0..BUDGET_UPDATES {
        s.measure(k, &mut q);
        let meas = Measurement { q: &q, z: &s.z };
        let t = k as f64 * 1e-3;
        let start = Instant::now();
        let cmd = ctl.update(black_box(t), black_box(&meas)).unwrap();
        black_box(cmd.values()[0]);
        times.push(start.elapsed().as_nanos() as f64);
    }
    let misses = times.iter().filter(|&&t| t > 1e6).count();
    times.sort_by(f64::total_cmp);
    let at = |p: f64| times[((p * (times.len() - 1) as f64).round()) as usize];
    (at(0.5), at(0.999), *times.last().unwrap(), misses)
}

fn bench_update<M: RobotModel>(c: &mut Criterion, model: &M, s: &Setup) {
    let mut ctl = controller(model, s);
    let mut k = 0;
    let mut q = s.q.clone();
    c.benchmark_group("controller_update")
        .bench_function(s.name, |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * 1e-3;
                s.measure(k, &mut q);
                let meas = Measurement { q: &q, z: &s.z };
                black_box(ctl.update(black_box(t), black_box(&meas)).unwrap().values()[0])
            })
        });
}

fn benches(c: &mut Criterion) {
    let rtr = setup(&Rtr20, 10.0, vec![1.5, 1.0, 1.5]);
    let tiago = setup(
        &Tiago,
        2.0,
        vec![0.15, 0.0, 0.0, 0.5, -0.5, -1.0, 1.2, 0.0, 0.5, 0.0],
    );
    bench_update(c, &Rtr20, &rtr);
    bench_update(c, &Tiago, &tiago);
    let rows = [
        (rtr.name, Rtr20::N, budget(&Rtr20, &rtr)),
        (tiago.name, Tiago::N, budget(&Tiago, &tiago)),
    ];
    let mut csv = String::from("robot,N,updates,median_ns,p999_ns,max_ns,over_1ms\n");
    println!("\nbudget pass, {BUDGET_UPDATES} updates each (ns per update):");
    for (name, n, (med, p999, max, miss)) in rows {
        println!("{name:<14} N = {n:>2}: median {med:>7.0}, 99.9 % {p999:>7.0}, max {max:>9.0}, over 1 ms: {miss}");
        csv.push_str(&format!(
            "{name},{n},{BUDGET_UPDATES},{med:.0},{p999:.0},{max:.0},{miss}\n"
        ));
    }
    if std::env::var_os("MM_BENCH_RECORD").is_some() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/controller_update.csv");
        std::fs::write(path, &csv).expect("write docs/controller_update.csv");
        println!("written to docs/controller_update.csv");
    }
}

criterion_group!(update, benches);
criterion_main!(update);
