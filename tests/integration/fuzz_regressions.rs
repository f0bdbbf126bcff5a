//! Regressions of the fuzz targets in `fuzz/` (see fuzz/README.md).
//!
//! * Every input of the committed, minimized corpus (`fuzz/corpus/urdf_pipeline`,
//!   `fuzz/corpus/json_pipeline`) goes through the same pipeline as the fuzz targets: parse,
//!   build the mechanism, and for the ones that validate and are small derive the model and emit
//!   its code. Nothing may panic, and every error is one line.
//! * Every input of the input-format targets' corpora (`scenario_toml`, `identify_csv`,
//!   `excite_table`, `snapshot_json`) goes through the very code those targets run
//!   (`fuzz/fuzz_targets/inputs.rs`, included here): nothing may panic, every error is one
//!   line, and what parses gives finite numbers.
//! * Inputs the fuzzer or the review around it found, minimized, each with the outcome it must
//!   have now. The description targets' runs recorded in fuzz/README.md found no panic (the
//!   identification target found one silently wrong result, the last case below); the cases are the
//!   edge cases around the faults fixed alongside them (quadratic and cubic work, recursion),
//!   small enough for the default run; the large versions are in tests/integration/limits.rs.

use mm_codegen::{mechanism, Error, Model, Result};
use std::path::{Path, PathBuf};

/// Model derivations in the corpus replay are limited to this many coordinates (`rtr_2_0` has
/// 8), to keep the default run short; the fuzz targets go to 12.
const MAX_MODEL_COORDS: usize = 8;

/// The URDF files a JSON corpus entry may reference, served by name as the fuzz target does.
fn referenced(path: &Path) -> Result<String> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    for dir in ["robots", "tests/fixtures/errors"] {
        let p = Path::new(dir).join(name);
        if p.is_file() {
            return std::fs::read_to_string(&p).map_err(|e| Error::Io {
                path: p.clone(),
                message: e.to_string(),
            });
        }
    }
    Err(Error::Io {
        path: path.to_path_buf(),
        message: "No such file or directory (os error 2)".into(),
    })
}

/// The fuzz targets' pipeline; returns the error message, or `None` if the description is valid.
fn pipeline(desc: Result<mm_codegen::Description>) -> Option<String> {
    let mech = match desc.and_then(|d| mechanism::build(&d)) {
        Ok(m) => m,
        Err(e) => return Some(e.to_string()),
    };
    assert!(mech.coords.len() >= 5 && mech.coords.len() <= mechanism::MAX_COORDINATES);
    assert_eq!(mech.bodies.len() + 2, mech.coords.len());
    if mech.coords.len() <= MAX_MODEL_COORDS {
        let model = Model::build(mech);
        let opts = mm_codegen::emit::EmitOptions {
            type_name: "Fuzzed".into(),
            runtime: "::mm_runtime".into(),
            source: "fuzz input".into(),
        };
        assert!(!mm_codegen::emit::emit(&model, &opts).is_empty());
    }
    None
}

fn urdf(text: &str) -> Option<String> {
    pipeline(mm_codegen::parse_description(
        text,
        Path::new("fuzz/input.urdf"),
    ))
}

fn json(text: &str) -> Option<String> {
    pipeline(mm_codegen::json::parse_json(
        text,
        Path::new("robots/input.json"),
        &referenced,
    ))
}

/// The committed corpus of a fuzz target, sorted; at least `least` inputs.
fn corpus_of(target: &str, least: usize) -> Vec<PathBuf> {
    let dir = Path::new("fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(
        files.len() >= least,
        "{}: {} files",
        dir.display(),
        files.len()
    );
    files
}

fn corpus(target: &str) -> Vec<PathBuf> {
    corpus_of(target, 51)
}

fn replay(target: &str, run: fn(&str) -> Option<String>) {
    let (mut valid, mut invalid) = (0, 0);
    for f in corpus(target) {
        let bytes = std::fs::read(&f).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let outcome = std::panic::catch_unwind(|| run(&text))
            .unwrap_or_else(|_| panic!("{} panicked", f.display()));
        match outcome {
            None => valid += 1,
            Some(message) => {
                assert!(
                    !message.contains('\n') && !message.is_empty(),
                    "{}: {message:?}",
                    f.display()
                );
                invalid += 1;
            }
        }
    }
    println!("{target}: {valid} valid, {invalid} refused");
    assert!(valid > 0 && invalid > 0);
}

#[test]
fn the_urdf_corpus_replays_without_panics() {
    replay("urdf_pipeline", urdf);
}

#[test]
fn the_json_corpus_replays_without_panics() {
    replay("json_pipeline", json);
}

/// The input-format targets' pipelines, the same code as the fuzz targets run.
#[path = "../../fuzz/fuzz_targets/inputs.rs"]
mod inputs;

/// Replays every committed input of an input-format target's corpus through its pipeline (each
/// pipeline asserts its own invariants: finite results, what is read is what is written).
fn replay_inputs(target: &str, run: &dyn Fn(&[u8])) {
    let files = corpus_of(target, 20);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&bytes))).is_err() {
            panic!("{} panicked", f.display());
        }
    }
    println!("{target}: {} inputs replayed", files.len());
}

#[test]
fn the_scenario_corpus_replays_without_panics() {
    let root = crate::support::root();
    replay_inputs("scenario_toml", &|b| inputs::scenario_toml(root, b));
}

#[test]
fn the_identification_csv_corpus_replays_without_panics() {
    replay_inputs("identify_csv", &inputs::identify_csv);
}

#[test]
fn the_excitation_table_corpus_replays_without_panics() {
    replay_inputs("excite_table", &inputs::excite_table);
}

#[test]
fn the_snapshot_corpus_replays_without_panics() {
    let root = crate::support::root();
    replay_inputs("snapshot_json", &|b| inputs::snapshot_json(root, b));
}

/// A valid base with `extra` links and joints, as a URDF.
fn base(extra: &str) -> String {
    let wheel = |side: &str, y: f64| {
        format!(
            r#"<link name="wheel_{side}"><inertial><mass value="1"/><inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0026"/></inertial>
<collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.1" length="0.02"/></geometry></collision></link>
<joint name="wheel_{side}_joint" type="continuous"><parent link="base_link"/><child link="wheel_{side}"/><origin xyz="0 {y} 0.1"/><axis xyz="0 1 0"/></joint>
"#
        )
    };
    format!(
        "<robot name=\"r\"><link name=\"base_link\"><inertial><mass value=\"10\"/><inertia ixx=\"0.5\" ixy=\"0\" ixz=\"0\" iyy=\"0.6\" iyz=\"0\" izz=\"0.8\"/></inertial></link>\n{}{}{extra}</robot>",
        wheel("right", -0.2),
        wheel("left", 0.2)
    )
}

fn arm(name: &str, parent: &str, kind: &str, tail: &str) -> String {
    format!(
        "<link name=\"{name}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n<joint name=\"{name}_joint\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{name}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>{tail}</joint>\n"
    )
}

/// Mimic values follow chains of mimic joints, leaders later in the file than their followers
/// included (the values are now memoized and iterative: same results).
#[test]
fn mimic_chains_in_any_order_get_their_values() {
    let text = base(
        &[
            arm(
                "c",
                "base_link",
                "revolute",
                "<mimic joint=\"b_joint\" multiplier=\"2\" offset=\"0.1\"/>",
            ),
            arm(
                "b",
                "base_link",
                "revolute",
                "<mimic joint=\"a_joint\" multiplier=\"3\" offset=\"0.2\"/>",
            ),
            arm("a", "base_link", "revolute", ""),
            arm(
                "d",
                "base_link",
                "revolute",
                "<mimic joint=\"c_joint\" multiplier=\"-1\"/>",
            ),
        ]
        .concat(),
    );
    let desc = mm_codegen::parse_description(&text, Path::new("mimic.urdf")).unwrap();
    let mech = mechanism::build(&desc).unwrap();
    let value = |j: &str| mech.locked.iter().find(|l| l.joint == j).unwrap().value;
    // a moves (at zero for the lock): b = 0.2, c = 2 * 0.2 + 0.1, d = -c.
    assert_eq!(mech.coords.len(), 6);
    assert!((value("b_joint") - 0.2).abs() < 1e-15);
    assert!((value("c_joint") - 0.5).abs() < 1e-15);
    assert!((value("d_joint") + 0.5).abs() < 1e-15);
}

/// A leader locked by the lock table gives its value to the chain; a mimic leader that is
/// itself locked by the table counts with its locked value, not its mimic value.
#[test]
fn locked_leaders_give_their_values() {
    let links = [
        r#"{"name":"base","inertial":{"mass":10,"inertia":{"ixx":0.5,"iyy":0.6,"izz":0.8}}}"#,
        r#"{"name":"wr","inertial":{"mass":1,"inertia":{"ixx":0.0026,"iyy":0.005,"izz":0.0026}},"collision":[{"cylinder":{"radius":0.1,"length":0.02},"origin":{"rpy":[1.5707963267948966,0,0]}}]}"#,
        r#"{"name":"wl","inertial":{"mass":1,"inertia":{"ixx":0.0026,"iyy":0.005,"izz":0.0026}},"collision":[{"cylinder":{"radius":0.1,"length":0.02},"origin":{"rpy":[1.5707963267948966,0,0]}}]}"#,
        r#"{"name":"a","inertial":{"mass":1,"inertia":{"ixx":0.01,"iyy":0.01,"izz":0.01}}}"#,
        r#"{"name":"b","inertial":{"mass":1,"inertia":{"ixx":0.01,"iyy":0.01,"izz":0.01}}}"#,
        r#"{"name":"c","inertial":{"mass":1,"inertia":{"ixx":0.01,"iyy":0.01,"izz":0.01}}}"#,
    ];
    let joints = [
        r#"{"name":"wr_joint","type":"continuous","parent":"base","child":"wr","origin":{"xyz":[0,-0.2,0.1]},"axis":[0,1,0]}"#,
        r#"{"name":"wl_joint","type":"continuous","parent":"base","child":"wl","origin":{"xyz":[0,0.2,0.1]},"axis":[0,1,0]}"#,
        r#"{"name":"a_joint","type":"revolute","parent":"base","child":"a","axis":[0,0,1]}"#,
        r#"{"name":"b_joint","type":"revolute","parent":"base","child":"b","axis":[0,0,1],"mimic":{"joint":"a_joint","multiplier":2}}"#,
        r#"{"name":"c_joint","type":"revolute","parent":"base","child":"c","axis":[0,0,1],"mimic":{"joint":"b_joint","offset":1}}"#,
    ];
    let text = |lock: &str| {
        format!(
            "{{\"links\":[{}],\"joints\":[{}],\"lock\":{{{lock}}}}}",
            links.join(","),
            joints.join(",")
        )
    };
    let values = |lock: &str| {
        let desc =
            mm_codegen::json::parse_json(&text(lock), Path::new("m.json"), &referenced).unwrap();
        let mech = mechanism::build(&desc).unwrap();
        let v = |j: &str| mech.locked.iter().find(|l| l.joint == j).map(|l| l.value);
        (v("a_joint"), v("b_joint"), v("c_joint"))
    };
    assert_eq!(values(""), (None, Some(0.0), Some(1.0)));
    assert_eq!(
        values("\"a_joint\":0.25"),
        (Some(0.25), Some(0.5), Some(1.5))
    );
    assert_eq!(values("\"b_joint\":-3"), (None, Some(-3.0), Some(-2.0)));
}

/// The loop of mimic joints reported is the one met from the first joint in file order, as
/// before the loop check became linear; a chain that runs into a loop reports from its start.
#[test]
fn mimic_loops_are_reported_from_the_first_joint() {
    let text = base(
        &[
            arm("a", "base_link", "revolute", "<mimic joint=\"b_joint\"/>"),
            arm("b", "base_link", "revolute", "<mimic joint=\"c_joint\"/>"),
            arm("c", "base_link", "revolute", "<mimic joint=\"b_joint\"/>"),
        ]
        .concat(),
    );
    assert_eq!(
        urdf(&text).unwrap(),
        "fuzz/input.urdf: joint 'a_joint': mimic joints follow each other in a loop: 'a_joint' -> 'b_joint' -> 'c_joint' -> 'b_joint'"
    );
}

/// Casters on casters are locked (the caster detection became one pass in depth-first order).
#[test]
fn casters_on_casters_are_locked() {
    let text = base(
        &[
            arm("swivel", "base_link", "continuous", ""),
            arm("roller", "swivel", "continuous", "").replace("0 0 1", "0 1 0"),
            arm("lift", "roller", "prismatic", ""),
            arm("spin", "lift", "continuous", ""),
        ]
        .concat(),
    );
    let desc = mm_codegen::parse_description(&text, Path::new("c.urdf")).unwrap();
    let mech = mechanism::build(&desc).unwrap();
    let locked: Vec<&str> = mech.locked.iter().map(|l| l.joint.as_str()).collect();
    // `spin` is on a moving body (the lift), so it is a manipulator joint.
    assert_eq!(locked, ["swivel_joint", "roller_joint"]);
    assert_eq!(
        mech.coords[5..],
        ["lift_joint".to_string(), "spin_joint".to_string()]
    );
}

/// An element or attribute name over the checker's limit is refused with its position (urdf-rs
/// refused it without one).
#[test]
fn overlong_names_are_refused() {
    let text = format!("<robot name=\"r\"><{}/></robot>", "x".repeat(70_000));
    assert_eq!(
        urdf(&text).unwrap(),
        format!(
            "fuzz/input.urdf: line 1, column 18: the name '{}...' is longer than the limit of 65536 bytes",
            "x".repeat(40)
        )
    );
}

/// Found by the `identify_csv` target: a torque of -4.2e248 (finite, so the reader takes it)
/// made the least-squares fit's RMSE infinite, reported as a result. The fit now refuses
/// numbers whose squares overflow, naming the largest (after the derivative filter).
#[test]
fn an_identification_file_too_large_to_fit_is_refused() {
    let path = Path::new("tests/fixtures/fuzz/identify_csv_overflow.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let model = &mm_tool::compiled::Rtr20;
    let data = mm_tool::identify::parse_csv(&text, path, model).unwrap();
    let Err(err) =
        mm_tool::identify::identify(model, data, mm_tool::identify::Method::Ols, None, path)
    else {
        panic!("the fit is refused");
    };
    let err = err.to_string();
    assert!(
        err.contains("too large to fit in floating point") && err.contains("e248"),
        "{err}"
    );
}

/// Found by the snapshot corpus's replay: a snapshot's own strings (its checksum, its robot
/// name) went into the error verbatim, so a file holding a newline made a multi-line error. They
/// are escaped now.
#[test]
fn a_snapshot_error_is_one_line_whatever_the_file_holds() {
    let root = crate::support::root();
    // A snapshot of fuzz/snapshot_scenario.toml's controller (the snapshot target's seed).
    let text = std::fs::read_to_string(root.join("fuzz/snapshot_seed.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["checksum"] = "bad\nsum".into();
    let snap = mm_runtime::controller::Snapshot::from_json(&v.to_string()).unwrap();
    let err = std::panic::catch_unwind(|| inputs::snapshot_json(root, v.to_string().as_bytes()));
    assert!(err.is_ok(), "the pipeline panicked");
    // And directly: the checksum's newline is escaped.
    let prep = mm_tool::scenario::load(&root.join("fuzz/snapshot_scenario.toml")).unwrap();
    let study = prep.study_for(&crate::support::Rtr20).unwrap();
    let setup =
        mm_runtime::study::run_setup(&crate::support::Rtr20, &study, &study.runs[0]).unwrap();
    let (mm_tool::scenario::AnyTrajectory::Circle(c), mm_tool::scenario::AnyArm::Constant(a)) =
        (&prep.trajectory, &prep.arm)
    else {
        panic!("a circle and a constant arm");
    };
    let mut ctl = setup
        .controller(
            &study,
            c,
            a,
            study.runs[0].algorithm,
            mm_runtime::controller::Limits::none(),
        )
        .unwrap();
    let e = snap
        .restore(&crate::support::Rtr20, &mut *ctl)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("checksum bad\\nsum does not match") && !e.contains('\n'),
        "{e}"
    );
}
