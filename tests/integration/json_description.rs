//! The JSON description format against URDF.
//!
//! `robots/rtr_2_0.json` describes the paper's robot on its own (links and joints, no reference
//! to the URDF); it must give the same model as `robots/rtr_2_0.urdf`. A JSON file that references
//! the URDF must give the same model too, and its `inertials` and `platform.wheel_radius`
//! overrides must change exactly what they name.

use mm_codegen::model::Evaluation;
use mm_codegen::sampling::SplitMix;
use mm_codegen::{load_model, mechanism, parse_description, Model, ParamSet};
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-12;

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots")
}

fn urdf_model() -> Model {
    load_model(robots().join("rtr_2_0.urdf")).expect("rtr_2_0.urdf loads")
}

/// Builds the model of JSON text as if it were the file `robots/<name>` (so that a referenced
/// `rtr_2_0.urdf` is found next to it).
fn json_model_text(text: &str, name: &str) -> Model {
    let path = robots().join(name);
    let desc = parse_description(text, &path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mech = mechanism::build(&desc).unwrap_or_else(|e| panic!("{name}: {e}"));
    Model::build(mech)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Asserts `a == b` elementwise to `TOL` relative to the larger magnitude of the two.
fn assert_close(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: sizes differ");
    let scale = max_abs(a).max(max_abs(b)).max(1e-300);
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= TOL * scale,
            "{what}[{k}]: {x} vs {y} (scale {scale})"
        );
    }
}

/// Random inputs `[q, z, zd, zd_dot, e_z]` with q inside the mechanism's joint limits.
fn random_inputs(model: &Model, rng: &mut SplitMix) -> Vec<f64> {
    let layout = model.layout();
    let mech = &model.mechanism;
    let mut v = vec![
        rng.uniform(-3.0, 3.0),
        rng.uniform(-3.0, 3.0),
        rng.uniform(-4.0, 4.0),
    ];
    for i in 3..layout.n_q {
        let limits = mech.bodies[i - 2].joint.as_ref().and_then(|j| j.limits);
        let (lo, hi) = limits.map_or((-4.0, 4.0), |[lo, hi]| (lo, hi));
        v.push(rng.uniform(lo, hi));
    }
    while v.len() < layout.len() {
        v.push(rng.uniform(-2.0, 2.0));
    }
    v
}

fn eval(model: &Model, set: ParamSet, inputs: &[f64]) -> Evaluation<f64> {
    model
        .closed_evaluator()
        .eval(set, inputs, &model.param_values)
}

/// Everything the two models must share: names, parameters, platform, locked joints, and the
/// evaluated quantities at random states.
fn assert_same_model(a: &Model, b: &Model) {
    let (ma, mb) = (&a.mechanism, &b.mechanism);
    assert_eq!(ma.name, mb.name, "robot name");
    assert_eq!(ma.root_link, mb.root_link, "root link");
    assert_eq!(ma.coords, mb.coords, "coordinates");
    assert_eq!(ma.z_names(), mb.z_names(), "z names");
    let links = |m: &mm_codegen::Mechanism| -> Vec<(String, Vec<String>)> {
        m.bodies
            .iter()
            .map(|b| (b.name.clone(), b.links.clone()))
            .collect()
    };
    assert_eq!(links(ma), links(mb), "bodies and merged links");
    assert_eq!(a.param_names, b.param_names, "parameter names");
    assert_close("parameter values", &a.param_values, &b.param_values);

    let (pa, pb) = (&ma.platform, &mb.platform);
    assert_eq!(pa.wheels, pb.wheels, "drive wheels");
    assert!(
        (pa.radius - pb.radius).abs() <= TOL * pa.radius,
        "wheel radius"
    );
    assert!((pa.track - pb.track).abs() <= TOL * pa.track, "track");
    for i in 0..2 {
        assert!(
            (pa.centres[i] - pb.centres[i]).norm() <= TOL,
            "wheel centre {i}"
        );
        assert!((pa.axes[i] - pb.axes[i]).norm() <= TOL, "wheel axis {i}");
    }
    let locked = |m: &mm_codegen::Mechanism| -> Vec<(String, f64, String)> {
        m.locked
            .iter()
            .map(|l| (l.joint.clone(), l.value, format!("{:?}", l.reason)))
            .collect()
    };
    assert_eq!(locked(ma), locked(mb), "locked joints");

    assert_eq!(
        a.base_param_names(),
        b.base_param_names(),
        "base parameters"
    );
    assert_eq!(a.property2.c_k_is_zero, b.property2.c_k_is_zero, "C_k");

    let mut rng = SplitMix::new(0x6a50_0001);
    for s in 0..6 {
        let inputs = random_inputs(a, &mut rng);
        let (ea, eb) = (
            eval(a, ParamSet::Standard, &inputs),
            eval(b, ParamSet::Standard, &inputs),
        );
        assert_close(&format!("Gbar, state {s}"), &ea.gbar, &eb.gbar);
        assert_close(&format!("Q*, state {s}"), &ea.q_star, &eb.q_star);
        assert_close(&format!("C*, state {s}"), &ea.c_star, &eb.c_star);
        assert_close(&format!("D*, state {s}"), &ea.d_star, &eb.d_star);
        assert_close(&format!("B*, state {s}"), &ea.b_star, &eb.b_star);
        assert_close(&format!("Y_k, state {s}"), &ea.y_k, &eb.y_k);
        let (ba, bb) = (
            eval(a, ParamSet::Base, &inputs),
            eval(b, ParamSet::Base, &inputs),
        );
        assert_close(&format!("base Y_k, state {s}"), &ba.y_k, &bb.y_k);
    }
}

#[test]
fn self_contained_json_gives_the_urdf_model() {
    let path = robots().join("rtr_2_0.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(
        v.get("urdf").is_none(),
        "rtr_2_0.json must describe the robot on its own"
    );
    assert!(v["links"].as_array().is_some_and(|l| !l.is_empty()));
    assert!(v["joints"].as_array().is_some_and(|j| !j.is_empty()));

    let json = load_model(&path).expect("rtr_2_0.json loads");
    let urdf = urdf_model();
    assert_same_model(&urdf, &json);

    // And it is the paper's robot, not merely something both files agree on.
    let m = &json.mechanism;
    assert_eq!(
        m.coords,
        [
            "x",
            "y",
            "theta",
            "wheel_right_joint",
            "wheel_left_joint",
            "theta1",
            "theta2",
            "theta3"
        ]
    );
    assert_eq!(m.platform.radius, 2.0);
    assert!((m.platform.track - 2.0).abs() < 1e-15);
    let mut locked: Vec<&str> = m.locked.iter().map(|l| l.joint.as_str()).collect();
    locked.sort_unstable();
    assert_eq!(locked, ["caster_swivel_joint", "caster_wheel_joint"]);
    // chassis + battery + caster: 30 + 8 + 0.5 + 0.3 kg.
    assert!((json.param_values[0] - 38.8).abs() < 1e-12);
}

#[test]
fn json_referencing_the_urdf_gives_the_urdf_model() {
    // A real file in a temporary directory next to a copy of the URDF.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "json_description_{}_{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(robots().join("rtr_2_0.urdf"), dir.join("rtr_2_0.urdf")).unwrap();
    let json_path = dir.join("referencing.json");
    std::fs::write(&json_path, r#"{ "urdf": "rtr_2_0.urdf" }"#).unwrap();
    let referencing = load_model(&json_path).expect("referencing JSON loads");
    std::fs::remove_dir_all(&dir).ok();

    let urdf = urdf_model();
    assert_same_model(&urdf, &referencing);
    assert_eq!(referencing.mechanism.source, json_path);
}

/// Standard parameters of one link alone at its body's frame: mass `m`, mass centre `c`,
/// inertia `ic` about the mass centre (axes parallel to the body frame).
fn link_params(m: f64, c: [f64; 3], ic: [[f64; 3]; 3]) -> [f64; 10] {
    let [x, y, z] = c;
    // Parallel-axis theorem: I_o = I_c + m (|c|^2 1 - c c^T).
    [
        m,
        m * x,
        m * y,
        m * z,
        ic[0][0] + m * (y * y + z * z),
        ic[0][1] - m * x * y,
        ic[1][1] + m * (x * x + z * z),
        ic[0][2] - m * x * z,
        ic[1][2] - m * y * z,
        ic[2][2] + m * (x * x + y * y),
    ]
}

fn body_range(model: &Model, body: &str) -> std::ops::Range<usize> {
    let k = model
        .mechanism
        .bodies
        .iter()
        .position(|b| b.name == body)
        .unwrap_or_else(|| panic!("no body {body}"));
    10 * k..10 * k + 10
}

#[test]
fn inertials_override_changes_exactly_the_named_links() {
    let urdf = urdf_model();
    // link3 is a body of its own; battery is merged into the chassis.
    let text = r#"{
        "urdf": "rtr_2_0.urdf",
        "inertials": {
            "link3": { "mass": 4.0, "origin": { "xyz": [0.1, 0.2, -0.05] },
                       "inertia": { "ixx": 0.02, "ixy": 0.001, "ixz": -0.002,
                                    "iyy": 0.03, "iyz": 0.003, "izz": 0.04 } },
            "battery": { "mass": 10.0, "inertia": { "ixx": 0.1, "iyy": 0.12, "izz": 0.15 } }
        }
    }"#;
    let over = json_model_text(text, "override_inertials.json");
    assert_eq!(over.mechanism.coords, urdf.mechanism.coords);
    assert_eq!(over.param_names, urdf.param_names);
    assert_eq!(over.mechanism.locked.len(), urdf.mechanism.locked.len());
    assert_eq!(
        over.mechanism.platform.radius,
        urdf.mechanism.platform.radius
    );

    let link3 = body_range(&urdf, "link3");
    let chassis = body_range(&urdf, "chassis");
    let expected_link3 = link_params(
        4.0,
        [0.1, 0.2, -0.05],
        [
            [0.02, 0.001, -0.002],
            [0.001, 0.03, 0.003],
            [-0.002, 0.003, 0.04],
        ],
    );
    assert_close(
        "overridden link3 parameters",
        &over.param_values[link3.clone()],
        &expected_link3,
    );
    // The battery sits at (-0.7, 0, 0.1) with yaw 0.3; only its mass changed (8 -> 10 kg) and
    // its inertia tensor is the same, so the chassis gains 2 kg at the battery's centre.
    let d = [-0.7, 0.0, 0.1];
    let extra = link_params(2.0, d, [[0.0; 3]; 3]);
    let expected_chassis: Vec<f64> = urdf.param_values[chassis.clone()]
        .iter()
        .zip(extra)
        .map(|(a, e)| a + e)
        .collect();
    assert_close(
        "chassis parameters with the heavier battery",
        &over.param_values[chassis.clone()],
        &expected_chassis,
    );
    for (k, (a, b)) in urdf.param_values.iter().zip(&over.param_values).enumerate() {
        if !link3.contains(&k) && !chassis.contains(&k) {
            assert_eq!(a, b, "parameter {} changed", urdf.param_names[k]);
        }
    }

    // The kinematics are untouched: same Gbar at a random state.
    let mut rng = SplitMix::new(7);
    let inputs = random_inputs(&urdf, &mut rng);
    assert_close(
        "Gbar",
        &eval(&urdf, ParamSet::Standard, &inputs).gbar,
        &eval(&over, ParamSet::Standard, &inputs).gbar,
    );
}

#[test]
fn wheel_radius_override_changes_only_the_platform_velocity_map() {
    let urdf = urdf_model();
    let over = json_model_text(
        r#"{ "urdf": "rtr_2_0.urdf", "platform": { "wheel_radius": 1.0 } }"#,
        "override_radius.json",
    );
    let (po, pu) = (&over.mechanism.platform, &urdf.mechanism.platform);
    assert_eq!(pu.radius, 2.0);
    assert_eq!(po.radius, 1.0);
    assert_eq!(po.track, pu.track);
    assert_eq!(po.centres, pu.centres);
    assert_eq!(po.axes, pu.axes);
    assert_eq!(over.mechanism.coords, urdf.mechanism.coords);
    assert_eq!(over.param_names, urdf.param_names);
    assert_eq!(over.param_values, urdf.param_values);

    // The wheel rates drive the platform half as fast: the (x, y, theta) rows of Gbar halve and
    // the identity rows stay. Q itself does not depend on r, so the arm-arm block of
    // Q* = Gbar^T Q Gbar is unchanged, the wheel blocks change, and Q* is a quadratic in r:
    // its third difference over r = 1, 2, 3, 4 vanishes.
    let r3 = json_model_text(
        r#"{ "urdf": "rtr_2_0.urdf", "platform": { "wheel_radius": 3.0 } }"#,
        "override_radius3.json",
    );
    let r4 = json_model_text(
        r#"{ "urdf": "rtr_2_0.urdf", "platform": { "wheel_radius": 4.0 } }"#,
        "override_radius4.json",
    );
    let nz = urdf.layout().n_z;
    let mut rng = SplitMix::new(11);
    for s in 0..4 {
        let inputs = random_inputs(&urdf, &mut rng);
        let (eu, eo) = (
            eval(&urdf, ParamSet::Standard, &inputs),
            eval(&over, ParamSet::Standard, &inputs),
        );
        let gbar_expected: Vec<f64> = eu
            .gbar
            .iter()
            .enumerate()
            .map(|(k, &g)| if k / nz < 3 { 0.5 * g } else { g })
            .collect();
        assert_close(&format!("Gbar, state {s}"), &eo.gbar, &gbar_expected);
        for r in 2..nz {
            for c in 2..nz {
                let k = r * nz + c;
                assert!(
                    (eo.q_star[k] - eu.q_star[k]).abs() <= TOL * eu.q_star[k].abs().max(1.0),
                    "arm block of Q* changed at ({r}, {c}), state {s}"
                );
            }
        }
        assert!(
            (eo.q_star[0] - eu.q_star[0]).abs() > 1e-3 * eu.q_star[0].abs(),
            "the wheel block of Q* did not change, state {s}"
        );
        let (e3, e4) = (
            eval(&r3, ParamSet::Standard, &inputs),
            eval(&r4, ParamSet::Standard, &inputs),
        );
        let third: Vec<f64> = (0..nz * nz)
            .map(|k| e4.q_star[k] - 3.0 * e3.q_star[k] + 3.0 * eu.q_star[k] - eo.q_star[k])
            .collect();
        let scale = max_abs(&e4.q_star);
        assert!(
            max_abs(&third) <= 1e-11 * scale,
            "Q* is not quadratic in r, state {s}: third difference {third:?}"
        );
    }
}

/// Reads JSON text written for the description at `path` as if it were a file beside it.
fn read_back(text: &str, path: &Path) -> mm_codegen::Description {
    let at = path.with_file_name("written.json");
    mm_codegen::json::parse_json(text, &at, &|p| {
        std::fs::read_to_string(p).map_err(|e| mm_codegen::Error::Io {
            path: p.to_path_buf(),
            message: e.to_string(),
        })
    })
    .unwrap_or_else(|e| {
        panic!(
            "{}: the written JSON does not read back: {e}",
            path.display()
        )
    })
}

/// Every description in robots/ and every error fixture that parses (valid or not: the format
/// holds what the parser read), written in the JSON format (`mm inspect --emit-json`) and read
/// back: the same description, its source aside; and for the mobile robots that are quick to
/// derive, the same model.
#[test]
fn written_json_descriptions_read_back_as_the_same_description() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/errors");
    let mut files: Vec<PathBuf> = [robots(), fixtures]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("urdf" | "json")
            )
        })
        .collect();
    files.sort();
    let mut checked = 0;
    for path in files {
        let Ok(desc) = mm_codegen::load_description(&path) else {
            continue;
        };
        let Ok(text) = mm_codegen::json_write::to_json_string(&desc) else {
            // Only a number JSON cannot hold (an infinity) is refused.
            let e = mm_codegen::json_write::to_json_string(&desc).unwrap_err();
            assert!(e.contains("not finite"), "{}: {e}", path.display());
            continue;
        };
        let mut back = read_back(&text, &path);
        back.source = desc.source.clone();
        assert_eq!(back, desc, "{}", path.display());
        checked += 1;
        let name = path.file_name().unwrap().to_str().unwrap();
        if [
            "rtr_2_0.urdf",
            "omni_3_0.json",
            "mecanum_4_0.json",
            "rtr_2_0_friction.json",
        ]
        .contains(&name)
        {
            let a = Model::build(mechanism::build(&desc).unwrap());
            let b = Model::build(mechanism::build(&back).unwrap());
            assert_same_model(&a, &b);
        }
    }
    assert!(checked >= 70, "{checked} descriptions checked");
}

mod written_json {
    use super::*;
    use proptest::prelude::*;

    /// Any finite number, the awkward ones included (subnormals, huge, negative zero).
    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
            Just(-0.0),
            -10.0..10.0f64,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

        /// rtr_2_0's description with its numbers replaced by generated ones (masses,
        /// inertias, poses, axes, limits, efforts, velocities, friction values, the wheel
        /// radius) reads back from its written JSON as the same description, bit for bit.
        #[test]
        fn any_numbers_read_back_bit_for_bit(values in proptest::collection::vec(number(), 200)) {
            let path = robots().join("rtr_2_0.urdf");
            let mut desc = mm_codegen::load_description(&path).unwrap();
            let mut v = values.into_iter().cycle();
            let mut next = || v.next().unwrap();
            for l in &mut desc.links {
                if let Some(i) = &mut l.inertial {
                    i.mass = next();
                    i.inertia = std::array::from_fn(|_| next());
                    i.origin.xyz = std::array::from_fn(|_| next());
                    i.origin.rpy = std::array::from_fn(|_| next());
                }
                for c in &mut l.cylinders {
                    c.radius = next();
                    c.origin.xyz = std::array::from_fn(|_| next());
                }
            }
            for j in &mut desc.joints {
                j.origin.xyz = std::array::from_fn(|_| next());
                j.axis = std::array::from_fn(|_| next());
                j.limits = Some([next(), next()]);
                j.effort = Some(next());
                j.velocity = Some(next());
                j.dynamics.damping = next();
                j.dynamics.armature = next();
            }
            desc.options.wheel_radius = Some(next());
            desc.options.lock = vec![("caster_*".into(), next())];
            let text = mm_codegen::json_write::to_json_string(&desc).unwrap();
            let mut back = read_back(&text, &path);
            back.source = desc.source.clone();
            // Bit for bit: -0.0 and 0.0 differ here, which `==` on f64 would not see.
            prop_assert_eq!(format!("{back:?}"), format!("{desc:?}"));
        }
    }
}

/// `mm inspect --emit-json` prints what the writer writes, and the file it makes loads; a URDF
/// that needs a JSON file's platform options is written with the reason as a warning, and one
/// that does not parse is an error.
#[test]
fn mm_inspect_emits_the_json_description() {
    let out = crate::support::mm(&["inspect", "robots/tiago_no_hand.urdf", "--emit-json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let desc = mm_codegen::load_description(robots().join("tiago_no_hand.urdf")).unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, mm_codegen::json_write::to_json_string(&desc).unwrap());
    // Arrays of numbers on one line, the name first.
    assert!(
        text.starts_with("{\n  \"name\": \"tiago\",\n  \"links\": ["),
        "{}",
        &text[..80]
    );
    assert!(text.contains("\"xyz\": [0.0, 0.0, 0.0]"), "{text}");
    let file = crate::support::scratch("emit_json").join("tiago.json");
    std::fs::write(&file, &text).unwrap();
    let m = mm_codegen::load_mechanism(&file).unwrap();
    assert_eq!(m.coords, mechanism::build(&desc).unwrap().coords);
    // A URDF that needs platform options: written, with the reason.
    let omni = crate::support::mm(&["inspect", "robots/omni_3_0.urdf", "--emit-json"]);
    assert!(omni.status.success());
    let err = String::from_utf8_lossy(&omni.stderr);
    assert!(
        err.starts_with("warning: robots/omni_3_0.urdf: platform: no pair of coaxial drive wheels"),
        "{err}"
    );
    let back = read_back(
        &String::from_utf8_lossy(&omni.stdout),
        &robots().join("omni_3_0.urdf"),
    );
    assert_eq!(
        back.joints.len(),
        mm_codegen::load_description(robots().join("omni_3_0.urdf"))
            .unwrap()
            .joints
            .len()
    );
    // A file that does not parse: one line, status 2, nothing written.
    let bad = crate::support::mm(&[
        "inspect",
        "tests/fixtures/errors/xml_syntax.urdf",
        "--emit-json",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(bad.stdout.is_empty());
    assert_eq!(String::from_utf8_lossy(&bad.stderr).lines().count(), 1);
}

/// JSON has no infinities: a description holding one (a one-sided infinite limit, an unused
/// infinite friction value) is refused with the joint and field named, never written as null.
#[test]
fn infinities_are_refused_by_name() {
    let path = robots().join("rtr_2_0.urdf");
    let mut desc = mm_codegen::load_description(&path).unwrap();
    desc.joints[5].limits = Some([-1.0, f64::INFINITY]);
    let e = mm_codegen::json_write::to_json_string(&desc).unwrap_err();
    assert_eq!(
        e,
        format!(
            "joint '{}': limits[1] is not finite, and JSON has no infinities",
            desc.joints[5].name
        )
    );
    let mut desc = mm_codegen::load_description(&path).unwrap();
    desc.joints[6].dynamics.damping = f64::INFINITY;
    let e = mm_codegen::json_write::to_json_string(&desc).unwrap_err();
    assert!(
        e.ends_with("': dynamics.damping is not finite, and JSON has no infinities"),
        "{e}"
    );
}
