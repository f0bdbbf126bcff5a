//! The code `robot_model!` emits equals the generator's evaluator, to 1e-12 relative, at random
//! states and random parameter vectors, for rtr_2_0 and a public 15-coordinate robot.

use crate::support::{root, Mecanum40, Omni30, Rtr20, RtrFriction, Tiago};
use mm_codegen::sampling::{random_inputs, SplitMix};
use mm_codegen::{load_model, ParamSet};
use mm_runtime::RobotModel;

fn close(what: &str, a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: length");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{what}: relative difference {worst:e}");
    worst
}

fn check<M: RobotModel>(model: &M, file: &str) {
    let reference = load_model(root().join(file)).unwrap();
    let d = model.dims();
    assert_eq!(d.n, reference.mechanism.n());
    assert_eq!(
        model.q_names(),
        reference
            .mechanism
            .coords
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    assert_eq!(
        model.param_values(ParamSet::Standard),
        reference.param_values.as_slice()
    );
    // The closed forms: the derivation's expressions, whatever form the code emits.
    let eval = reference.closed_evaluator();
    let layout = reference.layout();
    let mut rng = SplitMix::new(42);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let x = random_inputs(&reference.mechanism, layout, &mut rng);
        let a: Vec<f64> = (0..d.p).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let r = eval.eval(ParamSet::Standard, &x, &a);
        let rb = eval.eval(ParamSet::Base, &x, &a);
        let (q, rest) = x.split_at(d.n);
        let (z, rest) = rest.split_at(d.nz);
        let (zd, rest) = rest.split_at(d.nz);
        let (zd_dot, e_z) = rest.split_at(d.nz);
        let mut out = vec![0.0; d.n * d.nz];
        model.gbar(q, &mut out);
        worst = worst.max(close("Gbar", &out, &r.gbar));
        let mut out = vec![0.0; d.nz * d.nz];
        model.q_star(q, &a, &mut out);
        worst = worst.max(close("Q*", &out, &r.q_star));
        model.c_star(q, z, &a, &mut out);
        worst = worst.max(close("C*", &out, &r.c_star));
        let mut bs = vec![0.0; d.nz * d.nu];
        model.b_star(q, &mut bs);
        worst = worst.max(close("B*", &bs, &r.b_star));
        model.c_k(q, z, &a, &mut out);
        worst = worst.max(close("C_k", &out, &r.c_k));
        let mut out = vec![0.0; d.nz];
        model.d_star(q, &a, &mut out);
        worst = worst.max(close("D*", &out, &r.d_star));
        model.f_star(q, z, &a, &mut out);
        worst = worst.max(close("F*", &out, &r.f_star));
        let mut out = vec![0.0; d.nz * d.p];
        model.y_k(ParamSet::Standard, zd_dot, zd, e_z, z, q, &mut out);
        worst = worst.max(close("Y_k", &out, &r.y_k));
        let mut out = vec![0.0; d.nz * d.p_base];
        model.y_k(ParamSet::Base, zd_dot, zd, e_z, z, q, &mut out);
        worst = worst.max(close("Y_k base", &out, &rb.y_k));

        // The product forms: Y_k a and Y_k^T e_z, in both parameter sets, and B*.
        let a_base: Vec<f64> = (0..d.p_base).map(|_| rng.uniform(-2.0, 2.0)).collect();
        for (set, y, aa, np) in [
            (ParamSet::Standard, &r.y_k, &a, d.p),
            (ParamSet::Base, &rb.y_k, &a_base, d.p_base),
        ] {
            let (mut ya, mut yte, mut bs) =
                (vec![0.0; d.nz], vec![0.0; np], vec![0.0; d.nz * d.nu]);
            model.control_terms(set, q, z, zd, zd_dot, e_z, aa, &mut ya, &mut yte, &mut bs);
            let ya_ref: Vec<f64> = (0..d.nz)
                .map(|i| (0..np).map(|j| y[i * np + j] * aa[j]).sum())
                .collect();
            let yte_ref: Vec<f64> = (0..np)
                .map(|j| (0..d.nz).map(|i| y[i * np + j] * e_z[i]).sum())
                .collect();
            worst = worst.max(close("Y_k a", &ya, &ya_ref));
            worst = worst.max(close("Y_k^T e_z", &yte, &yte_ref));
            worst = worst.max(close("B* (control terms)", &bs, &r.b_star));
        }

        // The plant: Q* zdot = B* u - C* z - D* - F*, at parameters near the description's (so that
        // Q* is positive definite).
        let ap: Vec<f64> = reference
            .param_values
            .iter()
            .map(|v| v * rng.uniform(0.8, 1.2))
            .collect();
        let u: Vec<f64> = (0..d.nu).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let rp = eval.eval(ParamSet::Standard, &x, &ap);
        let qm = mm_runtime::nalgebra::DMatrix::from_row_slice(d.nz, d.nz, &rp.q_star);
        let rhs: Vec<f64> = (0..d.nz)
            .map(|i| {
                (0..d.nu)
                    .map(|j| rp.b_star[i * d.nu + j] * u[j])
                    .sum::<f64>()
                    - (0..d.nz)
                        .map(|j| rp.c_star[i * d.nz + j] * z[j])
                        .sum::<f64>()
                    - rp.d_star[i]
                    - rp.f_star[i]
            })
            .collect();
        let sol = qm
            .lu()
            .solve(&mm_runtime::nalgebra::DVector::from_column_slice(&rhs))
            .expect("Q* is regular");
        let mut zdot = vec![0.0; d.nz];
        model.plant_terms(q, z, &ap, &u, &mut zdot);
        worst = worst.max(close("zdot (plant)", &zdot, sol.as_slice()));
    }
    eprintln!("{file}: worst relative difference {worst:e}");
}

#[test]
fn rtr_2_0_emitted_equals_evaluator() {
    check(&Rtr20, "robots/rtr_2_0.urdf");
}

#[test]
fn rtr_2_0_with_friction_and_armature_emitted_equals_evaluator() {
    check(&RtrFriction, "robots/rtr_2_0_friction.json");
}

#[test]
fn omni_3_0_emitted_equals_evaluator() {
    check(&Omni30, "robots/omni_3_0.json");
    let p = Omni30.platform();
    assert_eq!(p.kind, mm_runtime::PlatformKind::Omnidirectional);
    assert_eq!(Omni30.dims().layout, mm_runtime::Layout::of(p.kind, 3));
}

// omni_3_0 with its wheels named in another order by the macro's override.
mm_macros::robot_model!(
    "robots/omni_3_0.json",
    name = Omni30Reordered,
    drive_wheels = ["wheel_c_joint", "wheel_a_joint", "wheel_b_joint"]
);

#[test]
fn the_macro_names_a_three_wheel_platforms_wheels() {
    // eta follows the override's order; the platform's geometry permutes with it.
    assert_eq!(
        Omni30Reordered::Z_NAMES[..3],
        ["wheel_c_joint", "wheel_a_joint", "wheel_b_joint"]
    );
    let (a, b) = (Omni30.platform(), Omni30Reordered.platform());
    assert_eq!(b.velocity_map[0], a.velocity_map[2]);
    assert_eq!(b.velocity_map[1], a.velocity_map[0]);
    assert_eq!(b.tracked_point, a.tracked_point);
}

#[test]
fn mecanum_4_0_emitted_equals_evaluator() {
    // Over-actuated: four wheel torques, three wheel rates in z; B* is 6 x 7.
    check(&Mecanum40, "robots/mecanum_4_0.json");
    let d = Mecanum40.dims();
    assert_eq!((d.n, d.nz, d.nu), (10, 6, 7));
    assert_eq!(
        d.layout,
        mm_runtime::Layout::driven(mm_runtime::PlatformKind::Omnidirectional, 4, 3)
    );
    assert_eq!(Mecanum40.u_names()[3], "wheel_rr_joint");
    assert!(!Mecanum40.z_names().contains(&"wheel_rr_joint"));
    assert_eq!(Mecanum40.effort_limits().len(), 7);
}

/// The roller model against the textbook inverse kinematics of the two wheel layouts (an
/// independent statement of the same physics): `phidot = J (v_x, v_y, omega)` in the root
/// frame, so the emitted velocity map (eta per column) must invert J's rows of the wheels of
/// eta, and a fourth wheel's row of Gbar must be its row of J through that inverse.
#[test]
fn the_roller_model_is_the_textbook_wheel_kinematics() {
    let check = |j: &[[f64; 3]], vmap: &[[f64; 3]; 3]| {
        for (r, row) in j.iter().enumerate().take(3) {
            for (c, col) in vmap.iter().enumerate() {
                let v: f64 = (0..3).map(|k| row[k] * col[k]).sum();
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-12, "J V [{r}][{c}] = {v}");
            }
        }
    };
    // Mecanum, X pattern (the usual four-wheel layout, e.g. Taheri et al. 2015): wheels at
    // (+-l_x, +-l_y) with axes along +y, r phidot = v_x -+ v_y -+ (l_x + l_y) omega:
    // fl (-, -), fr (+, +), rl (+, -), rr (-, +).
    let (lx, ly, r) = (0.3, 0.25, 0.1);
    let l = lx + ly;
    let j = [
        [1.0 / r, -1.0 / r, -l / r],
        [1.0 / r, 1.0 / r, l / r],
        [1.0 / r, 1.0 / r, -l / r],
        [1.0 / r, -1.0 / r, l / r],
    ];
    let p = Mecanum40.platform();
    assert_eq!(p.radius, r);
    check(&j, &p.velocity_map);
    let mut g = vec![0.0; Mecanum40::N * Mecanum40::NZ];
    Mecanum40.gbar(&[0.0; Mecanum40::N], &mut g);
    for (k, col) in p.velocity_map.iter().enumerate() {
        let want: f64 = (0..3).map(|i| j[3][i] * col[i]).sum();
        let got = g[6 * Mecanum40::NZ + k];
        assert!(
            (got - want).abs() < 1e-12,
            "rr rate per eta_{k}: {got} vs {want}"
        );
    }
    // Three omni wheels 120 degrees apart at radius L, each axis pointing radially out (so the
    // wheel rolls along -tangent): r phidot_i = sin(a_i) v_x - cos(a_i) v_y - L omega.
    let (big_l, r) = (0.4, 0.1);
    let j: Vec<[f64; 3]> = (0..3)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
            [a.sin() / r, -a.cos() / r, -big_l / r]
        })
        .collect();
    check(&j, &Omni30.platform().velocity_map);
}

#[test]
fn tiago_emitted_equals_evaluator() {
    check(&Tiago, "robots/tiago_no_hand.urdf");
}

#[test]
fn static_api_matches_trait() {
    use mm_runtime::nalgebra::SVector;
    let q = SVector::<f64, 8>::from_fn(|i, _| 0.1 * i as f64);
    let a = SVector::<f64, 60>::from_column_slice(&Rtr20::PARAM_VALUES);
    let qs = Rtr20::q_star(&q, &a);
    let mut out = [0.0; 25];
    Rtr20.q_star(q.as_slice(), a.as_slice(), &mut out);
    for r in 0..5 {
        for c in 0..5 {
            assert_eq!(qs[(r, c)], out[r * 5 + c]);
        }
    }
    assert_eq!(Rtr20::N, 8);
    assert_eq!(Rtr20::NZ, 5);
    assert_eq!(Tiago::N, 15);
}

/// The fused `step_terms` (and `step_terms_base`) equal the separate functions exactly, at
/// random states and parameters, and overwrite every entry of a reused output buffer.
macro_rules! fused_equals_separate {
    ($test:ident, $ty:ident, $file:expr) => {
        #[test]
        fn $test() {
            use mm_runtime::nalgebra::SVector;
            const N: usize = $ty::N;
            const NZ: usize = $ty::NZ;
            const NU: usize = $ty::NU;
            const P: usize = $ty::P;
            let reference = load_model(root().join($file)).unwrap();
            let layout = reference.layout();
            let mut rng = SplitMix::new(7);
            let mut terms = mm_runtime::StepTerms::<N, NZ, NU, P>::default();
            let mut terms_base = mm_runtime::StepTerms::<N, NZ, NU, { $ty::P_BASE }>::default();
            for _ in 0..10 {
                let x = random_inputs(&reference.mechanism, layout, &mut rng);
                let q = SVector::<f64, N>::from_column_slice(&x[..N]);
                let z = SVector::<f64, NZ>::from_column_slice(&x[N..N + NZ]);
                let zd = SVector::<f64, NZ>::from_column_slice(&x[N + NZ..N + 2 * NZ]);
                let zd_dot = SVector::<f64, NZ>::from_column_slice(&x[N + 2 * NZ..N + 3 * NZ]);
                let e_z = SVector::<f64, NZ>::from_column_slice(&x[N + 3 * NZ..N + 4 * NZ]);
                let a = SVector::<f64, P>::from_fn(|_, _| rng.uniform(-2.0, 2.0));
                // A reused buffer holding garbage: every entry must be overwritten.
                terms.gbar.fill(f64::NAN);
                terms.q_star.fill(f64::NAN);
                terms.c_star.fill(f64::NAN);
                terms.d_star.fill(f64::NAN);
                terms.b_star.fill(f64::NAN);
                terms.y_k.fill(f64::NAN);
                terms_base.y_k.fill(f64::NAN);
                let (qa, za, zda) = (&q.data.0[0], &z.data.0[0], &zd.data.0[0]);
                let (zdda, eza) = (&zd_dot.data.0[0], &e_z.data.0[0]);
                $ty::step_terms_into(qa, za, zda, zdda, eza, &a.data.0[0], &mut terms);
                assert_eq!(terms.gbar, $ty::gbar(&q));
                assert_eq!(terms.q_star, $ty::q_star(&q, &a));
                assert_eq!(terms.c_star, $ty::c_star(&q, &z, &a));
                assert_eq!(terms.d_star, $ty::d_star(&q, &a));
                assert_eq!(terms.b_star, $ty::b_star(&q));
                assert_eq!(terms.y_k, $ty::y_k(&zd_dot, &zd, &e_z, &z, &q));
                assert_eq!(terms, $ty::step_terms(&q, &z, &zd, &zd_dot, &e_z, &a));
                $ty::step_terms_base_into(qa, za, zda, zdda, eza, &a.data.0[0], &mut terms_base);
                assert_eq!(terms_base.y_k, $ty::y_k_base(&zd_dot, &zd, &e_z, &z, &q));
                assert_eq!(terms_base.q_star, terms.q_star);
                // The `_into` API overwrites a garbage buffer too (structural zeros included).
                let mut out = [f64::NAN; NZ * P];
                $ty::y_k_into(zdda, zda, eza, za, qa, &mut out);
                assert!(out.iter().all(|v| v.is_finite()));
            }
        }
    };
}

fused_equals_separate!(
    rtr_2_0_fused_step_equals_separate_functions,
    Rtr20,
    "robots/rtr_2_0.urdf"
);
fused_equals_separate!(
    tiago_fused_step_equals_separate_functions,
    Tiago,
    "robots/tiago_no_hand.urdf"
);
