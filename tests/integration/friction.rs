//! Friction and actuator terms: the model against a hand derivation, identification of the
//! friction parameters with the inertial ones (`mm identify --friction`), and the adaptive law
//! adapting them on a plant that has them.
//!
//! The hand derivation for rtr_2_0 (B* = I, so the joint rates are z): the armature adds
//! diag(I_a) to Q*, and F*(z)_j = f_v,j z_j + f_c,j tanh(z_j / v_s) + f_o,j; the plant is
//! Q* zdot = u - C* z - D* - F*.

use crate::identify::{assert_recovered, rtr_csv_of};
use crate::support::{mm, scratch, Rtr20, RtrFriction};
use mm_codegen::Evaluator;
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::sim::{RunControl, SimOptions};
use mm_runtime::study::{run_spec, CircleStudy, RunSpec};
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ActuatorTerm, ParamSet, RobotModel};
use mm_tool::identify::{identify, parse_csv, Method};
use nalgebra::{DMatrix, DVector};
use std::path::Path;

/// The description's value of each actuator term per entry of z of rtr_2_0_friction.json:
/// (f_v, f_c, f_o, I_a).
fn rtr_friction_values() -> Vec<[f64; 4]> {
    let d = RtrFriction.dims();
    let a = RtrFriction.param_values(ParamSet::Standard);
    let first = d.p - RtrFriction.actuator_params().len();
    let mut v = vec![[0.0; 4]; d.nz];
    for (k, ap) in RtrFriction.actuator_params().iter().enumerate() {
        let slot = match ap.term {
            ActuatorTerm::Viscous => 0,
            ActuatorTerm::Coulomb => 1,
            ActuatorTerm::Offset => 2,
            ActuatorTerm::Armature => 3,
        };
        v[ap.u][slot] = a[first + k];
    }
    v
}

#[test]
fn friction_terms_are_off_by_default_and_named_after_the_joints() {
    assert!(Rtr20.actuator_params().is_empty());
    assert_eq!(Rtr20.dims().p, 60);
    let d = RtrFriction.dims();
    assert_eq!(d.p, 60 + 4 * 5);
    assert_eq!(RtrFriction::COULOMB_VELOCITY, 0.05);
    let names = RtrFriction.param_names(ParamSet::Standard);
    assert_eq!(
        &names[60..64],
        [
            "wheel_right_joint.fv",
            "wheel_right_joint.fc",
            "wheel_right_joint.fo",
            "wheel_right_joint.Ia"
        ]
    );
    // The values of rtr_2_0_friction.json.
    let v = rtr_friction_values();
    assert_eq!(v[0], [2.0, 4.0, 0.5, 0.4]);
    assert_eq!(v[3], [8.0, 5.0, -2.0, 1.5]);
    // The inertial parameters are rtr_2_0's.
    assert_eq!(
        &RtrFriction.param_values(ParamSet::Standard)[..60],
        Rtr20.param_values(ParamSet::Standard)
    );
}

#[test]
fn the_model_adds_the_hand_derived_armature_and_friction() {
    let d = RtrFriction.dims();
    let a = RtrFriction.param_values(ParamSet::Standard).to_vec();
    let v = rtr_friction_values();
    let v_s = RtrFriction::COULOMB_VELOCITY;
    let mut rng = mm_runtime::sim::Gaussian::new(5);
    for _ in 0..10 {
        let q: Vec<f64> = (0..d.n).map(|_| rng.gaussian()).collect();
        let z: Vec<f64> = (0..d.nz).map(|_| 0.2 * rng.gaussian()).collect();
        let u: Vec<f64> = (0..d.nz).map(|_| 10.0 * rng.gaussian()).collect();
        let (mut qf, mut q0) = (vec![0.0; d.nz * d.nz], vec![0.0; d.nz * d.nz]);
        RtrFriction.q_star(&q, &a, &mut qf);
        Rtr20.q_star(&q, &a[..60], &mut q0);
        for r in 0..d.nz {
            for c in 0..d.nz {
                let arm = if r == c { v[r][3] } else { 0.0 };
                let diff = qf[r * d.nz + c] - q0[r * d.nz + c];
                assert!((diff - arm).abs() < 1e-12, "Q*[{r},{c}]: {diff} vs {arm}");
            }
        }
        let mut f = vec![0.0; d.nz];
        RtrFriction.f_star(&q, &z, &a, &mut f);
        let hand: Vec<f64> = (0..d.nz)
            .map(|j| v[j][0] * z[j] + v[j][1] * (z[j] / v_s).tanh() + v[j][2])
            .collect();
        for j in 0..d.nz {
            assert!(
                (f[j] - hand[j]).abs() < 1e-12,
                "F*[{j}]: {} vs {}",
                f[j],
                hand[j]
            );
        }
        // The rtr_2_0 model has no friction.
        Rtr20.f_star(&q, &z, &a[..60], &mut f);
        assert!(f.iter().all(|x| *x == 0.0));
        // The plant: Q* zdot = u - C* z - D* - F*.
        let (mut c, mut g) = (vec![0.0; d.nz * d.nz], vec![0.0; d.nz]);
        RtrFriction.c_star(&q, &z, &a, &mut c);
        RtrFriction.d_star(&q, &a, &mut g);
        let rhs: Vec<f64> = (0..d.nz)
            .map(|i| u[i] - (0..d.nz).map(|k| c[i * d.nz + k] * z[k]).sum::<f64>() - g[i] - hand[i])
            .collect();
        let expect = DMatrix::from_row_slice(d.nz, d.nz, &qf)
            .lu()
            .solve(&DVector::from_vec(rhs))
            .unwrap();
        let mut zdot = vec![0.0; d.nz];
        RtrFriction.plant_terms(&q, &z, &a, &u, &mut zdot);
        for j in 0..d.nz {
            assert!(
                (zdot[j] - expect[j]).abs() < 1e-10 * expect[j].abs().max(1.0),
                "zdot[{j}]"
            );
        }
        // The regressor at zd = z, e_z = 0 gives the inverse dynamics with friction.
        let zdd: Vec<f64> = (0..d.nz).map(|_| rng.gaussian()).collect();
        let mut y = vec![0.0; d.nz * d.p];
        RtrFriction.y_k(ParamSet::Standard, &zdd, &z, &[0.0; 5], &z, &q, &mut y);
        for i in 0..d.nz {
            let ya: f64 = (0..d.p).map(|k| y[i * d.p + k] * a[k]).sum();
            let direct: f64 = (0..d.nz).map(|k| qf[i * d.nz + k] * zdd[k]).sum::<f64>()
                + (0..d.nz).map(|k| c[i * d.nz + k] * z[k]).sum::<f64>()
                + g[i]
                + hand[i];
            assert!(
                (ya - direct).abs() < 1e-10 * direct.abs().max(1.0),
                "Y_k a [{i}]"
            );
        }
    }
}

/// rtr_2_0 with the friction and armature values of rtr_2_0_friction.json and the Coulomb term
/// as sign(v) (what `mm identify robots/rtr_2_0.urdf --friction ...` models), evaluated.
fn rtr_sign_friction() -> Evaluator {
    let mut desc = mm_codegen::load_description("robots/rtr_2_0_friction.json").unwrap();
    desc.options.actuation.coulomb_velocity = 0.0;
    let mech = mm_codegen::mechanism::build(&desc).unwrap();
    mm_codegen::Model::build(mech).evaluator()
}

/// Noise-free data of the robot with friction (sign Coulomb): the model, its base parameters and
/// the CSV.
fn noise_free_friction_data() -> (Evaluator, Vec<f64>, String) {
    let truth = rtr_sign_friction();
    let a = truth.param_values(ParamSet::Base).to_vec();
    let csv = rtr_csv_of(&truth, &a, 4000, 200.0, 0.0, true, 1);
    (truth, a, csv)
}

/// Noise-free data of the robot with friction: the inertial and the friction base parameters
/// come back to 1e-8.
#[test]
fn friction_and_armature_are_identified_with_the_inertial_parameters() {
    let (truth, _, csv) = noise_free_friction_data();
    let path = Path::new("friction.csv");
    let r = identify(
        &truth,
        parse_csv(&csv, path, &truth).unwrap(),
        Method::Ols,
        None,
        path,
    )
    .unwrap();
    assert_eq!(r.rank, truth.dims().p_base, "{:?}", r.identifiable);
    let friction_names: Vec<&String> = r
        .base_names
        .iter()
        .filter(|n| n.ends_with(".fv") || n.ends_with(".fc") || n.ends_with(".fo"))
        .collect();
    assert_eq!(friction_names.len(), 15, "{friction_names:?}");
    assert_recovered(&r, 1e-8, 1e-3, "identified");
}

/// `mm identify --friction` on rtr_2_0.urdf (whose friction values are 0) with the data of the
/// robot with friction: the base parameters to 1e-8; the identified description (with its
/// actuators block) loads and reproduces the torques.
#[test]
fn mm_identify_friction_writes_and_validates_a_description() {
    let (truth, a, csv) = noise_free_friction_data();
    let dir = scratch("identify_friction");
    let data = dir.join("friction.csv");
    std::fs::write(&data, &csv).unwrap();
    let out = dir.join("identified.json");
    let cli = |extra: &[&str]| {
        let mut args = vec![
            "identify",
            "robots/rtr_2_0.urdf",
            "--friction",
            "viscous,coulomb,offset,armature",
            "--data",
            data.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        mm(&args)
    };
    let res = cli(&[]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    let names: Vec<&str> = v["base_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(names, truth.param_names(ParamSet::Base));
    for (i, name) in names.iter().enumerate() {
        let x = v["base_identified"][i].as_f64().unwrap();
        assert!(
            (x - a[i]).abs() <= 1e-8 * a[i].abs().max(1e-3),
            "{name}: identified {x}, true {}",
            a[i]
        );
    }
    for e in v["rmse_identified"].as_array().unwrap() {
        assert!(e.as_f64().unwrap() < 1e-8, "{e}");
    }
    // A wheel's armature and its link's inertia about the axle are one base parameter: the
    // least-squares standard estimate nearest the description (armature 0) splits the
    // difference into an impossible wheel, which -o refuses; the consistent method does not.
    let res = cli(&["-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        !res.status.success() && err.contains("body 'wheel_"),
        "{err}"
    );
    assert!(err.contains("use --method consistent"), "{err}");
    // Identified without the terms (`--friction none`) from a description that has them, the
    // description written has no actuators block (no term comes back unfitted).
    let res = mm(&[
        "identify",
        "robots/rtr_2_0_friction.json",
        "--friction",
        "none",
        "--data",
        data.to_str().unwrap(),
        "--method",
        "consistent",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let desc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(desc.get("actuators").is_none(), "{desc}");
    let res = cli(&["--method", "consistent", "-o", out.to_str().unwrap()]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    // The identified description carries the terms and values, loads, and has the truth's base
    // parameters (to 1e-4: the consistent fit's small pull towards the description's values,
    // zero friction here, biases it slightly).
    let desc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(
        desc["actuators"]["terms"],
        serde_json::json!(["viscous", "coulomb", "offset", "armature"])
    );
    let theta2 = &desc["actuators"]["joints"]["theta2"];
    assert!(
        (theta2["damping"].as_f64().unwrap() - 8.0).abs() < 8e-4,
        "{theta2}"
    );
    assert!(
        (theta2["friction"].as_f64().unwrap() - 5.0).abs() < 5e-4,
        "{theta2}"
    );
    let identified = mm_codegen::load_model(&out).unwrap();
    assert_eq!(identified.mechanism.actuation.terms.names().len(), 4);
    let base = identified.base_param_values();
    for (i, (x, y)) in base.iter().zip(&a).enumerate() {
        assert!(
            (x - y).abs() <= 1e-4 * y.abs().max(1e-2),
            "{}: {x} vs {y}",
            names[i]
        );
    }
    // --validate takes the terms from the identified description.
    let res = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--validate",
        out.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    for e in v["rmse_identified"].as_array().unwrap() {
        assert!(e.as_f64().unwrap() < 1e-3, "{e}");
    }
    // An unknown term is refused, naming it.
    let res = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--friction",
        "viscous,stiction",
        "--data",
        data.to_str().unwrap(),
    ]);
    assert!(!res.status.success());
    assert!(
        String::from_utf8_lossy(&res.stderr).contains("unknown friction term 'stiction'"),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
}

/// With noise on the torques the truth lies within 3 deviations for at least 95 % of the base
/// parameters; the consistent method's friction and armature values are non-negative (by its
/// parameterization) and within 5 % of the truth for the viscous and Coulomb terms (each its
/// own base parameter here).
#[test]
fn noisy_friction_data_within_three_deviations_and_consistent_values_non_negative() {
    let truth = rtr_sign_friction();
    let a = truth.param_values(ParamSet::Base).to_vec();
    let csv = rtr_csv_of(&truth, &a, 4000, 200.0, 0.5, true, 7);
    let path = Path::new("friction.csv");
    let fit = |m| {
        identify(
            &truth,
            parse_csv(&csv, path, &truth).unwrap(),
            m,
            None,
            path,
        )
    };
    let r = fit(Method::Ols).unwrap();
    let inside = (0..a.len())
        .filter(|&i| (r.base_identified[i] - a[i]).abs() <= 3.0 * r.base_std[i])
        .count();
    assert!(
        inside as f64 >= 0.95 * a.len() as f64,
        "{inside} of {}",
        a.len()
    );
    let c = fit(Method::Consistent).unwrap();
    let std = c.standard_identified.unwrap();
    let first = std.len() - truth.actuator_params().len();
    let a_std = truth.param_values(ParamSet::Standard);
    for (k, ap) in truth.actuator_params().iter().enumerate() {
        if ap.term.non_negative() {
            assert!(std[first + k] >= 0.0, "{ap:?}: {}", std[first + k]);
        }
        if matches!(ap.term, ActuatorTerm::Viscous | ActuatorTerm::Coulomb) {
            let (x, y) = (std[first + k], a_std[first + k]);
            assert!(
                (x - y).abs() <= 0.05 * y,
                "{ap:?}: consistent {x}, true {y}"
            );
        }
    }
    assert!(c.min_pseudo_inertia_eigenvalue.unwrap() >= 0.0);
    for e in &c.rmse_identified {
        assert!(*e < 0.6, "{e}");
    }
}

/// The adaptive law of Theorem 1 on the plant with friction and armature, its estimates of them
/// started at 0: the errors converge, the friction estimates move, and the same law with the
/// estimates frozen at their wrong start (a Gamma of 1e30) keeps a larger error.
#[test]
fn the_adaptive_law_adapts_friction_and_armature() {
    let d = RtrFriction.dims();
    let a_true = RtrFriction.param_values(ParamSet::Standard).to_vec();
    let first = d.p - RtrFriction.actuator_params().len();
    let mut a_start = a_true.clone();
    for x in &mut a_start[first..] {
        *x = 0.0;
    }
    let k = DMatrix::from_row_slice(d.p_base, d.p, RtrFriction.base_map());
    let a_hat0: Vec<f64> = (&k * DVector::from_vec(a_start)).iter().copied().collect();
    let run = |gamma_scale: f64| {
        let mut study = CircleStudy::paper();
        study.sim = SimOptions {
            t_end: 30.0,
            integrator: Integrator::Rk4 { dt: 1e-3 },
            control_rate: Some(1000.0),
            log_interval: 0.01,
        };
        study.a_true = Some(a_true.clone());
        study.a_hat0 = Some(a_hat0.clone());
        study.gamma *= gamma_scale;
        run_spec(
            &RtrFriction,
            &Circle::default(),
            &paper_arm(),
            &study,
            &RunSpec::of(Algorithm::Adaptive),
            &RunControl::default(),
            &mut |_| {},
        )
        .unwrap()
    };
    let tail_error = |log: &mm_runtime::sim::RunLog| {
        let n = log.samples.len();
        log.samples[n - n / 10..]
            .iter()
            .flat_map(|s| s.platform_error.iter().chain(&s.arm_error))
            .fold(0.0f64, |m, e| m.max(e.abs()))
    };
    let adaptive = run(1.0);
    let frozen = run(1e30);
    let (ea, ef) = (tail_error(&adaptive), tail_error(&frozen));
    let peak = |log: &mm_runtime::sim::RunLog| {
        log.samples
            .iter()
            .flat_map(|s| s.u.iter().map(|u| u.abs()))
            .fold(0.0, f64::max)
    };
    let table = format!(
        "| a_hat | max error, last 10 % [m or rad] | peak \\|u\\| [N m or N] |\n| --- | ---: | ---: |\n| adapted (Gamma = 1) | {ea:.2e} | {:.1} |\n| frozen at zero friction (Gamma = 1e30) | {ef:.2e} | {:.1} |\n",
        peak(&adaptive),
        peak(&frozen)
    );
    eprintln!("{table}");
    crate::readme_results::check_block("friction", &table);
    assert!(ea < 1e-2, "adaptive: {ea}");
    assert!(ef > 3.0 * ea, "frozen {ef} vs adaptive {ea}");
    let names = RtrFriction.param_names(ParamSet::Base);
    let last = adaptive.samples.last().unwrap();
    let moved = names
        .iter()
        .zip(last.a_hat.iter().zip(&a_hat0))
        .filter(|(n, (x, y))| n.ends_with(".fv") && (*x - *y).abs() > 1e-3)
        .count();
    assert!(moved >= 3, "viscous estimates that moved: {moved}");
}

/// A URDF's `<dynamics>` values are checked where the model uses them: NaN friction on a joint
/// whose Coulomb term is on is an error naming the joint; with the terms off (the default) the
/// values are ignored, with a warning that says so.
#[test]
fn dynamics_values_are_checked_where_used_and_ignored_values_are_reported() {
    let dir = scratch("friction_nan");
    let urdf = std::fs::read_to_string("tests/fixtures/errors/valid_base.urdf")
        .unwrap()
        .replace(
            "<axis xyz=\"0 0 1\"/>",
            "<axis xyz=\"0 0 1\"/>\n    <dynamics damping=\"0.5\" friction=\"nan\"/>",
        );
    assert!(urdf.contains("friction=\"nan\""));
    std::fs::write(dir.join("base.urdf"), &urdf).unwrap();
    std::fs::write(
        dir.join("robot.json"),
        r#"{ "urdf": "base.urdf", "actuators": { "terms": ["viscous", "coulomb"] } }"#,
    )
    .unwrap();
    let err = mm_codegen::load_model(dir.join("robot.json"))
        .err()
        .expect("NaN friction is refused")
        .to_string();
    assert!(
        err.contains(
            "joint 'arm_joint': friction = NaN: must be a finite number >= 0 (the coulomb term)"
        ),
        "{err}"
    );
    // Terms off: the URDF loads; the values are reported as ignored.
    let model = mm_codegen::load_model(dir.join("base.urdf")).unwrap();
    assert!(model.mechanism.actuator_params().is_empty());
    assert!(
        model
            .mechanism
            .warnings
            .iter()
            .any(|w| w.contains("are ignored") && w.contains("arm_joint")),
        "{:?}",
        model.mechanism.warnings
    );
}

/// The generator's Coulomb shape (its evaluator's) and the runtime's (the emitted code's) are
/// one function: equal at rates around 0, for sign and for tanh.
#[test]
fn the_generator_and_the_runtime_share_the_coulomb_shape() {
    for v_s in [0.0, 1e-3, 0.05, 2.0] {
        for v in [-3.0, -0.05, -1e-9, 0.0, 1e-9, 0.02, 0.05, 10.0] {
            let (a, b) = (
                mm_codegen::coulomb_value(v, v_s),
                mm_runtime::math::coulomb(v, v_s),
            );
            assert!((a - b).abs() <= 1e-15, "v = {v}, v_s = {v_s}: {a} vs {b}");
        }
    }
    assert_eq!(mm_runtime::math::coulomb(0.0, 0.0), 0.0);
    assert_eq!(mm_runtime::math::coulomb(-2.0, 0.0), -1.0);
}

/// `mm simulate scenarios/friction_circle.toml`: on the plant with every friction and actuator
/// term, the adaptive law (a_hat(0) = 0.6 a, friction included) settles on the circle and the
/// exact linearization tracks it to round-off.
#[test]
fn the_friction_scenario_runs_and_tracks() {
    let res = mm(&["simulate", "--quiet", "scenarios/friction_circle.toml"]);
    let out = String::from_utf8_lossy(&res.stdout);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let rows = crate::support::summary_rows(&out);
    let worst = |run: &str| -> f64 {
        let (_, v) = rows
            .iter()
            .find(|(n, _)| n == run)
            .unwrap_or_else(|| panic!("no row {run}: {out}"));
        // t_end, |e_x|, |e_y|, |e_theta|, max|e_arm|, max|u|
        v[1..5].iter().fold(0.0, |m: f64, x| m.max(*x))
    };
    assert!(worst("adaptive") < 1e-2, "{out}");
    assert!(worst("exact_linearization") < 1e-10, "{out}");
}
