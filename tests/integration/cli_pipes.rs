//! Every subcommand of the command line, the way scripts and shells run it:
//!
//! * with its output piped into a reader that is already gone (`mm inspect ... | head -1` once
//!   head has exited): it ends quietly, with no message and no panic, and the conventional
//!   status 141 (128 + SIGPIPE);
//! * with its output piped into a reader that reads its first 4 KiB and then closes, mid-stream
//!   (the commands whose output is larger than a pipe holds): the same;
//! * with its standard input closed (a pipe whose writer is gone): it runs as usual (no command
//!   reads standard input);
//! * with standard output closed at the start (`>&-`): a Rust program's runtime reopens it on
//!   /dev/null, so the command runs as with `> /dev/null`: status 0, nothing on standard error;
//! * with an output path it cannot write (a path below a regular file, which no user, root
//!   included, can create): one line on standard error that names the path, status 2;
//!
//! each under a time limit ([`LIMIT`]), so that a hang fails the test instead of stalling it.

use crate::support::{mm_command, root, scratch};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The wall-clock limit of every command here (each takes well under a second or two).
const LIMIT: Duration = Duration::from_secs(120);

/// What a command did: its exit status (`None`: killed by a signal), stdout and stderr.
struct Ran {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs `cmd` to its end or kills it at [`LIMIT`] (a failure naming the command).
fn within_limit(mut cmd: Command, what: &str) -> Ran {
    let mut child = cmd
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    // Drain stderr on a thread so that a chatty command cannot block on a full pipe.
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let mut out = child.stdout.take();
    let out_reader = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(o) = out.as_mut() {
            let _ = std::io::Read::read_to_string(o, &mut s);
        }
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("{what}: still running after {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Ran {
        code: status.code(),
        stdout: out_reader.join().unwrap(),
        stderr: reader.join().unwrap(),
    }
}

/// The inputs the commands read, written once into a scratch directory.
struct Inputs {
    dir: std::path::PathBuf,
    scenario: String,
    states: String,
    log: String,
    measured: String,
    sweep_out: String,
}

/// The inputs, in the scratch directory `name` (each test its own: they run in parallel); the
/// scenario's outputs go to `target/<name>`.
fn inputs(name: &str) -> Inputs {
    let dir = scratch(name);
    let states = dir.join("states.json");
    let state = serde_json::json!({ "q": vec![0.1; 8], "z": vec![0.2; 5], "zd": vec![0.0; 5],
        "zd_dot": vec![0.0; 5] });
    std::fs::write(
        &states,
        serde_json::json!({ "states": [state] }).to_string(),
    )
    .unwrap();
    // A short scenario of one run (so that it can stop at a checkpoint) that also writes
    // measured data.
    let scenario = dir.join(format!("{name}.toml"));
    let s = scenario.to_str().unwrap().to_string();
    let init = mm_command()
        .args(["scenario", "init", "robots/rtr_2_0.urdf", "-o", &s])
        .args(["--t-end", "0.5"])
        .output()
        .unwrap();
    assert!(
        init.status.success(),
        "{}",
        String::from_utf8_lossy(&init.stderr)
    );
    let mut text = std::fs::read_to_string(&scenario).unwrap().replace(
        r#"algorithms = ["adaptive", "kinematic"]"#,
        r#"algorithms = ["adaptive"]"#,
    );
    text.push_str("\n[measured]\ntau_std = 0.01\n");
    std::fs::write(&scenario, text).unwrap();
    let run = mm_command()
        .args(["simulate", &s, "--quiet"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = root().join("target").join(name);
    let sweep_out = dir.join("sweep");
    let sweep = mm_command()
        .args([
            "sweep", &s, "--runs", "2", "--t-end", "0.2", "--quiet", "--out",
        ])
        .arg(&sweep_out)
        .output()
        .unwrap();
    assert!(
        sweep.status.success(),
        "{}",
        String::from_utf8_lossy(&sweep.stderr)
    );
    Inputs {
        scenario: s,
        states: states.to_str().unwrap().into(),
        log: out.join("adaptive.csv").to_str().unwrap().into(),
        measured: out.join("adaptive.measured.csv").to_str().unwrap().into(),
        sweep_out: sweep_out.to_str().unwrap().into(),
        dir,
    }
}

/// Every subcommand, with its output files (if any) below `out`.
fn cases(i: &Inputs, out: &Path) -> Vec<Vec<String>> {
    let o = |name: &str| out.join(name).to_str().unwrap().to_string();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&["inspect", "robots/rtr_2_0.urdf"]),
        v(&["inspect", "robots/tiago_no_hand.urdf", "--json"]),
        v(&["generate", "robots/rtr_2_0.urdf", "-o", &o("model.rs")]),
        v(&["eval", "robots/rtr_2_0.urdf", "--states", &i.states]),
        v(&[
            "scenario",
            "init",
            "robots/rtr_2_0.urdf",
            "-o",
            &o("s.toml"),
        ]),
        v(&["simulate", &i.scenario, "--quiet"]),
        v(&["simulate", &i.scenario, "--quiet", "--stop-at", "0.2"])
            .into_iter()
            .chain(v(&["--checkpoint", &o("cp.json")]))
            .collect(),
        v(&[
            "sweep",
            &i.scenario,
            "--runs",
            "1",
            "--t-end",
            "0.1",
            "--quiet",
        ])
        .into_iter()
        .chain(v(&["--out", &o("sweep")]))
        .collect(),
        v(&["sweep", "merge", &i.sweep_out, "--out", &o("merged")]),
        v(&["animate", &i.log, "-o", &o("run.gif"), "--seconds", "0.2"]),
        v(&[
            "identify",
            "robots/rtr_2_0.urdf",
            "--data",
            &i.measured,
            "--method",
            "consistent",
        ])
        .into_iter()
        .chain(v(&["-o", &o("id.json")]))
        .collect(),
        v(&["excite", "robots/rtr_2_0.urdf", "--joints", "theta1,theta2"])
            .into_iter()
            .chain(v(&[
                "--period",
                "2",
                "--evaluations",
                "5",
                "-o",
                &o("ex.csv"),
            ]))
            .collect(),
    ]
}

#[test]
fn every_command_ends_quietly_on_a_closed_pipe_and_runs_without_stdin() {
    let i = inputs("cli_pipes");
    let out = i.dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for args in cases(&i, &out) {
        let what = format!("mm {}", args.join(" "));
        // Standard output: a pipe whose reader was closed before the start.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let mut cmd = mm_command();
        cmd.args(&args).stdout(Stdio::from(writer));
        let ran = within_limit(cmd, &what);
        assert_eq!(ran.code, Some(141), "{what}: {}", ran.stderr);
        assert!(ran.stderr.is_empty(), "{what}: {}", ran.stderr);
        // Standard input: a pipe whose writer is gone.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(writer);
        let mut cmd = mm_command();
        cmd.args(&args)
            .stdin(Stdio::from(reader))
            .stdout(Stdio::piped());
        let ran = within_limit(cmd, &what);
        assert_eq!(ran.code, Some(0), "{what} without stdin: {}", ran.stderr);
        assert!(!ran.stderr.contains("panicked"), "{what}: {}", ran.stderr);
    }
}

/// Commands whose output is larger than a pipe's buffer (64 KiB), read for 4 KiB and closed.
#[test]
fn a_reader_that_closes_mid_stream_ends_the_command_quietly() {
    // 100 states of rtr_2_0 for mm eval (about 2 KB of JSON each).
    let dir = scratch("cli_mid_stream");
    let state = serde_json::json!({ "q": vec![0.1; 8], "z": vec![0.2; 5], "zd": vec![0.0; 5],
        "zd_dot": vec![0.0; 5] });
    let states = dir.join("states.json");
    std::fs::write(
        &states,
        serde_json::json!({ "states": vec![state; 100] }).to_string(),
    )
    .unwrap();
    let st = states.to_str().unwrap();
    for args in [
        vec!["inspect", "robots/tiago_dual.json", "--emit-json"],
        vec!["eval", "robots/rtr_2_0.urdf", "--states", st],
    ] {
        let what = format!("mm {}", args.join(" "));
        let mut child = mm_command()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The first 4 KiB, then the pipe closed.
        let mut out = child.stdout.take().unwrap();
        let mut first = [0u8; 4096];
        std::io::Read::read_exact(&mut out, &mut first).unwrap();
        drop(out);
        let start = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            assert!(start.elapsed() < LIMIT, "{what}: still running");
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(141), "{what}: {err}");
        // (The description's own warnings aside.)
        assert!(
            err.lines().all(|l| l.starts_with("warning: ")),
            "{what}: {err}"
        );
    }
}

/// Standard output closed at the start: the commands run, discarding their output.
#[test]
fn a_closed_standard_output_is_dev_null() {
    let dir = scratch("cli_closed_stdout");
    let generated = dir.join("model.rs");
    let script = format!(
        "exec \"$0\" generate robots/rtr_2_0.urdf -o {} >&-",
        generated.display()
    );
    let mut cmd = Command::new("sh");
    cmd.args(["-c", &script, env!("CARGO_BIN_EXE_mm")])
        .current_dir(root())
        .stdout(Stdio::piped());
    let ran = within_limit(cmd, "mm generate >&-");
    assert_eq!(ran.code, Some(0), "{}", ran.stderr);
    assert!(ran.stderr.is_empty(), "{}", ran.stderr);
    assert!(generated.is_file());
    let mut cmd = Command::new("sh");
    cmd.args([
        "-c",
        "exec \"$0\" inspect robots/rtr_2_0.urdf >&-",
        env!("CARGO_BIN_EXE_mm"),
    ])
    .current_dir(root())
    .stdout(Stdio::piped());
    let ran = within_limit(cmd, "mm inspect >&-");
    assert_eq!(ran.code, Some(0), "{}", ran.stderr);
    assert!(ran.stderr.is_empty(), "{}", ran.stderr);
}

#[test]
fn every_command_that_writes_names_an_output_it_cannot_write() {
    let i = inputs("cli_unwritable");
    // A regular file: nothing can be created below it.
    let file = i.dir.join("a_file");
    std::fs::write(&file, "").unwrap();
    let blocked = file.join("out");
    let mut writing = 0;
    for args in cases(&i, &blocked) {
        if !args.iter().any(|a| a.contains("a_file")) {
            continue;
        }
        writing += 1;
        let what = format!("mm {}", args.join(" "));
        let mut cmd = mm_command();
        cmd.args(&args).stdout(Stdio::piped());
        let ran = within_limit(cmd, &what);
        assert_eq!(ran.code, Some(2), "{what}: {}{}", ran.stdout, ran.stderr);
        let lines: Vec<&str> = ran.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{what}: {}", ran.stderr);
        assert!(
            lines[0].starts_with("error: ") && lines[0].contains("a_file/out"),
            "{what}: {}",
            lines[0]
        );
    }
    // generate, scenario init, simulate --checkpoint, sweep, sweep merge, animate, identify,
    // excite.
    assert_eq!(writing, 8);
}
