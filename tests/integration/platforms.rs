//! The platform kinds beyond (2,0) in closed loop: `scenarios/omni_circle.toml` (omni_3_0, a
//! (3,0) platform, follows the circle with the holonomic pose-tracking law and the adaptive law
//! of Theorem 1; the platforms page's table of it (docs/guide/platforms.md); the law's error dynamics),
//! `scenarios/mecanum_circle.toml` (mecanum_4_0, four mecanum wheels: the same laws with the
//! minimum-norm torque allocation) and `scenarios/parked_arm.toml` (a fixed base: rtr_2_0
//! parked, the arm alone in q and z).

use crate::support::{mm, root, summary_rows};
use mm_runtime::RobotModel;

/// Asserts that an `mm` command succeeded, showing its standard error if not.
fn succeeded(res: &std::process::Output) {
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
}

/// One column of a CSV log by header name.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// `mm animate` draws a run of the scenario's output: a GIF of 5 frames.
fn animates(run_csv: &str, name: &str) {
    crate::support::animate_gif(run_csv, &crate::support::scratch(name).join("run.gif"));
}

/// Runs a circle scenario, checks that every run converges, and returns its summary rows in the
/// platforms page's table format.
fn circle_block(scenario: &str) -> String {
    let res = mm(&["simulate", "--quiet", scenario]);
    let out = String::from_utf8_lossy(&res.stdout).to_string();
    succeeded(&res);
    let rows = summary_rows(&out);
    assert_eq!(rows.len(), 3, "{out}");
    // run, t_end, |e_x|, |e_y|, |e_theta|, max|e_arm|, max|u|
    let worst = |run: &str| -> f64 {
        let (_, v) = rows.iter().find(|(n, _)| n == run).unwrap();
        v[1..5].iter().fold(0.0, |m: f64, x| m.max(*x))
    };
    assert!(worst("adaptive") < 2e-3, "{out}");
    assert!(worst("exact_linearization") < 1e-9, "{out}");
    assert!(worst("kinematic") < 1e-9, "{out}");
    let mut block = String::from(
        "| run | t_end [s] | \\|e_x\\| | \\|e_y\\| | \\|e_theta\\| | max \\|e_arm\\| | max \\|u\\| |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (name, v) in &rows {
        block.push_str(&format!(
            "| {name} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.1} |\n",
            v[0], v[1], v[2], v[3], v[4], v[5]
        ));
    }
    block
}

#[test]
fn the_omni_circle_scenario_tracks_and_matches_the_readme() {
    let block = circle_block("scenarios/omni_circle.toml");
    crate::readme_results::check_block("omni", &block);
    animates("target/omni-circle/adaptive.csv", "omni_animation");

    // The kinematic run follows eta_r exactly (e_z = 0), so the holonomic law's errors decay as
    // exp(-k0 t) for the position and exp(-k1 t) for the heading (k0 = k1 = 2 in the scenario).
    let csv = std::fs::read_to_string(root().join("target/omni-circle/kinematic.csv")).unwrap();
    let t = column(&csv, "t");
    for name in ["e_x", "e_y", "e_theta"] {
        let e = column(&csv, name);
        for (ti, ei) in t.iter().zip(&e).take_while(|(t, _)| **t <= 5.0) {
            let want = e[0] * (-2.0 * ti).exp();
            assert!(
                (ei - want).abs() < 1e-7 * e[0].abs(),
                "{name} at {ti}: {ei} vs {want}"
            );
        }
    }
}

#[test]
fn the_mecanum_circle_scenario_tracks_with_the_minimum_norm_allocation() {
    let block = circle_block("scenarios/mecanum_circle.toml");
    crate::readme_results::check_block("mecanum", &block);
    // The rollers at +-pi/4 in the X pattern give wheel rates (per unit of the rows of J)
    // fl = (1, -1, -l), fr = (1, 1, l), rl = (1, 1, -l), rr = (1, -1, l) with l = 0.55 m, so
    // phidot_rr = phidot_fl + phidot_fr - phidot_rl, and B* u is unchanged along the wheel
    // torques (-1, -1, 1, 1) (with the arm's zero). The minimum-norm allocation is orthogonal
    // to that direction at every sample, and the four torques are all used.
    let csv = std::fs::read_to_string(root().join("target/mecanum-circle/adaptive.csv")).unwrap();
    let u: Vec<Vec<f64>> = crate::support::Mecanum40
        .u_names()
        .iter()
        .map(|n| column(&csv, &format!("u:{n}")))
        .collect();
    assert_eq!(u.len(), 7);
    let peak = u[..4].iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 1.0, "wheel torques {peak}");
    for (k, ((fl, fr), (rl, rr))) in u[0]
        .iter()
        .zip(&u[1])
        .zip(u[2].iter().zip(&u[3]))
        .enumerate()
    {
        let along = -fl - fr + rl + rr;
        assert!(along.abs() < 1e-9 * peak, "sample {k}: {along}");
    }
    for w in &u[..4] {
        assert!(w.iter().any(|x| x.abs() > 0.02 * peak));
    }
    animates("target/mecanum-circle/adaptive.csv", "mecanum_animation");
}

/// The kinematic controller on a mecanum base commands every actuated joint's rate: the fourth
/// wheel's is `phidot_fl + phidot_fr - phidot_rl` (the X layout), the others are z_d.
#[test]
fn a_velocity_command_on_a_mecanum_base_drives_every_wheel() {
    use crate::support::Mecanum40;
    use mm_runtime::controller::{
        Controller, KinematicLayer, KinematicOnly, KinematicOnlyConfig, Limits, Measurement,
    };
    use mm_runtime::kinematic::LltGains;
    use mm_runtime::trajectory::{Circle, ConstantArm};
    use mm_runtime::RobotModel;
    type K<'a> = KinematicOnly<'a, Mecanum40, Circle, ConstantArm<[f64; 3]>, Vec<f64>>;
    let d = Mecanum40.dims();
    let (circle, arm) = (
        Circle {
            radius: 2.0,
            rate: 0.25,
        },
        ConstantArm([1.0, 0.3, 1.0]),
    );
    let cfg = KinematicOnlyConfig {
        layer: KinematicLayer::new(LltGains::default(), &Mecanum40.platform()).unwrap(),
        lambda: &[2.0; 3],
        limits: Limits::none(),
    };
    let mut ctl = K::new(
        &Mecanum40,
        &circle,
        &arm,
        cfg,
        vec![0.0; K::workspace_len(d)],
    )
    .unwrap();
    let q = [0.1, -1.9, 0.2, 0.0, 0.5, -0.3, 0.2, 0.9, 0.2, 1.1];
    let v = ctl
        .update(0.0, &Measurement { q: &q, z: &[] })
        .unwrap()
        .values()
        .to_vec();
    assert_eq!(v.len(), 7);
    let zd = ctl.report().z_d.to_vec();
    assert_eq!(zd.len(), 6);
    assert!(v[..3].iter().any(|x| x.abs() > 0.1), "{v:?}");
    for (a, b) in v[..3].iter().chain(&v[4..]).zip(&zd) {
        assert!((a - b).abs() < 1e-12, "{v:?} vs {zd:?}");
    }
    assert!((v[3] - (v[0] + v[1] - v[2])).abs() < 1e-12, "{v:?}");
}

#[test]
fn a_parked_base_tracks_the_arm_with_the_same_controllers() {
    let _ = std::fs::remove_dir_all(root().join("target/parked-arm"));
    let res = mm(&["simulate", "--quiet", "scenarios/parked_arm.toml"]);
    let out = String::from_utf8_lossy(&res.stdout).to_string();
    succeeded(&res);
    let rows = summary_rows(&out);
    assert_eq!(rows.len(), 3, "{out}");
    // No platform, so no platform columns: t_end, max|e_arm|, max|u|.
    assert!(!out.contains("|e_x|"), "{out}");
    for (name, v) in &rows {
        assert_eq!(v.len(), 3, "{name}: {out}");
        let bound = if name == "adaptive" { 5e-3 } else { 1e-9 };
        assert!(v[1] < bound, "{name}: {out}");
    }
    // The log has the arm's three joints in q and z, nothing of the platform.
    let csv = std::fs::read_to_string(root().join("target/parked-arm/adaptive.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("q:theta1,q:theta2,q:theta3,z:theta1"),
        "{header}"
    );
    assert!(
        !header.contains("q:x") && !header.contains("wheel"),
        "{header}"
    );
    // The arm's figures, none of the platform's.
    let out_dir = root().join("target/parked-arm");
    assert!(out_dir.join("fig5_arm_errors.png").exists());
    assert!(!out_dir.join("path.png").exists() && !out_dir.join("fig2_e_x.png").exists());
    animates("target/parked-arm/adaptive.csv", "parked_animation");
}

#[test]
fn a_mobile_robot_without_a_trajectory_is_an_error() {
    let dir = crate::support::scratch("no_trajectory");
    let text = std::fs::read_to_string(root().join("scenarios/omni_circle.toml")).unwrap();
    let mut kept = Vec::new();
    let mut skip = false;
    for l in text.lines() {
        if l.starts_with('[') {
            skip = l == "[trajectory]";
        }
        if !skip {
            kept.push(l.replace("\"../robots/", &format!("\"{}/robots/", root().display())));
        }
    }
    let path = dir.join("s.toml");
    std::fs::write(&path, kept.join("\n")).unwrap();
    for args in [
        &["simulate", "--quiet"][..],
        &["sweep", "--quiet", "--runs", "1"],
    ] {
        let mut args = args.to_vec();
        args.push(path.to_str().unwrap());
        let res = mm(&args);
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(!res.status.success());
        assert!(
            err.contains("trajectory: missing; the robot's omnidirectional platform needs a desired trajectory"),
            "{args:?}: {err}"
        );
    }
    // A fixed base takes no platform trajectory.
    let text = std::fs::read_to_string(root().join("scenarios/parked_arm.toml")).unwrap();
    let text = text.replace("\"../robots/", &format!("\"{}/robots/", root().display()));
    let path = dir.join("parked.toml");
    std::fs::write(
        &path,
        format!("{text}\n[trajectory]\nkind = \"circle\"\nradius = 1.0\nrate = 0.5\n"),
    )
    .unwrap();
    let res = mm(&["simulate", "--quiet", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(!res.status.success());
    assert!(
        err.contains("trajectory: the robot's base is fixed, so it has no platform trajectory"),
        "{err}"
    );
}

/// A scenario's `[measured]` data of a short run, identified by `mm identify`: every base
/// parameter comes back (noise-free data, the plant's exact accelerations).
fn identifies(scenario: &str, robot: &str, name: &str) {
    let dir = crate::support::scratch(name);
    let text = std::fs::read_to_string(root().join(scenario)).unwrap();
    let out = dir.join("out");
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("robot = ") {
                format!("robot = {:?}", root().join(robot).display().to_string())
            } else if l.starts_with("output = ") {
                format!("output = {:?}", out.display().to_string())
            } else if l.starts_with("t_end = ") {
                "t_end = 10.0".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("s.toml");
    std::fs::write(&path, format!("{text}\n\n[measured]\nseed = 1\n")).unwrap();
    let res = mm(&["simulate", "--quiet", path.to_str().unwrap()]);
    succeeded(&res);
    let data = out.join("adaptive.measured.csv");
    let res = mm(&[
        "identify",
        robot,
        "--data",
        data.to_str().unwrap(),
        "--json",
    ]);
    succeeded(&res);
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    let floats = |k: &str| -> Vec<f64> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (nominal, identified) = (floats("base_nominal"), floats("base_identified"));
    assert!(!nominal.is_empty());
    for (i, (x, y)) in identified.iter().zip(&nominal).enumerate() {
        assert!(
            (x - y).abs() <= 1e-8 * y.abs().max(1e-3),
            "{}: identified {x}, true {y}",
            v["base_names"][i]
        );
    }
}

#[test]
fn identification_recovers_the_base_parameters_of_both_kinds() {
    identifies(
        "scenarios/omni_circle.toml",
        "robots/omni_3_0.json",
        "omni_identify",
    );
    identifies(
        "scenarios/parked_arm.toml",
        "robots/rtr_parked.json",
        "parked_identify",
    );
    // Four wheel torques in the data, three wheel rates in z.
    identifies(
        "scenarios/mecanum_circle.toml",
        "robots/mecanum_4_0.json",
        "mecanum_identify",
    );
}
