//! `mm identify` on data made from known parameters: rtr_2_0 with the platform and the arm
//! moving (multi-sine joint motions, the wheels' rates varying), torques from the model's own
//! inverse dynamics with the description's parameters. Without noise the base parameters come
//! back to 1e-8; with noise on the torques the truth lies within 3 standard deviations for at
//! least 95 % of them; from positions alone (filtered derivatives) the torques still fit; bad
//! data is refused with the file, line and column.

use crate::support::{mm, rtr_scenario, scratch, Rtr20};
use mm_runtime::{ParamSet, RobotModel};
use mm_tool::identify::{identify, parse_csv, Method};
use nalgebra::{DMatrix, DVector};
use std::path::Path;

/// Joint motions: (centre, amplitudes, base frequency in Hz) per entry of z; the wheels' entries
/// are their angles.
const MOTION: [(f64, [f64; 2], f64); 5] = [
    (0.0, [3.0, 1.0], 0.11),
    (0.0, [2.5, 1.5], 0.13),
    (1.5, [0.8, 0.4], 0.17),
    (0.8, [0.3, 0.15], 0.21),
    (1.5, [0.9, 0.5], 0.23),
];

/// Position, rate and acceleration of entry i at t.
fn motion(i: usize, t: f64) -> (f64, f64, f64) {
    let (c, a, f) = MOTION[i];
    let w = 2.0 * std::f64::consts::PI * f;
    let (w1, w2) = (w, 2.7 * w);
    let drift = if i < 2 { 2.0 * t } else { 0.0 };
    (
        c + drift + a[0] * (w1 * t).sin() + a[1] * (w2 * t + 0.5).sin(),
        if i < 2 { 2.0 } else { 0.0 }
            + a[0] * w1 * (w1 * t).cos()
            + a[1] * w2 * (w2 * t + 0.5).cos(),
        -a[0] * w1 * w1 * (w1 * t).sin() - a[1] * w2 * w2 * (w2 * t + 0.5).sin(),
    )
}

/// The data as CSV: `samples` at `rate` Hz, torques from the description's parameters plus
/// Gaussian noise of `noise` N m; with `derivatives`, the qd and qdd columns too.
fn rtr_csv(samples: usize, rate: f64, noise: f64, derivatives: bool, seed: u64) -> String {
    rtr_csv_of(
        &Rtr20,
        Rtr20.param_values(ParamSet::Base),
        samples,
        rate,
        noise,
        derivatives,
        seed,
    )
}

/// [`rtr_csv`] for any model of rtr_2_0 (with or without friction terms) with the torques of
/// its base parameters `a`.
pub(crate) fn rtr_csv_of<M: RobotModel + ?Sized>(
    model: &M,
    a: &[f64],
    samples: usize,
    rate: f64,
    noise: f64,
    derivatives: bool,
    seed: u64,
) -> String {
    let d = model.dims();
    let names = model.z_names();
    let mut head = vec!["t".to_string()];
    for n in names {
        head.push(format!("q:{n}"));
        if derivatives {
            head.push(format!("qd:{n}"));
            head.push(format!("qdd:{n}"));
        }
        head.push(format!("tau:{n}"));
    }
    let mut out = head.join(",") + "\n";
    let mut rng = mm_runtime::sim::Gaussian::new(seed);
    let (mut yk, mut b) = (vec![0.0; d.nz * d.p_base], vec![0.0; d.nz * d.nz]);
    for k in 0..samples {
        let t = k as f64 / rate;
        let mut q = vec![0.0; d.n];
        let (mut z, mut zdot) = (vec![0.0; d.nz], vec![0.0; d.nz]);
        for i in 0..d.nz {
            (q[3 + i], z[i], zdot[i]) = motion(i, t);
        }
        model.y_k(ParamSet::Base, &zdot, &z, &[0.0; 5], &z, &q, &mut yk);
        model.b_star(&q, &mut b);
        let force: Vec<f64> = (0..d.nz)
            .map(|i| (0..d.p_base).map(|c| yk[i * d.p_base + c] * a[c]).sum())
            .collect();
        let u = DMatrix::from_row_slice(d.nz, d.nz, &b)
            .lu()
            .solve(&DVector::from_vec(force))
            .unwrap();
        let mut row = vec![format!("{t:.17e}")];
        for i in 0..d.nz {
            row.push(format!("{:.17e}", q[3 + i]));
            if derivatives {
                row.push(format!("{:.17e}", z[i]));
                row.push(format!("{:.17e}", zdot[i]));
            }
            row.push(format!("{:.17e}", u[i] + noise * rng.gaussian()));
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Every base parameter of `r` within `rel * max(|true|, floor)` of its true (nominal) value;
/// `what` names the estimate in the message.
pub(crate) fn assert_recovered(
    r: &mm_tool::identify::Identified,
    rel: f64,
    floor: f64,
    what: &str,
) {
    assert_eq!(r.base_identified.len(), r.base_nominal.len());
    for (i, (x, y)) in r.base_identified.iter().zip(&r.base_nominal).enumerate() {
        assert!(
            (x - y).abs() <= rel * y.abs().max(floor),
            "{}: {what} {x}, true {y}",
            r.base_names[i]
        );
    }
}

fn fit(csv: &str, method: Method) -> mm_tool::identify::Identified {
    let path = Path::new("data.csv");
    let data = parse_csv(csv, path, &Rtr20).unwrap();
    identify(&Rtr20, data, method, None, path).unwrap()
}

#[test]
fn noise_free_data_recovers_the_base_parameters() {
    let r = fit(&rtr_csv(4000, 200.0, 0.0, true, 1), Method::Ols);
    assert_eq!(
        r.rank,
        Rtr20::P_BASE,
        "unidentifiable: {:?}",
        r.identifiable
    );
    assert_recovered(&r, 1e-8, 1e-3, "identified");
    assert!(
        r.rmse_identified.iter().all(|e| *e < 1e-8),
        "{:?}",
        r.rmse_identified
    );
    assert_eq!(r.joints, Rtr20.z_names());
    assert!(r.cutoff_hz.is_none() && !r.resampled);
}

#[test]
fn with_noise_the_truth_lies_within_three_deviations() {
    for method in [Method::Ols, Method::Wls] {
        let r = fit(&rtr_csv(4000, 200.0, 0.5, true, 7), method);
        let inside = (0..Rtr20::P_BASE)
            .filter(|&i| (r.base_identified[i] - r.base_nominal[i]).abs() <= 3.0 * r.base_std[i])
            .count();
        assert!(
            inside as f64 >= 0.95 * Rtr20::P_BASE as f64,
            "{method:?}: {inside} of {} within 3 sigma",
            Rtr20::P_BASE
        );
        // The residual is the noise: RMSE about 0.5 N m on every joint.
        for e in &r.rmse_identified {
            assert!((0.4..0.6).contains(e), "{method:?}: RMSE {e}");
        }
    }
}

#[test]
fn positions_alone_give_filtered_derivatives_that_fit() {
    // 1 kHz, derivatives from positions: the torques are fitted to a few hundredths of a
    // N m (the filter's attenuation of the motion), and the identified model fits the data at
    // least as well as the description does (least squares over all joints together).
    let r = fit(&rtr_csv(20000, 1000.0, 0.0, false, 1), Method::Ols);
    assert_eq!(r.cutoff_hz, Some(10.0));
    eprintln!(
        "RMSE: identified {:?}, description {:?}",
        r.rmse_identified, r.rmse_nominal
    );
    for (j, id) in r.rmse_identified.iter().enumerate() {
        assert!(*id < 0.2, "joint {j}: RMSE {id}");
    }
    let total = |v: &[f64]| v.iter().map(|e| e * e).sum::<f64>();
    assert!(total(&r.rmse_identified) <= total(&r.rmse_nominal));
    assert_recovered(&r, 0.05, 0.1, "identified");
}

#[test]
fn non_uniform_sampling_is_resampled() {
    let csv = rtr_csv(2000, 200.0, 0.0, true, 1);
    // Jitter every other time stamp by 0.1 ms (the values stay those of the nominal times, so
    // the fit is approximate).
    let jittered: String = csv
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k > 1 && k % 2 == 0 {
                let (t, rest) = l.split_once(',').unwrap();
                let t: f64 = t.parse().unwrap();
                format!("{:.17e},{rest}\n", t + 1e-4)
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let r = fit(&jittered, Method::Ols);
    assert!(r.resampled);
    assert_eq!(r.samples, 2000);
}

#[test]
fn bad_data_is_refused_with_file_line_and_column() {
    let path = Path::new("bad.csv");
    let err = |text: &str| parse_csv(text, path, &Rtr20).unwrap_err().to_string();
    assert_eq!(
        err("t,q:theta1,tau:elbow\n0,1,2\n"),
        "bad.csv: line 1, column 3: column `tau:elbow`: no coordinate `elbow` in the model (wheel_right_joint, wheel_left_joint, theta1, theta2, theta3)"
    );
    assert_eq!(
        err("t,position,tau:theta1\n"),
        "bad.csv: line 1, column 2: unknown column `position` (t, q:<name>, qd:<joint>, qdd:<joint>, tau:<joint>)"
    );
    assert_eq!(
        err("t,qd:x,tau:theta1\n"),
        "bad.csv: line 1, column 2: column `qd:x`: the platform pose has positions only (q:x, q:y, q:theta); its rates follow from the wheels'"
    );
    assert_eq!(
        err("q:theta1,tau:theta1\n0,1\n"),
        "bad.csv: line 1: no column `t`"
    );
    assert_eq!(
        err("t,q:theta1\n0,1\n"),
        "bad.csv: line 1: no `tau:` column, so nothing to fit"
    );
    let ok_head = "t,q:theta1,tau:theta1\n";
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n0.1,1,NaN\n")),
        "bad.csv: line 3, column 3: NaN is not a finite number"
    );
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n0.1,,2\n")),
        "bad.csv: line 3, column 2: empty field"
    );
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n0.1,one,2\n")),
        "bad.csv: line 3, column 2: `one` is not a number"
    );
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n0.1,1,2\n0.1,1,2\n")),
        "bad.csv: line 4, column 1: t = 0.1 is not after the previous sample's 0.1"
    );
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n0.1,1\n")),
        "bad.csv: line 3: 2 fields, the header has 3"
    );
    assert_eq!(
        err(&format!("{ok_head}0,1,2\n")),
        "bad.csv: 1 samples: at least 3 are needed"
    );
    // Too few equations for the parameters: 3 samples of 5 joints.
    let data = parse_csv(&rtr_csv(3, 200.0, 0.0, true, 1), path, &Rtr20).unwrap();
    let e = identify(&Rtr20, data, Method::Ols, None, path)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "bad.csv: 15 equations for 15 identifiable parameters: too few samples (no residual to estimate the deviations from)"
    );
    // One joint moving: the parameters it does not excite are reported, not guessed.
    let one = format!(
        "t,q:theta1,qd:theta1,qdd:theta1,tau:theta1\n{}",
        (0..10)
            .map(|k| format!("{},{},0.1,0.2,3\n", k as f64 * 0.01, 0.1 * k as f64))
            .collect::<String>()
    );
    let data = parse_csv(&one, path, &Rtr20).unwrap();
    let r = identify(&Rtr20, data, Method::Ols, None, path).unwrap();
    assert_eq!(r.rank, 1);
    assert_eq!(r.identifiable.iter().filter(|x| **x).count(), 1);
    for i in (0..Rtr20::P_BASE).filter(|&i| !r.identifiable[i]) {
        assert_eq!(r.base_identified[i], r.base_nominal[i]);
        assert_eq!(r.base_std[i], 0.0);
    }
}

#[test]
fn mm_identify_prints_a_table_and_json() {
    let dir = scratch("identify_cli");
    let file = dir.join("rtr.csv");
    std::fs::write(&file, rtr_csv(2000, 200.0, 0.2, true, 3)).unwrap();
    let f = file.to_str().unwrap();
    let out = mm(&["identify", "robots/rtr_2_0.urdf", "--data", f, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["joints"].as_array().unwrap().len(), 5);
    assert_eq!(j["rmse_nominal"].as_array().unwrap().len(), 5);
    assert_eq!(j["rmse_identified"].as_array().unwrap().len(), 5);
    let out = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--data",
        f,
        "--method",
        "wls",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("torque RMSE") && text.contains("condition number"),
        "{text}"
    );
    // A bad file: exit status 2, one line.
    std::fs::write(&file, "t,tau:theta9\n").unwrap();
    let out = mm(&["identify", "robots/rtr_2_0.urdf", "--data", f]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("line 1, column 2: column `tau:theta9`"),
        "{err}"
    );
}

/// TIAGo with the base parked and the torso and arm moving (the head still): 8,000 samples of
/// 8 joints. The parameters the motion excites come back to 1e-8; the others (the head's, the
/// platform's) are reported unidentifiable. Prints the time of the fit.
#[test]
fn tiago_arm_and_torso_identified_with_the_base_parked() {
    tiago_parked(&crate::support::Tiago, "TIAGo");
}

/// The same with TIAGo's friction and armature (every term, robots/tiago_friction.json, the
/// generator's evaluator): the friction parameters of the moving joints are identified too.
#[test]
fn tiago_with_friction_identified_with_the_base_parked() {
    let model = mm_codegen::load_model("robots/tiago_friction.json").unwrap();
    let evaluated = model.evaluator();
    let r = tiago_parked(&evaluated, "TIAGo with friction");
    let mut friction = 0;
    for (i, name) in r.base_names.iter().enumerate() {
        let moving = name.starts_with("torso_lift_joint.") || name.starts_with("arm_");
        if moving && (name.ends_with(".fv") || name.ends_with(".fc")) {
            assert!(r.identifiable[i], "{name} not identified");
            friction += 1;
        }
    }
    // Viscous and Coulomb friction of the 8 moving joints.
    assert_eq!(friction, 16, "{:?}", r.base_names);
}

/// TIAGo data with the base parked (8,000 samples of the torso and arm joints), identified by
/// OLS and by the consistent method; returns the OLS result.
fn tiago_parked<M: RobotModel>(model: &M, label: &str) -> mm_tool::identify::Identified {
    let d = model.dims();
    let names = model.z_names();
    // torso_lift_joint and arm_1..arm_7: z entries 2 and 5..11 (after the wheels and the head).
    let moving: Vec<usize> = (0..d.nz)
        .filter(|&i| names[i].starts_with("torso") || names[i].starts_with("arm"))
        .collect();
    assert_eq!(moving.len(), 8, "{names:?}");
    let centre = |i: usize| {
        if names[i].starts_with("torso") {
            0.15
        } else {
            0.3
        }
    };
    let amp = |i: usize| {
        if names[i].starts_with("torso") {
            0.05
        } else {
            0.4
        }
    };
    let mut head: Vec<String> = vec!["t".into()];
    for &i in &moving {
        for p in ["q", "qd", "qdd", "tau"] {
            head.push(format!("{p}:{}", names[i]));
        }
    }
    let mut csv = head.join(",") + "\n";
    let a = model.param_values(ParamSet::Base);
    let (mut yk, mut b) = (vec![0.0; d.nz * d.p_base], vec![0.0; d.nz * d.nz]);
    for k in 0..8000 {
        let t = k as f64 * 2e-3;
        let (mut q, mut z, mut zdot) = (vec![0.0; d.n], vec![0.0; d.nz], vec![0.0; d.nz]);
        for (m, &i) in moving.iter().enumerate() {
            let (w1, w2) = (0.7 + 0.31 * m as f64, 1.9 + 0.23 * m as f64);
            let (c, a1) = (centre(i), amp(i));
            q[3 + i] = c + a1 * (w1 * t).sin() + 0.5 * a1 * (w2 * t + 0.3).sin();
            z[i] = a1 * w1 * (w1 * t).cos() + 0.5 * a1 * w2 * (w2 * t + 0.3).cos();
            zdot[i] = -a1 * w1 * w1 * (w1 * t).sin() - 0.5 * a1 * w2 * w2 * (w2 * t + 0.3).sin();
        }
        model.y_k(ParamSet::Base, &zdot, &z, &vec![0.0; d.nz], &z, &q, &mut yk);
        model.b_star(&q, &mut b);
        let force: Vec<f64> = (0..d.nz)
            .map(|i| (0..d.p_base).map(|c| yk[i * d.p_base + c] * a[c]).sum())
            .collect();
        let u = DMatrix::from_row_slice(d.nz, d.nz, &b)
            .lu()
            .solve(&DVector::from_vec(force))
            .unwrap();
        let mut row = vec![format!("{t:.17e}")];
        for &i in &moving {
            for v in [q[3 + i], z[i], zdot[i], u[i]] {
                row.push(format!("{v:.17e}"));
            }
        }
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    let path = Path::new("tiago.csv");
    let start = std::time::Instant::now();
    let data = parse_csv(&csv, path, model).unwrap();
    let r = identify(model, data, Method::Ols, None, path).unwrap();
    eprintln!(
        "{label}: {} samples x {} joints ({} rows x {} base parameters, rank {}) read and fitted in {:.2} s",
        r.samples,
        r.joints.len(),
        r.rows,
        d.p_base,
        r.rank,
        start.elapsed().as_secs_f64()
    );
    assert_eq!(r.joints.len(), 8);
    assert!(r.rank > 20 && r.rank < d.p_base, "rank {}", r.rank);
    assert_recovered(&r, 1e-8, 1e-3, "identified");
    // The consistent method on the same data: physical bodies, the excited parameters kept.
    let start = std::time::Instant::now();
    let data = parse_csv(&csv, path, model).unwrap();
    let c = identify(model, data, Method::Consistent, None, path).unwrap();
    eprintln!(
        "{label} consistent fit in {:.2} s, smallest pseudo-inertia eigenvalue {:.3e}",
        start.elapsed().as_secs_f64(),
        c.min_pseudo_inertia_eigenvalue.unwrap()
    );
    assert!(c.min_pseudo_inertia_eigenvalue.unwrap() >= 0.0);
    assert_recovered(&c, 1e-5, 1e-2, "consistent");
    // The head's and the platform's parameters are not excited.
    for (i, name) in r.base_names.iter().enumerate() {
        if name.starts_with("head") || name.starts_with("base") {
            assert!(!r.identifiable[i], "{name} counted as identifiable");
        }
    }
    r
}

/// The description's own parameters written as an identified description load back as the
/// same bodies (rtr_2_0 with its merged caster and battery, TIAGo with its many merged links).
#[test]
fn identified_descriptions_round_trip_the_parameters() {
    for robot in ["robots/rtr_2_0.urdf", "robots/tiago_no_hand.urdf"] {
        let path = crate::support::root().join(robot);
        let model = mm_codegen::load_model(&path).unwrap();
        let a: Vec<f64> = model.param_values.clone();
        let desc = mm_tool::identify::identified_description(&path, &model.mechanism, &a).unwrap();
        let dir = scratch("identify_round_trip");
        let out = dir.join("identified.json");
        std::fs::write(&out, serde_json::to_string_pretty(&desc).unwrap()).unwrap();
        let back = mm_codegen::load_model(&out).unwrap();
        assert_eq!(back.param_names, model.param_names);
        for (i, (x, y)) in back.param_values.iter().zip(&a).enumerate() {
            assert!(
                (x - y).abs() <= 1e-10 * y.abs().max(1.0),
                "{robot}: {} = {x}, written {y}",
                model.param_names[i]
            );
        }
    }
}

/// A body at the boundary of physical consistency (link3 made a thin rod: a principal moment of
/// 1e-15 about its axis, which the consistent fit can reach) is refused by the description
/// loader as written, and loads once `mm identify -o`'s margin has moved it strictly inside;
/// the margin changes only its inertia, by `2 delta` on the diagonal, `delta` 1e-8 of its
/// largest second moment.
#[test]
fn a_body_at_the_boundary_is_written_strictly_physical() {
    let path = crate::support::root().join("robots/rtr_2_0.urdf");
    let model = mm_codegen::load_model(&path).unwrap();
    let mut a: Vec<f64> = model.param_values.clone();
    let names = &model.param_names;
    let b = names.iter().position(|n| n == "link3.m").unwrap();
    let (m, c, side) = (a[b], [0.05, 0.0, 0.1], a[b] * 0.04 / 12.0);
    let cv = nalgebra::Vector3::from(c);
    let i_c = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-15, side, side));
    let i_o = i_c + (nalgebra::Matrix3::identity() * cv.norm_squared() - cv * cv.transpose()) * m;
    let rod = mm_codegen::standard_params(m, [m * c[0], m * c[1], m * c[2]], &i_o);
    a[b..b + 10].copy_from_slice(&rod);
    let dir = scratch("identify_boundary");
    let write = |a: &[f64], file: &str| {
        let desc = mm_tool::identify::identified_description(&path, &model.mechanism, a).unwrap();
        let out = dir.join(file);
        std::fs::write(&out, serde_json::to_string_pretty(&desc).unwrap()).unwrap();
        mm_codegen::load_model(&out)
    };
    let err = write(&a, "raw.json")
        .err()
        .expect("the rod loads as written")
        .to_string();
    assert!(
        err.contains("link3") && err.contains("not positive definite"),
        "{err}"
    );
    let mut moved = a.clone();
    let margins = mm_tool::identify::strictly_physical_bodies(&model.mechanism, &mut moved);
    assert_eq!(margins.len(), 1, "{margins:?}");
    assert_eq!(margins[0].body, "link3");
    let back = write(&moved, "moved.json").unwrap();
    let delta = margins[0].delta;
    assert!(delta > 0.0 && delta <= 1e-8 * side * 1.01, "delta {delta}");
    for (k, (x, y)) in back.param_values.iter().zip(&a).enumerate() {
        let want = if [b + 4, b + 6, b + 9].contains(&k) {
            2.0 * delta
        } else {
            0.0
        };
        assert!(
            (x - y - want).abs() <= 1e-12 * y.abs().max(1e-3),
            "{}: {x} {y}",
            names[k]
        );
    }
}

/// `mm identify -o` writes a description that loads and carries the identified base
/// parameters; `--validate` checks it on new data without fitting.
#[test]
fn mm_identify_writes_and_validates_an_identified_description() {
    let dir = scratch("identify_output");
    let (fit_csv, new_csv, out) = (
        dir.join("fit.csv"),
        dir.join("new.csv"),
        dir.join("id.json"),
    );
    std::fs::write(&fit_csv, rtr_csv(3000, 200.0, 0.3, true, 11)).unwrap();
    std::fs::write(&new_csv, rtr_csv(1500, 150.0, 0.3, true, 12)).unwrap();
    let (f, n, o) = (
        fit_csv.to_str().unwrap(),
        new_csv.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let res = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--data",
        f,
        "-o",
        o,
        "--json",
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let fit: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert!(dir.join("id.residuals.png").is_file(), "no residual figure");
    let model = mm_codegen::load_model(&out).unwrap();
    let base = model.base_param_values();
    for (i, v) in fit["base_identified"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let v = v.as_f64().unwrap();
        assert!(
            (base[i] - v).abs() <= 1e-9 * v.abs().max(1e-3),
            "base parameter {i}: description {}, fit {v}",
            base[i]
        );
    }
    let res = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--validate",
        o,
        "--data",
        n,
        "--json",
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(v["method"], "validate");
    for e in v["rmse_identified"].as_array().unwrap() {
        // The noise (0.3 N m) plus the identification error.
        let e = e.as_f64().unwrap();
        assert!((0.25..0.4).contains(&e), "RMSE {e}");
    }
}

/// The consistent method on data of the description's parameters gives them back, every body
/// physical.
#[test]
fn the_consistent_method_recovers_physical_parameters() {
    let r = fit(&rtr_csv(2000, 200.0, 0.0, true, 1), Method::Consistent);
    let low = r.min_pseudo_inertia_eigenvalue.unwrap();
    assert!(low >= 0.0, "a body's pseudo-inertia eigenvalue {low}");
    assert_recovered(&r, 1e-6, 1e-2, "consistent");
}

/// Torques of a physically impossible link 3 (a negative inertia about its x axis): least
/// squares fits them exactly, and its description is refused as not physical (the least-change
/// standard estimate spreads the impossible inertia over the arm's bodies); the consistent
/// method returns physical bodies, at the price of a larger residual.
#[test]
fn where_least_squares_gives_an_impossible_body_the_consistent_method_does_not() {
    let d = Rtr20.dims();
    let names = Rtr20.param_names(ParamSet::Standard);
    let mut a = Rtr20.param_values(ParamSet::Standard).to_vec();
    let ixx = names.iter().position(|n| *n == "link3.Ixx").unwrap();
    a[ixx] = -0.5;
    let k = DMatrix::from_row_slice(d.p_base, d.p, Rtr20.base_map());
    let base = &k * DVector::from_vec(a);
    let csv = rtr_csv_of(&Rtr20, base.as_slice(), 2000, 200.0, 0.0, true, 1);
    let dir = scratch("identify_consistent");
    let file = dir.join("impossible.csv");
    std::fs::write(&file, &csv).unwrap();
    let (f, out) = (file.to_str().unwrap(), dir.join("id.json"));
    let o = out.to_str().unwrap();
    let res = mm(&["identify", "robots/rtr_2_0.urdf", "--data", f, "-o", o]);
    assert_eq!(res.status.code(), Some(2));
    // The fit's table is printed, then the refusal of its description.
    let table = String::from_utf8_lossy(&res.stdout);
    assert!(
        table.contains("base parameter") && table.contains("torque RMSE"),
        "{table}"
    );
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("the identified parameters are not those of a physical body")
            && err.contains("use --method consistent"),
        "{err}"
    );
    let ols = fit(&csv, Method::Ols);
    assert!(ols.rmse_identified.iter().all(|e| *e < 1e-8));
    let res = mm(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--data",
        f,
        "--method",
        "consistent",
        "-o",
        o,
        "--json",
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert!(j["min_pseudo_inertia_eigenvalue"].as_f64().unwrap() >= 0.0);
    let standard: Vec<f64> = j["standard_identified"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for b in 0..d.p / 10 {
        let low = mm_tool::consistent::min_eigenvalue(&standard[10 * b..10 * b + 10]);
        assert!(low >= 0.0, "body {b}: pseudo-inertia eigenvalue {low}");
    }
    let rmse: f64 = j["rmse_identified"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(
        rmse > 1e-6,
        "the impossible torques were fitted exactly ({rmse})"
    );
    // The description it wrote loads: a physical robot.
    mm_codegen::load_model(&out).unwrap();
}

/// A scenario of rtr_2_0 with the platform on its circle and the arm on sines, sampled at
/// 1 kHz, that writes its measured data (`[measured]`).
fn measured_scenario(dir: &Path, measured: &str) -> std::path::PathBuf {
    let arm = "kind = \"sine\"\ncentre = [1.5707963267948966, 0.8, 1.5707963267948966]\namplitude = [0.8, 0.3, 0.9]\nrate = [0.9, 1.3, 1.7]";
    scenario_with_arm(dir, measured, arm)
}

/// [`measured_scenario`] with another `[arm]` table.
fn scenario_with_arm(dir: &Path, measured: &str, arm: &str) -> std::path::PathBuf {
    rtr_scenario(dir, arm, 20.0, 0.01, &format!("[measured]\n{measured}\n"))
}

/// Data that `mm simulate` produces from the description's parameters (the adaptive law
/// tracking the circle with the arm on sines): without noise `mm identify` recovers every base
/// parameter the motion excites to 1e-8; with noise on the torques the truth lies within 3
/// standard deviations for at least 95 % of them.
#[test]
fn simulated_measurements_identify_the_parameters() {
    for (noise, seed) in [("", 1), ("tau_std = 0.5\nseed = 4", 4)] {
        let dir = scratch(&format!("identify_simulated_{seed}"));
        let scenario = measured_scenario(&dir, noise);
        let res = mm(&["simulate", "--quiet", scenario.to_str().unwrap()]);
        assert!(
            res.status.success(),
            "{}",
            String::from_utf8_lossy(&res.stderr)
        );
        let data = dir.join("out/adaptive.measured.csv");
        let text = std::fs::read_to_string(&data).unwrap();
        assert!(text.starts_with("t,q:x,q:y,q:theta,"), "{}", &text[..80]);
        let parsed = parse_csv(&text, &data, &Rtr20).unwrap();
        let r = identify(&Rtr20, parsed, Method::Ols, None, &data).unwrap();
        assert!(r.rank >= 20, "rank {} of {}", r.rank, Rtr20::P_BASE);
        let ids: Vec<usize> = (0..Rtr20::P_BASE).filter(|&i| r.identifiable[i]).collect();
        if noise.is_empty() {
            for &i in &ids {
                let (a, b) = (r.base_identified[i], r.base_nominal[i]);
                assert!(
                    (a - b).abs() <= 1e-8 * b.abs().max(1e-2),
                    "{}: identified {a}, true {b}",
                    r.base_names[i]
                );
            }
        } else {
            let inside = ids
                .iter()
                .filter(|&&i| {
                    (r.base_identified[i] - r.base_nominal[i]).abs() <= 3.0 * r.base_std[i]
                })
                .count();
            assert!(
                inside as f64 >= 0.95 * ids.len() as f64,
                "{inside} of {} within 3 sigma",
                ids.len()
            );
        }
    }
}

/// `mm excite` designs a motion within the joints' limits that conditions the regressor better
/// than its random start, repeatably; torques of the motion identify every base parameter it
/// excites.
#[test]
fn mm_excite_designs_an_exciting_motion_within_the_limits() {
    let dir = scratch("excite");
    let out = dir.join("traj.csv");
    let o = out.to_str().unwrap();
    let args = [
        "excite",
        "robots/rtr_2_0.urdf",
        "--joints",
        "theta1,theta2,theta3",
        "--period",
        "10",
        "-o",
        o,
    ];
    let res = mm(&args);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let text = String::from_utf8_lossy(&res.stdout).to_string();
    let number = |after: &str| -> f64 {
        let i = text.find(after).unwrap() + after.len();
        text[i..].split([' ', ')']).next().unwrap().parse().unwrap()
    };
    let (cond, start) = (number("condition number "), number("random start "));
    assert!(cond < start, "{text}");
    let csv = std::fs::read_to_string(&out).unwrap();
    // Repeatable for a seed.
    assert!(mm(&args).status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), csv);
    // Within 90 % of the URDF's position and velocity limits: theta2 in [0, 1.5] m, at most
    // 1 m/s; theta1 and theta3 within +-pi, at most 3 rad/s.
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1001);
    for r in &rows {
        assert!(r[4] >= 0.0 && r[4] <= 1.5, "theta2 = {}", r[4]);
        assert!(r[5].abs() <= 0.9 + 1e-9, "theta2 rate {}", r[5]);
        for (q, v) in [(r[1], r[2]), (r[7], r[8])] {
            // The URDF's limit (written to 6 digits of pi).
            let limit = Rtr20.position_limits()[5][1];
            assert!(q.abs() <= 0.9 * limit + 1e-9 && v.abs() <= 2.7 + 1e-9);
        }
        for a in [r[3], r[6], r[9]] {
            assert!(a.abs() <= 9.0 + 1e-6, "acceleration {a}");
        }
    }
    // Torques of the designed motion (base parked) identify what it excites, exactly.
    let d = Rtr20.dims();
    let a = Rtr20.param_values(ParamSet::Base);
    let mut data = String::from(
        "t,q:theta1,qd:theta1,qdd:theta1,q:theta2,qd:theta2,qdd:theta2,q:theta3,qd:theta3,qdd:theta3,tau:theta1,tau:theta2,tau:theta3\n",
    );
    let mut yk = vec![0.0; d.nz * d.p_base];
    for r in &rows[..rows.len() - 1] {
        let mut q = vec![0.0; d.n];
        let (mut z, mut zdot) = (vec![0.0; d.nz], vec![0.0; d.nz]);
        for j in 0..3 {
            (q[5 + j], z[2 + j], zdot[2 + j]) = (r[1 + 3 * j], r[2 + 3 * j], r[3 + 3 * j]);
        }
        Rtr20.y_k(ParamSet::Base, &zdot, &z, &[0.0; 5], &z, &q, &mut yk);
        let tau: Vec<f64> = (2..5)
            .map(|i| (0..d.p_base).map(|c| yk[i * d.p_base + c] * a[c]).sum())
            .collect();
        let fields: Vec<String> = r.iter().chain(&tau).map(|v| format!("{v:.17e}")).collect();
        data.push_str(&(fields.join(",") + "\n"));
    }
    let parsed = parse_csv(&data, Path::new("excited.csv"), &Rtr20).unwrap();
    let r = identify(&Rtr20, parsed, Method::Ols, None, Path::new("excited.csv")).unwrap();
    assert_eq!(r.rank, 9, "{:?}", r.identifiable);
    for i in (0..d.p_base).filter(|&i| r.identifiable[i]) {
        let (x, y) = (r.base_identified[i], r.base_nominal[i]);
        assert!(
            (x - y).abs() <= 1e-8 * y.abs().max(1e-2),
            "{}: {x} vs {y}",
            r.base_names[i]
        );
    }
    // Bad requests.
    let res = mm(&[
        "excite",
        "robots/rtr_2_0.urdf",
        "--joints",
        "elbow",
        "--period",
        "10",
        "-o",
        o,
    ]);
    assert_eq!(res.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&res.stderr).contains("--joints: no joint 'elbow' in the model")
    );
    let res = mm(&[
        "excite",
        "robots/rtr_2_0.urdf",
        "--joints",
        "theta1",
        "--period",
        "-1",
        "-o",
        o,
    ]);
    assert_eq!(res.status.code(), Some(2));
}

/// A played-back table that moves only some arm joints needs the others' positions: without
/// `arm.position` the error names the joints that have no columns.
#[test]
fn a_table_of_some_joints_needs_the_others_positions() {
    let dir = scratch("table_partial");
    let table = dir.join("theta1.csv");
    std::fs::write(&table, "t,q:theta1,qd:theta1\n0,0,0\n1,0.1,0.1\n2,0,-0.1\n").unwrap();
    let arm = format!("kind = \"table\"\nfile = {:?}", table.display().to_string());
    let scenario = scenario_with_arm(&dir, "", &arm);
    let res = mm(&["simulate", "--quiet", scenario.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "{err}");
    assert!(
        err.contains("arm.position: missing") && err.contains("no columns for theta2, theta3"),
        "{err}"
    );
}

/// The designed excitation played back in `mm simulate` (arm `kind = "table"`) while the
/// platform follows its circle: the measured data identify the parameters it excites exactly.
#[test]
fn a_designed_excitation_plays_back_in_the_simulator() {
    let dir = scratch("excite_playback");
    let traj = dir.join("traj.csv");
    let res = mm(&[
        "excite",
        "robots/rtr_2_0.urdf",
        "--joints",
        "theta1,theta2,theta3",
        "--period",
        "10",
        "-o",
        traj.to_str().unwrap(),
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    // The table moves every arm joint: no `position` is needed.
    let arm = format!("kind = \"table\"\nfile = {:?}", traj.display().to_string());
    let scenario = scenario_with_arm(&dir, "", &arm);
    let res = mm(&["simulate", "--quiet", scenario.to_str().unwrap()]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let data = dir.join("out/adaptive.measured.csv");
    let text = std::fs::read_to_string(&data).unwrap();
    let parsed = parse_csv(&text, &data, &Rtr20).unwrap();
    let r = identify(&Rtr20, parsed, Method::Ols, None, &data).unwrap();
    assert!(r.rank >= 20, "rank {}", r.rank);
    for i in (0..Rtr20::P_BASE).filter(|&i| r.identifiable[i]) {
        let (a, b) = (r.base_identified[i], r.base_nominal[i]);
        assert!(
            (a - b).abs() <= 1e-8 * b.abs().max(1e-2),
            "{}: identified {a}, true {b}",
            r.base_names[i]
        );
    }
    // The arm followed the played-back motion: its largest error over the last 10 % of the
    // run is small.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    let arm = &summary["algorithms"]["adaptive"]["max_abs_error_last_10pct"]["arm"];
    for e in arm.as_array().unwrap() {
        assert!(e.as_f64().unwrap() < 0.05, "arm errors {arm}");
    }
}
