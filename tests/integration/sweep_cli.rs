//! `mm sweep`: a whole sweep and the same sweep in three shards merged give the same runs and
//! report; the same seed reproduces a sweep; bad shard specs and inconsistent merges are
//! one-line errors with exit status 2.

use crate::support::{mm, scratch};
use std::path::{Path, PathBuf};

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/sweep_circle.toml");

fn dir(name: &str) -> PathBuf {
    scratch(&format!("sweep_cli/{name}"))
}

fn ok(args: &[&str]) -> String {
    let out = mm(args);
    assert!(
        out.status.success(),
        "mm {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn one_line_error(args: &[&str]) -> String {
    let out = mm(args);
    assert_eq!(out.status.code(), Some(2), "mm {args:?}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

/// The run lines of a shard file (the header names the shard and differs by design).
fn runs(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(header["kind"], "header");
    lines.map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn sweep(out: &Path, extra: &[&str]) -> String {
    let out = out.to_str().unwrap();
    let mut args = vec![
        "sweep", SCENARIO, "--runs", "6", "--t-end", "3", "--quiet", "--out", out,
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn shards_merge_to_the_whole_sweep() {
    let whole = dir("whole");
    let text = sweep(&whole, &[]);
    assert!(text.contains("6 runs of adaptive"), "{text}");
    let whole_runs = runs(&whole.join("shard-1-of-1.jsonl"));
    assert_eq!(whole_runs.len(), 6);
    for (i, r) in whole_runs.iter().enumerate() {
        assert_eq!(r["index"], i);
        assert!(r["platform_error_norm"].is_number() || r["error"].is_string());
    }
    assert!(whole.join("histogram.png").is_file());

    let sharded = dir("sharded");
    for k in 1..=3 {
        let text = sweep(&sharded, &["--shard", &format!("{k}/3")]);
        assert!(text.contains(&format!("shard {k}/3")), "{text}");
        let part = runs(&sharded.join(format!("shard-{k}-of-3.jsonl")));
        assert_eq!(part.len(), 2);
        for r in &part {
            assert_eq!(r["index"].as_u64().unwrap() % 3, k - 1);
        }
    }
    assert!(
        !sharded.join("report.json").exists(),
        "a slice writes no report"
    );
    let merged_text = ok(&["sweep", "merge", sharded.to_str().unwrap()]);

    let mut merged_runs: Vec<serde_json::Value> = (1..=3)
        .flat_map(|k| runs(&sharded.join(format!("shard-{k}-of-3.jsonl"))))
        .collect();
    merged_runs.sort_by_key(|r| r["index"].as_u64().unwrap());
    assert_eq!(
        merged_runs, whole_runs,
        "per-run results depend on sharding"
    );
    let report = |d: &Path| std::fs::read_to_string(d.join("report.json")).unwrap();
    assert_eq!(report(&sharded), report(&whole));
    assert!(sharded.join("histogram.png").is_file());
    // The same table (the whole run's last line names its files, the merge's its directory).
    let table = |t: &str| t.lines().take(3).collect::<Vec<_>>().join("\n");
    assert_eq!(table(&merged_text), table(&text));

    // A missing slice, a slice given twice, and slices of another sweep are refused.
    let a = sharded.join("shard-1-of-3.jsonl");
    let b = sharded.join("shard-2-of-3.jsonl");
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let e = one_line_error(&["sweep", "merge", a, b]);
    assert!(e.contains("missing") && e.contains("3/3"), "{e}");
    let e = one_line_error(&["sweep", "merge", a, a]);
    assert!(e.contains("twice"), "{e}");
    let other = dir("other-seed");
    sweep(&other, &["--shard", "3/3", "--seed", "9"]);
    let c = other.join("shard-3-of-3.jsonl");
    let e = one_line_error(&["sweep", "merge", a, b, c.to_str().unwrap()]);
    assert!(e.contains("another sweep"), "{e}");
}

#[test]
fn same_seed_reproduces_and_another_differs() {
    let (a, b, c) = (dir("seed-a"), dir("seed-b"), dir("seed-c"));
    sweep(&a, &["--seed", "42"]);
    sweep(&b, &["--seed", "42"]);
    sweep(&c, &["--seed", "43"]);
    let f = |d: &Path| std::fs::read_to_string(d.join("shard-1-of-1.jsonl")).unwrap();
    assert_eq!(f(&a), f(&b));
    assert_ne!(
        runs(&a.join("shard-1-of-1.jsonl")),
        runs(&c.join("shard-1-of-1.jsonl"))
    );
}

#[test]
fn bad_shard_specs_are_one_line_errors() {
    let out = dir("bad");
    let out = out.to_str().unwrap();
    for spec in ["0/3", "4/3", "1/0", "a/b", "2"] {
        let e = one_line_error(&[
            "sweep", SCENARIO, "--runs", "2", "--shard", spec, "--out", out,
        ]);
        assert!(e.contains("--shard") && e.contains(spec), "{e}");
    }
    let e = one_line_error(&["sweep", SCENARIO, "--runs", "0", "--out", out]);
    assert!(e.contains("--runs: need at least one run"), "{e}");
    for t in ["0", "-1", "nan", "inf"] {
        let flag = format!("--tolerance={t}");
        let e = one_line_error(&["sweep", SCENARIO, "--runs", "2", &flag, "--out", out]);
        assert!(e.contains("--tolerance: need a positive value"), "{e}");
    }
    // The table's own keys are named as the table's.
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/rtr_2_0.urdf");
    let text = std::fs::read_to_string(SCENARIO).unwrap().replacen(
        "\nrobot = \"../robots/rtr_2_0.urdf\"",
        &format!("\nrobot = \"{robot}\""),
        1,
    );
    let scratch = scratch("sweep-bad-table");
    for (from, to, message) in [
        (
            "runs = 100",
            "runs = 0",
            "sweep.runs: need at least one run",
        ),
        (
            "tolerance = 1e-2",
            "tolerance = 0.0",
            "sweep.tolerance: need a positive value",
        ),
    ] {
        assert!(
            text.contains(&format!("\n{from}")),
            "{SCENARIO} has no line {from}"
        );
        let bad = scratch.join("bad.toml");
        std::fs::write(
            &bad,
            text.replacen(&format!("\n{from}"), &format!("\n{to}"), 1),
        )
        .unwrap();
        let e = one_line_error(&["sweep", bad.to_str().unwrap(), "--out", out]);
        assert!(e.contains(message), "{from} -> {to}: {e}");
    }
    let e = one_line_error(&["sweep", "merge", out]);
    assert!(e.contains("no shard"), "{e}");
}

/// A scenario whose runs are all kinematic may leave out `[dynamic]`; `mm sweep` of a dynamic
/// controller on it is then refused by name (it would have run on placeholder gains), and a
/// kinematic sweep runs.
#[test]
fn a_sweep_without_gains_is_refused_unless_kinematic() {
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/rtr_2_0.urdf");
    let text = std::fs::read_to_string(SCENARIO).unwrap();
    let (a, b) = (
        text.find("\n[dynamic]").unwrap(),
        text.find("\n[simulation]").unwrap(),
    );
    let text = format!("{}{}", &text[..a], &text[b..])
        .replacen(
            "\nrobot = \"../robots/rtr_2_0.urdf\"",
            &format!("\nrobot = \"{robot}\""),
            1,
        )
        .replacen(
            "\nalgorithms = [\"adaptive\"]",
            "\nalgorithms = [\"kinematic\"]",
            1,
        );
    let scratch = scratch("sweep-no-gains");
    let (file, out) = (scratch.join("kinematic.toml"), scratch.join("out"));
    std::fs::write(&file, &text).unwrap();
    let (file_s, out_s) = (file.to_str().unwrap(), out.to_str().unwrap());
    let e = one_line_error(&["sweep", file_s, "--runs", "2", "--out", out_s]);
    assert!(
        e.contains("sweep.algorithm = \"adaptive\" needs the dynamic controllers' gains")
            && e.contains("no [dynamic] table"),
        "{e}"
    );
    std::fs::write(
        &file,
        text.replacen(
            "\nalgorithm = \"adaptive\"",
            "\nalgorithm = \"kinematic\"",
            1,
        ),
    )
    .unwrap();
    let text = ok(&[
        "sweep", file_s, "--runs", "2", "--t-end", "1", "--out", out_s,
    ]);
    assert!(text.contains("2 runs of kinematic"), "{text}");
}

/// The shipped sweep scenario succeeds by default, with the count docs/guide/sweeps.md quotes.
#[test]
fn the_shipped_sweep_succeeds_as_the_readme_says() {
    let out = dir("shipped");
    let text = ok(&[
        "sweep",
        SCENARIO,
        "--runs",
        "20",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(text.contains("20 runs of adaptive (t_end 40 s"), "{text}");
    assert!(text.contains("19 succeeded"), "{text}");
    let page = crate::readme_results::page_saying(
        "mm sweep scenarios/sweep_circle.toml --runs 20       # 40 s at 1 kHz each: 19 of 20 succeed",
    );
    assert_eq!(
        page.as_deref(),
        Some("docs/guide/sweeps.md"),
        "the sweeps page quotes another count"
    );
}

/// `mm sweep` takes the gain rule and the projection box: the shipped sweep with its K(0) and
/// Gamma left to the rule (`gains = "model"`) and a box, two runs, succeeds, and the header
/// records the scenario it ran.
#[test]
fn a_sweep_takes_the_gain_rule() {
    let out = dir("rule");
    let text = std::fs::read_to_string(SCENARIO)
        .unwrap()
        .replace(
            "k0_wheels = 300.0\nk0_arm = 20.0\ngamma = 1.0\n",
            "gains = \"model\"\nprojection = 1.0\n",
        )
        .replace(
            "robot = \"../robots/rtr_2_0.urdf\"",
            &format!(
                "robot = {:?}",
                crate::support::root().join("robots/rtr_2_0.urdf")
            ),
        );
    assert!(text.contains("gains = \"model\""));
    let path = out.join("rule.toml");
    std::fs::write(&path, text).unwrap();
    let report = ok(&[
        "sweep",
        path.to_str().unwrap(),
        "--runs",
        "2",
        "--t-end",
        "5",
        "--quiet",
        "--out",
        out.join("runs").to_str().unwrap(),
    ]);
    assert!(report.contains("2 runs of adaptive (t_end 5 s"), "{report}");
    assert!(report.contains("0 stopped with an error"), "{report}");
}
