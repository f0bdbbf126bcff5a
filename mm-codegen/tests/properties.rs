//! Property tests of the generated model, at random states and parameter vectors, for the
//! paper's robot (`robots/rtr_2_0.urdf`) and a real one (`robots/tiago_no_hand.urdf`):
//!
//! 1. Q* is symmetric and positive definite (for the description's and for random physically
//!    valid parameters).
//! 2. Property 2: dQ*/dt = (C* + C_k) + (C* + C_k)^T, with dQ*/dt taken by dual numbers through
//!    the evaluator along qdot = Gbar(q) z (not the generator's symbolic dQ*/dt).
//! 3. Y_k(zd_dot, zd, e_z, z, q) a = Q* zd_dot + C* zd + D* - C_k e_z for random a.
//! 4. The standard and base regressors give the same torques: Y_k a = Y_base (K a).
//! 5. qdot = Gbar z satisfies the rolling constraints: the platform's constraint rows vanish, and
//!    so does the velocity of each drive wheel's contact point computed from the wheel geometry.
//! 6. rtr_2_0's wheel kinematics are the paper's normalized ones: v = phi1dot + phi2dot,
//!    w = phi1dot - phi2dot.
//!
//! States: (x, y) in [-5, 5], theta and the wheel angles in [-2 pi, 2 pi], manipulator joints
//! inside their limits, every velocity and acceleration in [-2, 2].

use mm_codegen::{load_model, Evaluator, Model, ParamSet};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use num_dual::Dual64;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, TestCaseError};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::OnceLock;

const CASES: u32 = 64;

struct Robot {
    model: Model,
    /// The closed forms' evaluator.
    eval: Evaluator,
    /// K: a_base = K a.
    k: DMatrix<f64>,
    /// Sampling range of each coordinate.
    q_ranges: Vec<(f64, f64)>,
}

impl Robot {
    fn load(file: &str) -> Robot {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../robots")
            .join(file);
        let model = load_model(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        let mech = &model.mechanism;
        let mut q_ranges = vec![(-5.0, 5.0), (-5.0, 5.0), (-2.0 * PI, 2.0 * PI)];
        for i in 3..mech.n() {
            // Body k >= 1 is moved by coordinate k + 2.
            let joint = mech.bodies[i - 2].joint.as_ref().expect("joint body");
            assert_eq!(joint.coord, i, "body order");
            q_ranges.push(match joint.limits {
                Some([lo, hi]) if lo.is_finite() && hi.is_finite() && hi > lo => (lo, hi),
                _ => (-2.0 * PI, 2.0 * PI),
            });
        }
        Robot {
            eval: model.closed_evaluator(),
            k: model.base.map.clone(),
            q_ranges,
            model,
        }
    }

    fn n_q(&self) -> usize {
        self.model.layout().n_q
    }

    fn n_z(&self) -> usize {
        self.model.layout().n_z
    }

    fn n_inputs(&self) -> usize {
        self.model.layout().len()
    }

    fn n_params(&self) -> usize {
        self.model.param_names.len()
    }

    /// Inputs `[q, z, zd, zd_dot, e_z]` from numbers in [0, 1].
    fn inputs(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter()
            .enumerate()
            .map(|(i, &t)| {
                let (lo, hi) = self.q_ranges.get(i).copied().unwrap_or((-2.0, 2.0));
                lo + (hi - lo) * t
            })
            .collect()
    }
}

fn rtr() -> &'static Robot {
    static R: OnceLock<Robot> = OnceLock::new();
    R.get_or_init(|| Robot::load("rtr_2_0.urdf"))
}

fn tiago() -> &'static Robot {
    static R: OnceLock<Robot> = OnceLock::new();
    R.get_or_init(|| Robot::load("tiago_no_hand.urdf"))
}

fn unit(len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0f64..=1.0, len)
}

fn arbitrary_params(len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-2.0f64..=2.0, len)
}

/// Physically valid standard parameters from 10 numbers in [0, 1] per body: mass in [0.2, 5],
/// mass centre in [-0.3, 0.3]^3, principal central moments in [0.01, 0.5] (not necessarily
/// satisfying the triangle inequality: positive definite is what Q* > 0 needs), principal axes
/// rotated by random roll-pitch-yaw.
fn physical_params(unit: &[f64]) -> Vec<f64> {
    let at = |t: f64, lo: f64, hi: f64| lo + (hi - lo) * t;
    unit.chunks(10)
        .flat_map(|u| {
            let m = at(u[0], 0.2, 5.0);
            let c = Vector3::new(
                at(u[1], -0.3, 0.3),
                at(u[2], -0.3, 0.3),
                at(u[3], -0.3, 0.3),
            );
            let d = Matrix3::from_diagonal(&Vector3::new(
                at(u[4], 0.01, 0.5),
                at(u[5], 0.01, 0.5),
                at(u[6], 0.01, 0.5),
            ));
            let r = Rotation3::from_euler_angles(
                at(u[7], -PI, PI),
                at(u[8], -PI, PI),
                at(u[9], -PI, PI),
            )
            .into_inner();
            let ic = r * d * r.transpose();
            let io = ic + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
            mm_codegen::standard_params(m, (c * m).into(), &io)
        })
        .collect()
}

fn mat(v: &[f64], rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// qdot = Gbar(q) z at the inputs.
fn qdot(robot: &Robot, inputs: &[f64], a: &[f64]) -> DVector<f64> {
    let (nq, nz) = (robot.n_q(), robot.n_z());
    let out = robot.eval.eval(ParamSet::Standard, inputs, a);
    mat(&out.gbar, nq, nz) * DVector::from_column_slice(&inputs[nq..nq + nz])
}

// ---------------------------------------------------------------------------------------------
// The checks, shared by both robots.

/// 1. Q* symmetric positive definite.
fn check_q_star_spd(robot: &Robot, inputs: &[f64], a: &[f64]) -> Result<(), TestCaseError> {
    let nz = robot.n_z();
    let q = mat(
        &robot.eval.eval(ParamSet::Standard, inputs, a).q_star,
        nz,
        nz,
    );
    let scale = max_abs(q.iter());
    prop_assert!(scale > 0.0);
    let asym = max_abs((&q - q.transpose()).iter());
    prop_assert!(
        asym <= 1e-12 * scale,
        "Q* not symmetric: max |Q* - Q*^T| = {asym:e}, max |Q*| = {scale:e}"
    );
    let sym = (&q + q.transpose()) * 0.5;
    prop_assert!(
        sym.clone().cholesky().is_some(),
        "Cholesky of Q* failed:\n{sym}"
    );
    let min_eig = sym.symmetric_eigen().eigenvalues.min();
    prop_assert!(min_eig > 0.0, "min eigenvalue of Q* = {min_eig:e}");
    Ok(())
}

/// 2. dQ*/dt (dual numbers along qdot = Gbar z) = (C* + C_k) + (C* + C_k)^T.
fn check_property2(robot: &Robot, inputs: &[f64], a: &[f64]) -> Result<(), TestCaseError> {
    let (nq, nz) = (robot.n_q(), robot.n_z());
    let qd = qdot(robot, inputs, a);
    let dual: Vec<Dual64> = inputs
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            if i < nq {
                Dual64::new(x, qd[i])
            } else {
                Dual64::from(x)
            }
        })
        .collect();
    let d = robot.eval.eval(ParamSet::Standard, &dual, a);
    let q_star_dot = DMatrix::from_row_iterator(nz, nz, d.q_star.iter().map(|x| x.eps));
    let out = robot.eval.eval(ParamSet::Standard, inputs, a);
    // The dual evaluation's values are the plain ones.
    for (x, y) in d.c_star.iter().zip(&out.c_star) {
        prop_assert!((x.re - y).abs() <= 1e-12 * y.abs().max(1.0));
    }
    let c = mat(&out.c_star, nz, nz) + mat(&out.c_k, nz, nz);
    let rhs = &c + c.transpose();
    let scale = max_abs(q_star_dot.iter())
        .max(max_abs(rhs.iter()))
        .max(max_abs(c.iter()));
    let err = max_abs((&q_star_dot - &rhs).iter());
    prop_assert!(
        err <= 1e-10 * scale,
        "dQ*/dt - (C* + C_k) - (C* + C_k)^T: max {err:e}, scale {scale:e}\n\
         dQ*/dt (dual) = {q_star_dot}\n(C* + C_k) + (C* + C_k)^T = {rhs}"
    );
    Ok(())
}

/// 3. Y_k a = Q* zd_dot + C* zd + D* - C_k e_z.
fn check_regressor(robot: &Robot, inputs: &[f64], a: &[f64]) -> Result<(), TestCaseError> {
    let nz = robot.n_z();
    let layout = robot.model.layout();
    let part = |start: usize| DVector::from_column_slice(&inputs[start..start + nz]);
    let (zd, zd_dot, e_z) = (part(layout.zd()), part(layout.zd_dot()), part(layout.e_z()));
    let out = robot.eval.eval(ParamSet::Standard, inputs, a);
    let p = robot.n_params();
    prop_assert_eq!(robot.eval.y_cols(ParamSet::Standard), p);
    let y = mat(&out.y_k, nz, p);
    let av = DVector::from_column_slice(a);
    let lhs = &y * &av;
    let (q, c, ck) = (
        mat(&out.q_star, nz, nz),
        mat(&out.c_star, nz, nz),
        mat(&out.c_k, nz, nz),
    );
    let d = DVector::from_column_slice(&out.d_star);
    let rhs = &q * &zd_dot + &c * &zd + &d - &ck * &e_z;
    // Scale: the largest row sum of absolute terms on either side.
    let scale = (0..nz)
        .map(|r| {
            let left: f64 = (0..p).map(|j| (y[(r, j)] * a[j]).abs()).sum();
            let right: f64 = (0..nz)
                .map(|j| {
                    (q[(r, j)] * zd_dot[j]).abs()
                        + (c[(r, j)] * zd[j]).abs()
                        + (ck[(r, j)] * e_z[j]).abs()
                })
                .sum::<f64>()
                + d[r].abs();
            left.max(right)
        })
        .fold(f64::MIN_POSITIVE, f64::max);
    let err = max_abs((&lhs - &rhs).iter());
    prop_assert!(
        err <= 1e-10 * scale,
        "Y_k a - (Q* zd_dot + C* zd + D* - C_k e_z): max {err:e}, scale {scale:e}\n\
         Y_k a = {lhs}\nmodel = {rhs}"
    );
    Ok(())
}

/// 4. Y_k a = Y_base (K a).
fn check_base(robot: &Robot, inputs: &[f64], a: &[f64]) -> Result<(), TestCaseError> {
    let nz = robot.n_z();
    let p = robot.n_params();
    let nb = robot.eval.y_cols(ParamSet::Base);
    prop_assert_eq!(robot.k.shape(), (nb, p));
    let y = mat(&robot.eval.eval(ParamSet::Standard, inputs, a).y_k, nz, p);
    let yb = mat(&robot.eval.eval(ParamSet::Base, inputs, a).y_k, nz, nb);
    let av = DVector::from_column_slice(a);
    let ab = &robot.k * &av;
    let (tau, tau_b) = (&y * &av, &yb * &ab);
    let scale = (0..nz)
        .map(|r| (0..p).map(|j| (y[(r, j)] * a[j]).abs()).sum::<f64>())
        .fold(f64::MIN_POSITIVE, f64::max);
    let err = max_abs((&tau - &tau_b).iter());
    prop_assert!(
        err <= 1e-9 * scale,
        "Y_k a - Y_base K a: max {err:e}, scale {scale:e}\nY_k a = {tau}\nY_base K a = {tau_b}"
    );
    Ok(())
}

/// 5. The rolling constraints hold for qdot = Gbar z.
fn check_rolling(robot: &Robot, inputs: &[f64]) -> Result<(), TestCaseError> {
    let a = &robot.model.param_values;
    let qd = qdot(robot, inputs, a);
    let theta = inputs[2];
    let (c, s) = (theta.cos(), theta.sin());
    // Root-frame platform velocity: (v_x, v_y) = Rot(Z, -theta) (xdot, ydot).
    let v = Vector3::new(c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], 0.0);
    let omega = qd[2];
    let phidot = [qd[3], qd[4]];
    let speed = max_abs(qd.iter()).max(1.0);
    let platform = &robot.model.mechanism.platform;
    let x = [v.x, v.y, omega, phidot[0], phidot[1]];
    for (k, row) in platform.constraint_rows.iter().enumerate() {
        let r: f64 = row.iter().zip(&x).map(|(a, b)| a * b).sum();
        prop_assert!(
            r.abs() <= 1e-12 * speed,
            "constraint row {k} = {r:e} at qdot = {qd}"
        );
    }
    // Independently, from the wheel geometry: the material point of wheel i at its contact
    // (centre c_i - r e_z) moves with v + omega e_z x c_i - r phidot_i (a_i x e_z).
    let ez = Vector3::z();
    let r = platform.radius;
    for (i, &rate) in phidot.iter().enumerate() {
        let contact =
            v + ez.cross(&platform.centres[i]) * omega - platform.axes[i].cross(&ez) * (r * rate);
        prop_assert!(
            contact.norm() <= 1e-12 * speed * r.max(1.0),
            "contact point of wheel {i} slips: velocity {contact:?} at qdot = {qd}"
        );
    }
    // The wheel and manipulator rows of Gbar are the identity.
    let nq = robot.n_q();
    for i in 3..nq {
        prop_assert_eq!(qd[i], inputs[nq + i - 3]);
    }
    Ok(())
}

proptest! {
    // A failing case is saved beside this file (tests/properties.proptest-regressions) and
    // replayed first on the next run.
    #![proptest_config(ProptestConfig {
        cases: CASES,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions"
        ))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn rtr_q_star_is_spd(u in unit(rtr().n_inputs()), pu in unit(rtr().n_params())) {
        let r = rtr();
        let inputs = r.inputs(&u);
        check_q_star_spd(r, &inputs, &r.model.param_values)?;
        check_q_star_spd(r, &inputs, &physical_params(&pu))?;
    }

    #[test]
    fn tiago_q_star_is_spd(u in unit(tiago().n_inputs()), pu in unit(tiago().n_params())) {
        let r = tiago();
        let inputs = r.inputs(&u);
        check_q_star_spd(r, &inputs, &r.model.param_values)?;
        check_q_star_spd(r, &inputs, &physical_params(&pu))?;
    }

    #[test]
    fn rtr_property2_by_dual_numbers(
        u in unit(rtr().n_inputs()),
        a in arbitrary_params(rtr().n_params()),
    ) {
        check_property2(rtr(), &rtr().inputs(&u), &a)?;
    }

    #[test]
    fn tiago_property2_by_dual_numbers(
        u in unit(tiago().n_inputs()),
        a in arbitrary_params(tiago().n_params()),
    ) {
        check_property2(tiago(), &tiago().inputs(&u), &a)?;
    }

    #[test]
    fn rtr_regressor_reproduces_the_model(
        u in unit(rtr().n_inputs()),
        a in arbitrary_params(rtr().n_params()),
    ) {
        check_regressor(rtr(), &rtr().inputs(&u), &a)?;
    }

    #[test]
    fn tiago_regressor_reproduces_the_model(
        u in unit(tiago().n_inputs()),
        a in arbitrary_params(tiago().n_params()),
    ) {
        check_regressor(tiago(), &tiago().inputs(&u), &a)?;
    }

    #[test]
    fn rtr_base_regressor_gives_the_same_torques(
        u in unit(rtr().n_inputs()),
        a in arbitrary_params(rtr().n_params()),
    ) {
        check_base(rtr(), &rtr().inputs(&u), &a)?;
    }

    #[test]
    fn tiago_base_regressor_gives_the_same_torques(
        u in unit(tiago().n_inputs()),
        a in arbitrary_params(tiago().n_params()),
    ) {
        check_base(tiago(), &tiago().inputs(&u), &a)?;
    }

    #[test]
    fn rtr_gbar_satisfies_rolling(u in unit(rtr().n_inputs())) {
        check_rolling(rtr(), &rtr().inputs(&u))?;
    }

    #[test]
    fn tiago_gbar_satisfies_rolling(u in unit(tiago().n_inputs())) {
        check_rolling(tiago(), &tiago().inputs(&u))?;
    }

    /// 6. The paper's normalization (r = 2, b = 1): v = phi1dot + phi2dot, w = phi1dot - phi2dot,
    /// with v the forward speed of the axle midpoint, computed in the world frame from
    /// qdot = Gbar z and the URDF's geometry (axle midpoint 0.3 m ahead of the chassis origin).
    #[test]
    fn rtr_wheel_kinematics_are_normalized(u in unit(rtr().n_inputs())) {
        let r = rtr();
        let inputs = r.inputs(&u);
        let qd = qdot(r, &inputs, &r.model.param_values);
        let theta = inputs[2];
        let (c, s) = (theta.cos(), theta.sin());
        let midpoint = 0.3;
        // World velocity of the midpoint: (xdot, ydot) + thetadot e_z x R(theta) (0.3, 0).
        let vm = [qd[0] - qd[2] * s * midpoint, qd[1] + qd[2] * c * midpoint];
        let forward = vm[0] * c + vm[1] * s;
        let lateral = -vm[0] * s + vm[1] * c;
        let (p1, p2) = (inputs[r.n_q()], inputs[r.n_q() + 1]);
        let tol = 1e-12 * 4.0;
        prop_assert!(
            (forward - (p1 + p2)).abs() <= tol,
            "v = {forward}, phi1dot + phi2dot = {}", p1 + p2
        );
        prop_assert!(
            (qd[2] - (p1 - p2)).abs() <= tol,
            "w = {}, phi1dot - phi2dot = {}", qd[2], p1 - p2
        );
        prop_assert!(lateral.abs() <= tol, "lateral speed of the axle midpoint {lateral}");
        let platform = &r.model.mechanism.platform;
        prop_assert!((platform.tracked_point - Vector3::new(midpoint, 0.0, 0.0)).norm() < 1e-15);
        prop_assert_eq!(platform.radius, 2.0);
        prop_assert!((platform.track - 2.0).abs() < 1e-15);
    }
}
