//! One adaptive control step's model work for rtr_2_0, timed with criterion.
//!
//! A step of the adaptive law of Theorem 1 evaluates, at the measured state, Gbar(q), Q*(q, a),
//! C*(q, z, a), D*(q, a), B*(q) and the regressor Y_k(zd_dot, zd, e_z, z, q) (standard
//! parameters; `step_base` uses Y_k in the base parameters instead). The Pinocchio peer that does
//! the same work is benches/peer/ (see its README.md and RESULTS.md).
//!
//!     cargo bench --bench model_step
//!
//! Groups: `step` (the whole step, through the nalgebra API, through the `_into` array API, and
//! as the fused `step_terms` evaluation)
//! and `parts` (each function alone, nalgebra API).
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mm_runtime::nalgebra::{SMatrix, SVector};

mm_macros::robot_model!("robots/rtr_2_0.urdf");

type Q = SVector<f64, { Rtr20::N }>;
type Z = SVector<f64, { Rtr20::NZ }>;
type A = SVector<f64, { Rtr20::P }>;

/// A fixed, non-trivial state: every coordinate and rate non-zero, inside the joint limits.
struct State {
    q: Q,
    z: Z,
    zd: Z,
    zd_dot: Z,
    e_z: Z,
    a: A,
}

fn state() -> State {
    // x, y, theta, wheel_right, wheel_left, theta1, theta2 (prismatic, 0..1.5), theta3
    let q = Q::from_column_slice(&[0.7, -1.3, 0.9, 0.4, -2.1, 0.6, 0.8, -1.1]);
    // wheel_right, wheel_left, theta1, theta2, theta3 rates
    let z = Z::from_column_slice(&[0.8, 0.3, -0.5, 0.2, 0.7]);
    let zd = Z::from_column_slice(&[0.75, 0.35, -0.45, 0.25, 0.6]);
    let zd_dot = Z::from_column_slice(&[0.1, -0.2, 0.3, -0.4, 0.5]);
    let e_z = z - zd;
    let a = A::from_column_slice(&Rtr20::PARAM_VALUES);
    State {
        q,
        z,
        zd,
        zd_dot,
        e_z,
        a,
    }
}

/// What one step computes (nalgebra API).
type StepOut = (
    SMatrix<f64, { Rtr20::N }, { Rtr20::NZ }>,
    SMatrix<f64, { Rtr20::NZ }, { Rtr20::NZ }>,
    SMatrix<f64, { Rtr20::NZ }, { Rtr20::NZ }>,
    Z,
    SMatrix<f64, { Rtr20::NZ }, { Rtr20::NZ }>,
    SMatrix<f64, { Rtr20::NZ }, { Rtr20::P }>,
);

#[inline(never)]
fn step(s: &State) -> StepOut {
    let (q, z, a) = (black_box(&s.q), black_box(&s.z), black_box(&s.a));
    (
        Rtr20::gbar(q),
        Rtr20::q_star(q, a),
        Rtr20::c_star(q, z, a),
        Rtr20::d_star(q, a),
        Rtr20::b_star(q),
        Rtr20::y_k(
            black_box(&s.zd_dot),
            black_box(&s.zd),
            black_box(&s.e_z),
            z,
            q,
        ),
    )
}

fn bench_step(c: &mut Criterion) {
    let s = state();
    let mut g = c.benchmark_group("step");
    g.bench_function("full", |b| b.iter(|| black_box(step(&s))));
    g.bench_function("full_base", |b| {
        b.iter(|| {
            let (q, z, a) = (black_box(&s.q), black_box(&s.z), black_box(&s.a));
            black_box((
                Rtr20::gbar(q),
                Rtr20::q_star(q, a),
                Rtr20::c_star(q, z, a),
                Rtr20::d_star(q, a),
                Rtr20::b_star(q),
                Rtr20::y_k_base(
                    black_box(&s.zd_dot),
                    black_box(&s.zd),
                    black_box(&s.e_z),
                    z,
                    q,
                ),
            ))
        })
    });
    // The same work through the row-major `_into` API, into caller-owned buffers.
    let q: [f64; Rtr20::N] = s.q.into();
    let z: [f64; Rtr20::NZ] = s.z.into();
    let zd: [f64; Rtr20::NZ] = s.zd.into();
    let zd_dot: [f64; Rtr20::NZ] = s.zd_dot.into();
    let e_z: [f64; Rtr20::NZ] = s.e_z.into();
    let a: [f64; Rtr20::P] = s.a.into();
    let mut gbar = [0.0; Rtr20::N * Rtr20::NZ];
    let mut qs = [0.0; Rtr20::NZ * Rtr20::NZ];
    let mut cs = [0.0; Rtr20::NZ * Rtr20::NZ];
    let mut ds = [0.0; Rtr20::NZ];
    let mut bs = [0.0; Rtr20::NZ * Rtr20::NZ];
    let mut yk = [0.0; Rtr20::NZ * Rtr20::P];
    g.bench_function("full_into", |b| {
        b.iter(|| {
            let (q, z, a) = (black_box(&q), black_box(&z), black_box(&a));
            Rtr20::gbar_into(q, &mut gbar);
            Rtr20::q_star_into(q, a, &mut qs);
            Rtr20::c_star_into(q, z, a, &mut cs);
            Rtr20::d_star_into(q, a, &mut ds);
            Rtr20::b_star_into(q, &mut bs);
            Rtr20::y_k_into(
                black_box(&zd_dot),
                black_box(&zd),
                black_box(&e_z),
                z,
                q,
                &mut yk,
            );
            black_box((&gbar, &qs, &cs, &ds, &bs, &yk));
        })
    });
    // The fused step: one evaluation of every term, sharing trigonometry and subexpressions.
    g.bench_function("fused", |b| {
        b.iter(|| {
            black_box(Rtr20::step_terms(
                black_box(&s.q),
                black_box(&s.z),
                black_box(&s.zd),
                black_box(&s.zd_dot),
                black_box(&s.e_z),
                black_box(&s.a),
            ))
        })
    });
    let mut terms = mm_runtime::StepTerms::default();
    g.bench_function("fused_into", |b| {
        b.iter(|| {
            Rtr20::step_terms_into(
                black_box(&q),
                black_box(&z),
                black_box(&zd),
                black_box(&zd_dot),
                black_box(&e_z),
                black_box(&a),
                &mut terms,
            );
            black_box(&terms);
        })
    });
    g.bench_function("fused_base", |b| {
        b.iter(|| {
            black_box(Rtr20::step_terms_base(
                black_box(&s.q),
                black_box(&s.z),
                black_box(&s.zd),
                black_box(&s.zd_dot),
                black_box(&s.e_z),
                black_box(&s.a),
            ))
        })
    });
    g.finish();
}

fn bench_parts(c: &mut Criterion) {
    let s = state();
    let mut g = c.benchmark_group("parts");
    g.bench_function("gbar", |b| {
        b.iter(|| black_box(Rtr20::gbar(black_box(&s.q))))
    });
    g.bench_function("q_star", |b| {
        b.iter(|| black_box(Rtr20::q_star(black_box(&s.q), black_box(&s.a))))
    });
    g.bench_function("c_star", |b| {
        b.iter(|| {
            black_box(Rtr20::c_star(
                black_box(&s.q),
                black_box(&s.z),
                black_box(&s.a),
            ))
        })
    });
    g.bench_function("d_star", |b| {
        b.iter(|| black_box(Rtr20::d_star(black_box(&s.q), black_box(&s.a))))
    });
    g.bench_function("b_star", |b| {
        b.iter(|| black_box(Rtr20::b_star(black_box(&s.q))))
    });
    g.bench_function("y_k", |b| {
        b.iter(|| {
            black_box(Rtr20::y_k(
                black_box(&s.zd_dot),
                black_box(&s.zd),
                black_box(&s.e_z),
                black_box(&s.z),
                black_box(&s.q),
            ))
        })
    });
    g.bench_function("y_k_base", |b| {
        b.iter(|| {
            black_box(Rtr20::y_k_base(
                black_box(&s.zd_dot),
                black_box(&s.zd),
                black_box(&s.e_z),
                black_box(&s.z),
                black_box(&s.q),
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_step, bench_parts);
criterion_main!(benches);
