//! One adaptive control step's model work, timed with criterion, for robots of growing size:
//! rtr_2_0 (8 coordinates), TIAGo (15), TIAGo++ (22) and a generated 30-coordinate arm on a
//! (2,0) base. The Pinocchio peer that does the same work is benches/peer/ (see its README.md and
//! RESULTS.md); both sides use the same state, `q_i = 0.1 + 0.07 i`, `z_i = 0.3 - 0.05 i`,
//! `zd_i = 0.2 + 0.03 i`, `zd_dot_i = -0.1 + 0.02 i`, `e_z = z - zd`, the description's
//! parameters.
//!
//!     cargo bench -p mm-bench --bench model_step --features large-robots   # every robot, the default forms
//!     cargo bench -p mm-bench --bench model_step                          # rtr_2_0 and TIAGo only
//!     cargo bench -p mm-bench --bench model_step --features large-robots,bench-closed
//!                                                  # also the closed forms (slow build)
//!
//! Per robot (group `<robot>`):
//! - `control_terms`: the product forms of a step, Y_k a_hat, Y_k^T e_z and B* (what the
//!   adaptive controller calls under continuous timing and with the explicit sampled step),
//!   and `control_terms_base` in the base parameters;
//! - `step_terms`: every matrix of a step, Gbar, Q*, C*, D*, B* and Y_k (standard parameters),
//!   and `step_terms_base`;
//! - `plant_terms`: the reduced forward dynamics (what the simulator calls);
//! - with `bench-closed`, `control_terms_closed` and `step_terms_closed`: the same functions
//!   generated with `strategy = closed` (the expanded Lagrangian), for rtr_2_0 and TIAGo.
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mm_runtime::nalgebra::SVector;

mm_macros::robot_model!("robots/rtr_2_0.urdf");
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);
#[cfg(feature = "large-robots")]
mm_macros::robot_model!("robots/tiago_dual.json", name = TiagoDual);
#[cfg(feature = "large-robots")]
mm_macros::robot_model!("robots/chain_30.urdf", name = Chain30);
#[cfg(feature = "bench-closed")]
mm_macros::robot_model!("robots/rtr_2_0.urdf", name = Rtr20Closed, strategy = closed);
#[cfg(feature = "bench-closed")]
mm_macros::robot_model!(
    "robots/tiago_no_hand.urdf",
    name = TiagoClosed,
    strategy = closed
);

/// The benchmark state of a model type: `(q, z, zd, zd_dot, e_z, a, a_base, u)`.
macro_rules! state {
    ($ty:ident) => {{
        let q = SVector::<f64, { $ty::N }>::from_fn(|i, _| 0.1 + 0.07 * i as f64);
        let z = SVector::<f64, { $ty::NZ }>::from_fn(|i, _| 0.3 - 0.05 * i as f64);
        let zd = SVector::<f64, { $ty::NZ }>::from_fn(|i, _| 0.2 + 0.03 * i as f64);
        let zd_dot = SVector::<f64, { $ty::NZ }>::from_fn(|i, _| -0.1 + 0.02 * i as f64);
        let e_z = z - zd;
        let a = SVector::<f64, { $ty::P }>::from_column_slice(&$ty::PARAM_VALUES);
        let a_base = SVector::<f64, { $ty::P_BASE }>::from_column_slice(&$ty::BASE_PARAM_VALUES);
        let u = SVector::<f64, { $ty::NZ }>::from_fn(|i, _| 1.0 + i as f64);
        (q, z, zd, zd_dot, e_z, a, a_base, u)
    }};
}

/// The benchmarks of one model type in group `name`.
macro_rules! bench_robot {
    ($c:expr, $name:expr, $ty:ident) => {{
        let (q, z, zd, zd_dot, e_z, a, a_base, u) = state!($ty);
        let mut g = $c.benchmark_group($name);
        g.bench_function("control_terms", |b| {
            b.iter(|| {
                black_box($ty::control_terms(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a),
                ))
            })
        });
        g.bench_function("control_terms_base", |b| {
            b.iter(|| {
                black_box($ty::control_terms_base(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a_base),
                ))
            })
        });
        g.bench_function("step_terms", |b| {
            b.iter(|| {
                black_box($ty::step_terms(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a),
                ))
            })
        });
        g.bench_function("step_terms_base", |b| {
            b.iter(|| {
                black_box($ty::step_terms_base(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a),
                ))
            })
        });
        g.bench_function("plant_terms", |b| {
            b.iter(|| {
                black_box($ty::plant_terms(
                    black_box(&q),
                    black_box(&z),
                    black_box(&a),
                    black_box(&u),
                ))
            })
        });
        g.finish();
    }};
}

/// The closed-form variants of a robot, in the same group.
#[cfg(feature = "bench-closed")]
macro_rules! bench_closed {
    ($c:expr, $name:expr, $ty:ident) => {{
        let (q, z, zd, zd_dot, e_z, a, _, _) = state!($ty);
        let mut g = $c.benchmark_group($name);
        g.bench_function("control_terms_closed", |b| {
            b.iter(|| {
                black_box($ty::control_terms(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a),
                ))
            })
        });
        g.bench_function("step_terms_closed", |b| {
            b.iter(|| {
                black_box($ty::step_terms(
                    black_box(&q),
                    black_box(&z),
                    black_box(&zd),
                    black_box(&zd_dot),
                    black_box(&e_z),
                    black_box(&a),
                ))
            })
        });
        g.finish();
    }};
}

fn bench_all(c: &mut Criterion) {
    bench_robot!(c, "rtr_2_0", Rtr20);
    bench_robot!(c, "tiago", Tiago);
    #[cfg(feature = "large-robots")]
    {
        bench_robot!(c, "tiago_dual", TiagoDual);
        bench_robot!(c, "chain_30", Chain30);
    }
    #[cfg(feature = "bench-closed")]
    {
        bench_closed!(c, "rtr_2_0", Rtr20Closed);
        bench_closed!(c, "tiago", TiagoClosed);
    }
}

criterion_group!(benches, bench_all);
criterion_main!(benches);
