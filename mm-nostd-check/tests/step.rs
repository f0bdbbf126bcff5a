//! The no_std control steps give `B* u = Q* zd_dot + C* zd + D* - C_k e_z - kd e_z` (the model
//! identity `Y_k a = Q* zd_dot + C* zd + D* - C_k e_z`, in the base parameters).

use mm_nostd_check::{
    regressor_force, rtr_2_0_step, tiago_step, ParamSet, RobotModel, Rtr20, StepError, Tiago,
};

/// A deterministic pseudo-random sequence in [-1, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn fill<const K: usize>(&mut self) -> [f64; K] {
        core::array::from_fn(|_| self.next())
    }
}

/// `Q* zd_dot + C* zd + D* - C_k e_z - kd e_z` through the trait, in the standard parameters.
fn expected(
    m: &dyn RobotModel,
    q: &[f64],
    z: &[f64],
    zd: &[f64],
    zd_dot: &[f64],
    kd: f64,
) -> Vec<f64> {
    let d = m.dims();
    let nz = d.nz;
    let a = m.param_values(ParamSet::Standard).to_vec();
    let e_z: Vec<f64> = z.iter().zip(zd).map(|(a, b)| a - b).collect();
    let mut qs = vec![0.0; nz * nz];
    let mut cs = vec![0.0; nz * nz];
    let mut ck = vec![0.0; nz * nz];
    let mut ds = vec![0.0; nz];
    m.q_star(q, &a, &mut qs);
    m.c_star(q, z, &a, &mut cs);
    m.c_k(q, z, &a, &mut ck);
    m.d_star(q, &a, &mut ds);
    (0..nz)
        .map(|i| {
            let row = |mat: &[f64], v: &[f64]| (0..nz).map(|j| mat[i * nz + j] * v[j]).sum::<f64>();
            row(&qs, zd_dot) + row(&cs, zd) + ds[i] - row(&ck, &e_z) - kd * e_z[i]
        })
        .collect()
}

fn b_times(m: &dyn RobotModel, q: &[f64], u: &[f64]) -> Vec<f64> {
    let nz = m.dims().nz;
    let mut b = vec![0.0; nz * nz];
    m.b_star(q, &mut b);
    (0..nz)
        .map(|i| (0..nz).map(|j| b[i * nz + j] * u[j]).sum())
        .collect()
}

fn assert_close(what: &str, a: &[f64], b: &[f64]) {
    let scale = b.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * scale,
            "{what}[{i}]: {x} vs {y} (scale {scale})"
        );
    }
}

#[test]
fn rtr_2_0_step_is_the_computed_torque() {
    let mut r = Lcg(7);
    for _ in 0..10 {
        let q: [f64; Rtr20::N] = r.fill();
        let z: [f64; Rtr20::NZ] = r.fill();
        let zd: [f64; Rtr20::NZ] = r.fill();
        let zd_dot: [f64; Rtr20::NZ] = r.fill();
        let kd = 3.0;
        let mut u = [0.0; Rtr20::NZ];
        rtr_2_0_step(&q, &z, &zd, &zd_dot, &Rtr20::BASE_PARAM_VALUES, kd, &mut u).unwrap();
        let want = expected(&Rtr20, &q, &z, &zd, &zd_dot, kd);
        assert_close("rtr_2_0 B* u", &b_times(&Rtr20, &q, &u), &want);

        let mut e_z = [0.0; Rtr20::NZ];
        let mut scratch = [0.0; Rtr20::NZ * Rtr20::P_BASE];
        let mut tau = [0.0; Rtr20::NZ];
        let a = Rtr20::BASE_PARAM_VALUES;
        regressor_force(
            &Rtr20,
            &q,
            &z,
            &zd,
            &zd_dot,
            &a,
            kd,
            &mut e_z,
            &mut scratch,
            &mut tau,
        )
        .unwrap();
        assert_close("rtr_2_0 tau", &tau, &want);
    }
}

#[test]
fn tiago_step_is_the_computed_torque() {
    let mut r = Lcg(11);
    for _ in 0..5 {
        let q: [f64; Tiago::N] = r.fill();
        let z: [f64; Tiago::NZ] = r.fill();
        let zd: [f64; Tiago::NZ] = r.fill();
        let zd_dot: [f64; Tiago::NZ] = r.fill();
        let kd = 5.0;
        let mut u = [0.0; Tiago::NZ];
        tiago_step(&q, &z, &zd, &zd_dot, &Tiago::BASE_PARAM_VALUES, kd, &mut u).unwrap();
        let want = expected(&Tiago, &q, &z, &zd, &zd_dot, kd);
        assert_close("tiago B* u", &b_times(&Tiago, &q, &u), &want);
    }
    assert_eq!(Tiago::N, 15);
}

#[test]
fn short_buffers_are_an_error() {
    let q = [0.0; Rtr20::N];
    let z = [0.0; Rtr20::NZ];
    let mut e_z = [0.0; Rtr20::NZ];
    let mut scratch = [0.0; 1];
    let mut u = [0.0; Rtr20::NZ];
    assert_eq!(
        regressor_force(
            &Rtr20,
            &q,
            &z,
            &z,
            &z,
            &Rtr20::BASE_PARAM_VALUES,
            1.0,
            &mut e_z,
            &mut scratch,
            &mut u,
        ),
        Err(StepError::BufferTooShort)
    );
}
