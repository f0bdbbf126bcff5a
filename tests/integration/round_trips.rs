//! Round trips of what the tool writes, each on several robots (rtr_2_0, TIAGo, omni_3_0,
//! mecanum_4_0 and the parked arm):
//!
//! * `mm excite` -> its table played back in a scenario (`[arm] kind = "table"`), whose run
//!   writes measured data -> `mm identify -o` with every method -> the written description
//!   loads in `mm inspect` and `mm simulate`, and `--validate` on the training data gives the
//!   fit's torque RMSE back to 1e-9 relative (where a body needed a margin, the RMSE the fit
//!   states for the written description, `rmse_written`); a method that cannot write says
//!   which body and why;
//! * `mm simulate --stop-at --checkpoint` -> `--resume` in another process: the resumed log
//!   equals the uninterrupted one from the checkpoint on, row for row;
//! * `mm sweep --shard` -> `mm sweep merge`: the same runs and report as the whole sweep;
//! * `Snapshot` -> JSON -> restore, a property test over generated controller states.
//!
//! (`robot_model!` on identified descriptions and `mm generate` in a user crate:
//! `tests/integration/user_crate.rs`; the JSON description format:
//! `tests/integration/json_description.rs`; snapshots: `tests/integration/controller.rs`.)

use crate::support::{mm, scratch};
use std::path::{Path, PathBuf};

/// The robots, with the joints `mm excite` moves (the arm's; TIAGo's torso and arm).
const ROBOTS: &[(&str, &str)] = &[
    ("robots/rtr_2_0.urdf", "theta1,theta2,theta3"),
    ("robots/omni_3_0.json", "theta1,theta2,theta3"),
    ("robots/mecanum_4_0.json", "theta1,theta2,theta3"),
    ("robots/rtr_parked.json", "theta1,theta2,theta3"),
    (
        "robots/tiago_no_hand.urdf",
        "torso_lift_joint,arm_1_joint,arm_2_joint,arm_3_joint,arm_4_joint,arm_5_joint,arm_6_joint,arm_7_joint",
    ),
];

/// Runs `mm args`, asserting success; returns stdout.
pub(crate) fn ok(args: &[&str]) -> String {
    let out = mm(args);
    assert!(
        out.status.success(),
        "mm {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `text` with the body of its table `[name]` replaced by `body`.
fn set_table(text: &str, name: &str, body: &str) -> String {
    let head = format!("\n[{name}]\n");
    let start = text.find(&head).unwrap_or_else(|| panic!("no [{name}]")) + head.len();
    let end = text[start..]
        .find("\n[")
        .map_or(text.len(), |e| start + e + 1);
    format!("{}{body}\n{}", &text[..start], &text[end..])
}

/// `text` with the line of `key` (the first that starts with `key = `) replaced.
fn set_key(text: &str, key: &str, line: &str) -> String {
    let at = text
        .find(&format!("\n{key} = "))
        .unwrap_or_else(|| panic!("no key {key}"))
        + 1;
    let end = text[at..].find('\n').map_or(text.len(), |e| at + e);
    format!("{}{line}{}", &text[..at], &text[end..])
}

/// A one-run scenario `<name>.toml` of `robot` (from `mm scenario init`) in `dir`, its outputs
/// in `target/<name>`: the adaptive law, its arm on an excitation table of `joints`, `t_end` s
/// logged every 10 ms, measured data written with 0.01 N m (or N) of torque noise (so that the RMSE is the noise, not round-off).
pub(crate) fn excited_scenario(
    dir: &Path,
    name: &str,
    robot: &str,
    joints: &str,
    t_end: &str,
) -> PathBuf {
    let table = dir.join("excite.csv");
    ok(&[
        "excite",
        robot,
        "--joints",
        joints,
        "--period",
        "2",
        "--evaluations",
        "20",
        "-o",
        table.to_str().unwrap(),
    ]);
    let file = dir.join(format!("{name}.toml"));
    let f = file.to_str().unwrap();
    ok(&["scenario", "init", robot, "-o", f, "--t-end", t_end]);
    let mut text = std::fs::read_to_string(&file).unwrap();
    text = set_key(&text, "algorithms", r#"algorithms = ["adaptive"]"#);
    // The table moves `joints`; the others stay at the posture `mm scenario init` chose
    // (`position` for a constant posture, `centre` for a fixed base's sines.)
    let at = ["\nposition = ", "\ncentre = "]
        .iter()
        .find_map(|k| text.find(k))
        .expect("the arm's posture");
    let line = text[at + 1..].lines().next().unwrap();
    let position = format!("position = {}", line.split_once(" = ").unwrap().1);
    text = set_table(
        &text,
        "arm",
        &format!("kind = \"table\"\nfile = \"excite.csv\"\n{position}\n"),
    );
    text = set_key(&text, "log_interval", "log_interval = 0.01");
    text = set_key(&text, "limits", "limits = false");
    text.push_str("\n[measured]\ntau_std = 0.01\n");
    std::fs::write(&file, text).unwrap();
    file
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The columns `name` of a CSV file with a header line, as numbers.
fn columns(path: &Path, names: &[String]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> = names
        .iter()
        .map(|n| {
            head.iter()
                .position(|h| h == n)
                .unwrap_or_else(|| panic!("no column {n}"))
        })
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    at.iter()
        .map(|&c| rows.iter().map(|r| r[c]).collect())
        .collect()
}

/// The largest |q_d - q_table| of the excited joints over the run, q_d = q - e from the
/// run's measured data and its log (the table repeats every 2 s on a 10 ms grid, as the run
/// logs): the desired motion is the table's, whatever the tracking.
fn playback_error(table: &Path, log: &Path, measured: &Path, joints: &str) -> f64 {
    let joints: Vec<&str> = joints.split(',').collect();
    let cols = |prefix: &str| -> Vec<String> {
        std::iter::once("t".to_string())
            .chain(joints.iter().map(|j| format!("{prefix}{j}")))
            .collect()
    };
    let want = columns(table, &cols("q:"));
    let (q, e) = (columns(measured, &cols("q:")), columns(log, &cols("e:")));
    let per = want[0].iter().filter(|&&t| t < 2.0 - 1e-9).count();
    let mut worst = 0.0f64;
    for (r, &t) in q[0].iter().enumerate() {
        assert!(
            (e[0][r] - t).abs() < 1e-9,
            "the log and the data at other times"
        );
        let k = ((t % 2.0) / 0.01).round() as usize % per;
        for c in 1..=joints.len() {
            worst = worst.max((q[c][r] - e[c][r] - want[c][k]).abs());
        }
    }
    worst
}

/// The excitation table plays back (the run's desired arm motion is the table's, to 1e-9), the
/// run writes data, and every method's identified description round-trips.
#[test]
fn identified_descriptions_load_simulate_and_validate_on_every_robot() {
    for &(robot, joints) in ROBOTS {
        let name = Path::new(robot).file_stem().unwrap().to_str().unwrap();
        let dir = scratch(&format!("round_trip_identify_{name}"));
        let stem = format!("rt_{name}");
        let scenario = excited_scenario(&dir, &stem, robot, joints, "4");
        ok(&["simulate", scenario.to_str().unwrap(), "--quiet"]);
        let data = crate::support::root().join(format!("target/{stem}/adaptive.measured.csv"));
        let log = crate::support::root().join(format!("target/{stem}/adaptive.csv"));
        let played = playback_error(&dir.join("excite.csv"), &log, &data, joints);
        assert!(
            played < 1e-9,
            "{robot}: the desired motion is {played} from the table"
        );
        let d = data.to_str().unwrap();
        let mut written = 0;
        for method in ["ols", "wls", "consistent"] {
            let out = dir.join(format!("id_{method}.json"));
            let o = out.to_str().unwrap();
            let res = mm(&[
                "identify", robot, "--data", d, "--method", method, "-o", o, "--json",
            ]);
            let what = format!("{robot}, {method}");
            let stderr = String::from_utf8_lossy(&res.stderr);
            if !res.status.success() {
                // A fit that cannot be written says which body and why.
                assert!(
                    stderr.starts_with("error: body '") && stderr.lines().count() == 1,
                    "{what}: {stderr}"
                );
                // The fit stands: its results are printed all the same.
                let fit = json(&String::from_utf8_lossy(&res.stdout));
                assert!(fit["rmse_identified"].is_array(), "{what}");
                assert_ne!(method, "consistent", "{what}: {stderr}");
                continue;
            }
            written += 1;
            let fit = json(&String::from_utf8_lossy(&res.stdout));
            // It loads in mm inspect and runs in mm simulate.
            ok(&["inspect", o]);
            let text = std::fs::read_to_string(&scenario).unwrap();
            let again = dir.join(format!("{stem}_{method}.toml"));
            let robot_line = format!("robot = \"{o}\"");
            std::fs::write(&again, set_key(&text, "robot", &robot_line)).unwrap();
            ok(&["simulate", again.to_str().unwrap(), "--quiet"]);
            // --validate on the training data: the fit's RMSE.
            let v = json(&ok(&[
                "identify",
                robot,
                "--validate",
                o,
                "--data",
                d,
                "--json",
            ]));
            let (fitted, validated) = (
                numbers(&fit["rmse_identified"]),
                numbers(&v["rmse_identified"]),
            );
            // Where a body needed a margin, the fit states the written description's RMSE.
            let margins = fit["margins"].as_array().unwrap();
            let want = if margins.is_empty() {
                assert!(fit["rmse_written"].is_null(), "{what}");
                fitted.clone()
            } else {
                numbers(&fit["rmse_written"])
            };
            for (j, (a, b)) in want.iter().zip(&validated).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * a,
                    "{what}: joint {j}: fit RMSE {a}, validated {b} (margins {margins:?})"
                );
            }
            let effect = want
                .iter()
                .zip(&fitted)
                .map(|(w, f)| (w - f).abs() / f)
                .fold(0.0, f64::max);
            // The margins move inertias by 1e-8 of a body's largest second moment: their effect
            // on the fit is far below the noise.
            assert!(
                effect <= 1e-6,
                "{what}: the margins change the RMSE by {effect:e}"
            );
            eprintln!(
                "{what}: written; RMSE {:.3e} .. {:.3e}; {} margin(s), changing the RMSE by {effect:.1e} relative at most",
                fitted.iter().cloned().fold(f64::INFINITY, f64::min),
                fitted.iter().cloned().fold(0.0, f64::max),
                margins.len()
            );
        }
        assert!(written >= 1, "{robot}: no method wrote a description");
    }
}

/// A one-run scenario of `robot` from `mm scenario init` (sampled at 1 kHz, the adaptive
/// law), `t_end` s: its scratch directory, its stem `<prefix>_<robot>` (outputs in
/// `target/<stem>`) and its file `<stem>.toml` there.
fn plain_scenario(prefix: &str, robot: &str, t_end: &str) -> (PathBuf, String, PathBuf) {
    let name = Path::new(robot).file_stem().unwrap().to_str().unwrap();
    let stem = format!("{prefix}_{name}");
    let dir = scratch(&stem);
    let file = dir.join(format!("{stem}.toml"));
    ok(&[
        "scenario",
        "init",
        robot,
        "-o",
        file.to_str().unwrap(),
        "--t-end",
        t_end,
    ]);
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(
        &file,
        set_key(&text, "algorithms", r#"algorithms = ["adaptive"]"#),
    )
    .unwrap();
    (dir, stem, file)
}

/// The lines of a file after its header (a CSV log's rows, a shard's runs), as text (compared
/// exactly).
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(String::from)
        .collect()
}

/// The time of a row (its first field).
fn time(row: &str) -> f64 {
    row.split(',').next().unwrap().parse().unwrap()
}

/// Stopped at 0.3 s with a checkpoint and resumed in another process, every robot's run logs
/// the same rows from the checkpoint on as the run that was not stopped, to the last digit.
#[test]
fn checkpoints_resume_identically_on_every_robot() {
    for &(robot, _) in ROBOTS {
        let (dir, stem, s) = plain_scenario("rt_resume", robot, "0.6");
        let s = s.to_str().unwrap();
        let log = crate::support::root().join(format!("target/{stem}/adaptive.csv"));
        ok(&["simulate", s, "--quiet"]);
        let whole = rows(&log);
        let cp = dir.join("checkpoint.json");
        let c = cp.to_str().unwrap();
        ok(&[
            "simulate",
            s,
            "--quiet",
            "--stop-at",
            "0.3",
            "--checkpoint",
            c,
        ]);
        ok(&["simulate", s, "--quiet", "--resume", c]);
        let resumed = rows(&log);
        assert!(
            (time(&resumed[0]) - 0.3).abs() < 1e-9,
            "{robot}: {}",
            resumed[0]
        );
        let tail: Vec<&String> = whole.iter().filter(|r| time(r) >= 0.3 - 1e-9).collect();
        assert_eq!(tail.len(), resumed.len(), "{robot}");
        for (a, b) in tail.iter().zip(&resumed) {
            assert_eq!(*a, b, "{robot}: the resumed run differs");
        }
    }
}

/// On every robot, a sweep of 4 runs in two shards merges to the same runs and report as the
/// whole sweep.
#[test]
fn sweep_shards_merge_to_the_whole_sweep_on_every_robot() {
    for &(robot, _) in ROBOTS {
        let (dir, _, s) = plain_scenario("rt_sweep", robot, "0.2");
        let s = s.to_str().unwrap();
        let sweep = |out: &Path, shard: Option<&str>| {
            let o = out.to_str().unwrap();
            let mut args = vec!["sweep", s, "--runs", "4", "--quiet", "--out", o];
            if let Some(k) = shard {
                args.extend(["--shard", k]);
            }
            ok(&args);
        };
        let (whole, sharded) = (dir.join("whole"), dir.join("sharded"));
        sweep(&whole, None);
        sweep(&sharded, Some("1/2"));
        sweep(&sharded, Some("2/2"));
        ok(&["sweep", "merge", sharded.to_str().unwrap()]);
        let mut merged: Vec<String> = ["shard-1-of-2.jsonl", "shard-2-of-2.jsonl"]
            .iter()
            .flat_map(|f| rows(&sharded.join(f)))
            .collect();
        let index = |l: &String| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["index"].as_u64().unwrap()
        };
        merged.sort_by_key(index);
        assert_eq!(merged, rows(&whole.join("shard-1-of-1.jsonl")), "{robot}");
        let report = |d: &Path| std::fs::read_to_string(d.join("report.json")).unwrap();
        assert_eq!(report(&sharded), report(&whole), "{robot}");
    }
}

/// Snapshots of generated controller states (after a generated number of updates at generated
/// measurements, on rtr_2_0, omni_3_0 and mecanum_4_0) go through JSON into a fresh controller:
/// the restored controller snapshots the same and its next updates give the same commands, bit
/// for bit.
mod snapshots {
    use crate::support::{adaptive, Mecanum40, Omni30, Rtr20};
    use mm_runtime::control::DynamicGains;
    use mm_runtime::controller::{Measurement, Snapshot};
    use mm_runtime::trajectory::{Circle, ConstantArm};
    use mm_runtime::{ParamSet, RobotModel};
    use proptest::prelude::*;

    fn round_trip<M: RobotModel>(
        model: &M,
        steps: usize,
        seed: &[f64],
    ) -> Result<(), TestCaseError> {
        let d = model.dims();
        let arm_len = d.layout.arm;
        let gains = DynamicGains {
            lambda: vec![2.0; arm_len],
            k0: vec![5.0; d.nz],
            gamma: vec![1.0; d.p_base],
            params: ParamSet::Base,
            natural_gamma: 1.0,
        };
        let (circle, arm) = (Circle::default(), ConstantArm(vec![0.5; arm_len]));
        let a = model.param_values(ParamSet::Base).to_vec();
        let build = || adaptive(model, &circle, &arm, Default::default(), &gains, &a).unwrap();
        let mut ctl = build();
        let meas = |k: usize| -> (Vec<f64>, Vec<f64>) {
            let s = |i: usize| seed[(i + 7 * k) % seed.len()];
            let mut q: Vec<f64> = (0..d.n).map(s).collect();
            q[1] -= 10.0;
            (q, (0..d.nz).map(|i| s(i + 3)).collect())
        };
        for k in 0..steps {
            let (q, z) = meas(k);
            let ok = ctl
                .update(k as f64 * 1e-3, &Measurement { q: &q, z: &z })
                .is_ok();
            // A generated state the controller refuses is not a case (proptest counts them).
            prop_assume!(ok);
        }
        let snap = Snapshot::of(model, &*ctl);
        let back = Snapshot::from_json(&snap.to_json()).unwrap();
        prop_assert_eq!(&back, &snap);
        let mut fresh = build();
        back.restore(model, &mut *fresh).unwrap();
        prop_assert_eq!(Snapshot::of(model, &*fresh), snap);
        for k in steps..steps + 3 {
            let (q, z) = meas(k);
            let t = k as f64 * 1e-3;
            let m = Measurement { q: &q, z: &z };
            let (a, b) = (
                ctl.update(t, &m).map(|c| c.values().to_vec()),
                fresh.update(t, &m).map(|c| c.values().to_vec()),
            );
            match (a, b) {
                (Ok(a), Ok(b)) => prop_assert_eq!(
                    a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
                ),
                (a, b) => prop_assert_eq!(a.is_err(), b.is_err()),
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn snapshots_restore_the_same_controller(
            steps in 1usize..40,
            seed in proptest::collection::vec(-1.5..1.5f64, 11..23),
        ) {
            round_trip(&Rtr20, steps, &seed)?;
            round_trip(&Omni30, steps, &seed)?;
            round_trip(&Mecanum40, steps, &seed)?;
        }
    }
}
