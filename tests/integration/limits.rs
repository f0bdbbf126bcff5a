//! Limits of the description-to-model pipeline: large and deep descriptions finish, or fail with
//! a message that names the limit, in bounded time and memory.
//!
//! The descriptions are generated here, in memory, from a valid base (a root link and two
//! coaxial drive wheels): several megabytes of fixed sensor links, chains 200 joints deep
//! (revolute: over the generator's limit of `MAX_COORDINATES`; fixed: merged into the platform),
//! a long revolute chain within the limit, deeply nested XML and JSON, and the shapes that once
//! took quadratic or cubic time (long mimic chains, thousands of casters or coaxial wheels, many
//! attributes, many lock patterns). Each case prints its time (`cargo test --test integration limits --
//! --nocapture`) and asserts a generous bound, so that only a pathological slowdown fails.
//!
//! The slow case, a model derivation of a chain of [`LONG_CHAIN`] revolute joints, runs only
//! with `MM_LIMITS_SLOW=1`.

use mm_codegen::{mechanism, parse_description, Model};
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

/// Upper bound on every case here but the slow one: far above the measured times (printed), so
/// that a loaded machine does not fail the test, far below what a quadratic algorithm takes.
const BOUND: Duration = Duration::from_secs(30);

fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    let dt = t.elapsed();
    println!("{what}: {:.3} s", dt.as_secs_f64());
    assert!(dt < BOUND, "{what} took {dt:?}, more than {BOUND:?}");
    out
}

fn inertial(mass: f64) -> String {
    format!(
        "<inertial><origin xyz=\"0 0 0.05\" rpy=\"0 0 0\"/><mass value=\"{mass}\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>"
    )
}

/// A valid base (root `base_link`, drive wheels `wheel_right_joint` and `wheel_left_joint`)
/// with `extra` (more links and joints) added.
fn urdf(name: &str, extra: &str) -> String {
    let wheel = |side: &str, y: f64| {
        format!(
            r#"<link name="wheel_{side}">
  <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0026"/></inertial>
  <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.1" length="0.02"/></geometry></collision>
</link>
<joint name="wheel_{side}_joint" type="continuous">
  <parent link="base_link"/><child link="wheel_{side}"/><origin xyz="0 {y} 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
</joint>
"#
        )
    };
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"{name}\">\n<link name=\"base_link\">{}</link>\n{}{}{extra}</robot>\n",
        inertial(10.0),
        wheel("right", -0.2),
        wheel("left", 0.2),
    )
}

/// `n` links `{prefix}_{i}` in a chain from `base_link`, each carried by a joint of `kind`.
fn chain(prefix: &str, n: usize, kind: &str) -> String {
    let mut s = String::new();
    let mut parent = "base_link".to_string();
    for i in 0..n {
        let link = format!("{prefix}_{i}");
        let axis = if i % 2 == 0 { "0 0 1" } else { "0 1 0" };
        let limit = if kind == "revolute" {
            "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
        } else {
            ""
        };
        writeln!(
            s,
            "<link name=\"{link}\">{}</link>\n<joint name=\"{link}_joint\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{link}\"/><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/><axis xyz=\"{axis}\"/>{limit}</joint>",
            inertial(1.0)
        )
        .unwrap();
        parent = link;
    }
    s
}

fn path(name: &str) -> std::path::PathBuf {
    Path::new("generated").join(name)
}

/// Loads generated text and builds its mechanism.
fn mechanism_of(text: &str, file: &str) -> mm_codegen::Result<mechanism::Mechanism> {
    let desc = parse_description(text, &path(file))?;
    mechanism::build(&desc)
}

/// (i) Several megabytes: 20 000 fixed sensor links with inertials and long names hang off the
/// base. They are merged into the platform; the model has the base's five coordinates.
#[test]
fn a_description_of_several_megabytes_loads_and_builds() {
    let mut extra = String::new();
    for i in 0..20_000 {
        let link = format!("sensor_{i:05}_{}", "x".repeat(40));
        writeln!(
            extra,
            "<link name=\"{link}\">{}</link>\n<joint name=\"{link}_joint\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"{link}\"/><origin xyz=\"0.{i:05} 0 0.2\" rpy=\"0 0 0\"/></joint>",
            inertial(0.01)
        )
        .unwrap();
    }
    let text = urdf("sensors", &extra);
    println!("description: {} bytes", text.len());
    assert!(text.len() > 8_000_000, "{} bytes", text.len());
    let desc = timed("parse 20000 sensor links", || {
        parse_description(&text, &path("sensors.urdf")).unwrap()
    });
    assert_eq!(desc.links.len(), 20_003);
    let mech = timed("mechanism", || mechanism::build(&desc).unwrap());
    assert_eq!(mech.coords.len(), 5);
    assert_eq!(mech.bodies[0].links.len(), 20_001);
    let model = timed("model", || Model::build(mech));
    assert_eq!(model.mechanism.coords.len(), 5);
}

/// The same as JSON: several megabytes of fixed links.
#[test]
fn a_json_description_of_several_megabytes_loads() {
    let link = |name: &str, mass: f64| {
        format!("{{\"name\":\"{name}\",\"inertial\":{{\"mass\":{mass},\"inertia\":{{\"ixx\":0.01,\"iyy\":0.01,\"izz\":0.01}}}}}}")
    };
    let wheel = |name: &str| {
        format!("{{\"name\":\"{name}\",\"inertial\":{{\"mass\":1,\"inertia\":{{\"ixx\":0.0026,\"iyy\":0.005,\"izz\":0.0026}}}},\"collision\":[{{\"cylinder\":{{\"radius\":0.1,\"length\":0.02}},\"origin\":{{\"rpy\":[1.5707963267948966,0,0]}}}}]}}")
    };
    let mut links = vec![link("base", 10.0), wheel("wr"), wheel("wl")];
    let mut joints = vec![
        r#"{"name":"wr_joint","type":"continuous","parent":"base","child":"wr","origin":{"xyz":[0,-0.2,0.1]},"axis":[0,1,0]}"#.to_string(),
        r#"{"name":"wl_joint","type":"continuous","parent":"base","child":"wl","origin":{"xyz":[0,0.2,0.1]},"axis":[0,1,0]}"#.to_string(),
    ];
    for i in 0..20_000 {
        let name = format!("sensor_{i:05}_{}", "y".repeat(60));
        links.push(link(&name, 0.01));
        joints.push(format!(
            "{{\"name\":\"{name}_joint\",\"type\":\"fixed\",\"parent\":\"base\",\"child\":\"{name}\",\"origin\":{{\"xyz\":[0,0,0.2]}}}}"
        ));
    }
    let text = format!(
        "{{\"name\":\"sensors\",\"links\":[{}],\"joints\":[{}]}}",
        links.join(",\n"),
        joints.join(",\n")
    );
    println!("description: {} bytes", text.len());
    assert!(text.len() > 5_000_000);
    let mech = timed("json: parse and mechanism", || {
        mechanism_of(&text, "sensors.json").unwrap()
    });
    assert_eq!(mech.coords.len(), 5);
}

/// (ii) A chain 200 revolute joints deep exceeds the generator's limit of
/// `mechanism::MAX_COORDINATES` coordinates and fails at once, naming the limit.
#[test]
fn a_revolute_chain_200_deep_fails_fast_naming_the_limit() {
    let text = urdf("deep", &chain("arm", 200, "revolute"));
    let err = timed("revolute chain 200 deep", || {
        mechanism_of(&text, "deep.urdf").unwrap_err()
    });
    let msg = err.to_string();
    assert_eq!(
        msg,
        format!(
            "generated/deep.urdf: robot: 205 generalized coordinates exceed the generator's limit of {}; lock joints in a JSON description",
            mechanism::MAX_COORDINATES
        )
    );
    assert_eq!(mechanism::MAX_COORDINATES, 100);
}

/// One coordinate over the limit fails; at the limit the mechanism builds (the model derivation
/// of such a chain is slow, see [`a_long_revolute_chain_builds_its_model_in_bounded_time`]).
#[test]
fn the_coordinate_limit_is_exact() {
    let max = mechanism::MAX_COORDINATES;
    let at = mechanism_of(&urdf("at", &chain("arm", max - 5, "revolute")), "at.urdf").unwrap();
    assert_eq!(at.coords.len(), max);
    let over = mechanism_of(
        &urdf("over", &chain("arm", max - 4, "revolute")),
        "over.urdf",
    )
    .unwrap_err()
    .to_string();
    assert!(
        over.contains(&format!(
            "{} generalized coordinates exceed the generator's limit of {max}",
            max + 1
        )),
        "{over}"
    );
}

/// (iii) A chain 200 fixed joints deep is merged into the platform; so is one 20 000 deep.
#[test]
fn fixed_chains_are_merged() {
    for n in [200, 20_000] {
        let text = urdf("fixed", &chain("mast", n, "fixed"));
        let mech = timed(&format!("fixed chain {n} deep: mechanism"), || {
            mechanism_of(&text, "fixed.urdf").unwrap()
        });
        assert_eq!(mech.coords.len(), 5);
        assert_eq!(mech.bodies[0].links.len(), n + 1);
        // The mass centre of the merged chain is where the links put it: link i sits at
        // z = 0.1 (i + 1), its mass centre 0.05 above.
        let m = mech.bodies[0].params[0];
        assert!((m - (10.0 + n as f64)).abs() < 1e-9 * m);
        if n == 200 {
            let model = timed("fixed chain 200 deep: model", || Model::build(mech));
            assert_eq!(model.mechanism.coords.len(), 5);
        }
    }
}

/// Depth of the revolute chain of the slow case (`MM_LIMITS_SLOW=1`).
const LONG_CHAIN: usize = 40;
/// Depth of the revolute chain whose model the default run derives.
const DEFAULT_CHAIN: usize = 12;

fn chain_model(n: usize) -> Duration {
    let text = urdf("chain", &chain("arm", n, "revolute"));
    let mech = mechanism_of(&text, "chain.urdf").unwrap();
    assert_eq!(mech.coords.len(), n + 5);
    let t = Instant::now();
    let model = Model::build(mech);
    let dt = t.elapsed();
    println!(
        "revolute chain {n} deep: Model::build {:.3} s (derive {:.3} s, property2 {:.3} s, regressor {:.3} s, base parameters {:.3} s)",
        dt.as_secs_f64(),
        model.timings.derive.as_secs_f64(),
        model.timings.property2.as_secs_f64(),
        model.timings.regressor.as_secs_f64(),
        model.timings.base_params.as_secs_f64(),
    );
    assert_eq!(model.mechanism.coords.len(), n + 5);
    dt
}

/// (iv) A revolute chain within the limits builds its model in bounded time. The default run
/// derives a chain of [`DEFAULT_CHAIN`] joints; `MM_LIMITS_SLOW=1` adds [`LONG_CHAIN`] (and
/// `MM_LIMITS_CHAIN=N` any other depth), each bounded by ten minutes.
#[test]
fn a_long_revolute_chain_builds_its_model_in_bounded_time() {
    let dt = chain_model(DEFAULT_CHAIN);
    assert!(dt < BOUND, "{dt:?}");
    let mut depths = Vec::new();
    if std::env::var_os("MM_LIMITS_SLOW").is_some() {
        depths.push(LONG_CHAIN);
    }
    if let Some(n) = std::env::var("MM_LIMITS_CHAIN")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        depths.push(n);
    }
    for n in depths {
        let dt = chain_model(n);
        assert!(dt < Duration::from_secs(600), "{dt:?}");
    }
}

/// (v) Deeply nested XML is refused by the URDF checker's depth limit, with the position of the
/// element that goes too deep, before anything recursive sees it.
#[test]
fn deeply_nested_xml_is_refused() {
    let n = 1_000_000;
    let text = format!(
        "<robot name=\"deep\">{}{}</robot>",
        "<a>".repeat(n),
        "</a>".repeat(n)
    );
    let err = timed("XML nested 1000000 deep", || {
        parse_description(&text, &path("nested.urdf")).unwrap_err()
    });
    assert_eq!(
        err.to_string(),
        "generated/nested.urdf: line 1, column 785: elements are nested more than 256 deep"
    );
    // Just within the limit, inside a valid robot, urdf-rs (which recurses) sees the nesting
    // and the description loads.
    let depth = 254;
    let nested = format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth));
    let text = urdf("nested", &format!("<extra>{nested}</extra>\n"));
    let mech = timed("XML nested 256 deep", || {
        mechanism_of(&text, "nested.urdf").unwrap()
    });
    assert_eq!(mech.coords.len(), 5);
}

/// Deeply nested JSON: every value of the JSON format has a type of bounded depth (and unknown
/// fields are refused), so the first bracket too many is a type error, at once; serde_json's
/// recursion limit (128) is never reached.
#[test]
fn deeply_nested_json_is_refused() {
    let n = 1_000_000;
    for (text, message) in [
        (
            format!("{{\"name\":{}{}}}", "[".repeat(n), "]".repeat(n)),
            "line 1, column 8: invalid type: sequence, expected a string",
        ),
        (
            format!("{{\"links\":[{}{}]}}", "[".repeat(n), "]".repeat(n)),
            "line 1, column 11: invalid type: sequence, expected a string",
        ),
        (
            format!("{}{}", "[".repeat(n), "]".repeat(n)),
            "line 1, column 1: invalid type: sequence, expected a string",
        ),
    ] {
        let err = timed("JSON nested 1000000 deep", || {
            parse_description(&text, &path("nested.json")).unwrap_err()
        });
        assert_eq!(err.to_string(), format!("generated/nested.json: {message}"));
    }
}

/// 20 000 mimic joints, each following the one before: one coordinate, the others locked at
/// their values (`0.0001 i`), in linear time (the loop check and the values were quadratic and
/// cubic, and the values recursed once per link of the chain).
#[test]
fn a_long_mimic_chain_is_linear() {
    let n = 20_000;
    let mut extra = String::new();
    for i in 0..n {
        let mimic = if i == 0 {
            String::new()
        } else {
            format!(
                "<mimic joint=\"m_{}_joint\" multiplier=\"1\" offset=\"0.0001\"/>",
                i - 1
            )
        };
        writeln!(
            extra,
            "<link name=\"m_{i}\">{}</link>\n<joint name=\"m_{i}_joint\" type=\"revolute\"><parent link=\"base_link\"/><child link=\"m_{i}\"/><origin xyz=\"0 0 0.3\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-5\" upper=\"5\" effort=\"1\" velocity=\"1\"/>{mimic}</joint>",
            inertial(0.01)
        )
        .unwrap();
    }
    let text = urdf("mimics", &extra);
    let mech = timed("mimic chain 20000 long: mechanism", || {
        mechanism_of(&text, "mimics.urdf").unwrap()
    });
    assert_eq!(mech.coords.len(), 6);
    assert_eq!(mech.locked.len(), n - 1);
    let last = mech
        .locked
        .iter()
        .find(|l| l.joint == "m_19999_joint")
        .unwrap();
    assert!((last.value - 1.9999).abs() < 1e-9, "{}", last.value);

    // Closing the chain into a loop names it, from the first joint in file order.
    let looped = text.replacen(
        "<axis xyz=\"0 0 1\"/><limit lower=\"-5\" upper=\"5\" effort=\"1\" velocity=\"1\"/></joint>",
        "<axis xyz=\"0 0 1\"/><limit lower=\"-5\" upper=\"5\" effort=\"1\" velocity=\"1\"/><mimic joint=\"m_19999_joint\"/></joint>",
        1,
    );
    let err = timed("mimic loop 20000 long", || {
        mechanism_of(&looped, "mimics.urdf").unwrap_err()
    })
    .to_string();
    assert!(
        err.starts_with("generated/mimics.urdf: joint 'm_0_joint': mimic joints follow each other in a loop: 'm_0_joint' -> 'm_19999_joint' -> 'm_19998_joint' -> "),
        "{}",
        &err[..200]
    );
    assert!(err.ends_with("'m_1_joint' -> 'm_0_joint'"));
}

/// 20 000 casters (continuous joints with vertical axes): half on the root, half in a chain
/// of casters on casters. All are locked, in linear time (the detection was quadratic).
#[test]
fn many_casters_are_locked_in_linear_time() {
    let n = 10_000;
    let mut extra = String::new();
    for i in 0..n {
        writeln!(
            extra,
            "<link name=\"c_{i}\">{}</link>\n<joint name=\"c_{i}_joint\" type=\"continuous\"><parent link=\"base_link\"/><child link=\"c_{i}\"/><origin xyz=\"0.3 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/></joint>",
            inertial(0.01)
        )
        .unwrap();
    }
    extra.push_str(&chain("s", n, "continuous").replace("0 1 0", "0 0 1"));
    let text = urdf("casters", &extra);
    let mech = timed("20000 casters: mechanism", || {
        mechanism_of(&text, "casters.urdf").unwrap()
    });
    assert_eq!(mech.coords.len(), 5);
    assert_eq!(mech.locked.len(), 2 * n);
    assert!(mech
        .locked
        .iter()
        .all(|l| l.reason == mm_codegen::mechanism::LockReason::Caster));
}

/// `n` more continuous joints with horizontal axes, coaxial with the drive wheels.
fn coaxial_wheels(n: usize) -> String {
    let mut extra = String::new();
    for i in 0..n {
        writeln!(
            extra,
            "<link name=\"w_{i}\">{}</link>\n<joint name=\"w_{i}_joint\" type=\"continuous\"><parent link=\"base_link\"/><child link=\"w_{i}\"/><origin xyz=\"0 {} 0.1\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/></joint>",
            inertial(0.01),
            0.3 + i as f64 * 0.01
        )
        .unwrap();
    }
    extra
}

/// The drive-wheel detection compares every pair of candidates: up to
/// `mechanism::MAX_WHEEL_CANDIDATES` of them it reports the ambiguity, beyond it the limit.
#[test]
fn many_coaxial_wheels_are_refused_naming_the_limit() {
    let max = mechanism::MAX_WHEEL_CANDIDATES;
    let text = urdf("wheels", &coaxial_wheels(max - 2));
    let err = timed("1000 coaxial wheels", || {
        mechanism_of(&text, "wheels.urdf").unwrap_err()
    })
    .to_string();
    assert!(
        err.starts_with(&format!(
            "generated/wheels.urdf: platform: ambiguous drive wheels: {} coaxial pairs among 'wheel_right_joint', 'wheel_left_joint', 'w_0_joint', ",
            max * (max - 1) / 2
        )),
        "{}",
        &err[..200]
    );
    let text = urdf("wheels", &coaxial_wheels(20_000));
    let err = timed("20002 coaxial wheels", || {
        mechanism_of(&text, "wheels.urdf").unwrap_err()
    });
    assert_eq!(
        err.to_string(),
        format!("generated/wheels.urdf: platform: 20002 continuous joints with horizontal axes are attached to the root link 'base_link', more than the {max} the drive-wheel detection compares; name the two in platform.drive_wheels of a JSON description")
    );
}

/// An element with 65 536 attributes, the limit (the duplicate check was quadratic), loads;
/// one more, a duplicate among them or a name of more than 65 536 bytes is refused with the
/// position of the attribute.
#[test]
fn an_element_with_very_many_attributes_is_linear() {
    let n = 1 << 16;
    let with = |attrs: &str| {
        urdf("attrs", "").replacen(
            "<link name=\"base_link\">",
            &format!("<link name=\"base_link\"{attrs}>"),
            1,
        )
    };
    // `name` is one of the link's attributes.
    let attrs: String = (1..n).map(|i| format!(" a{i}=\"{i}\"")).collect();
    let text = with(&attrs);
    let mech = timed("65536 attributes", || {
        mechanism_of(&text, "attrs.urdf").unwrap()
    });
    assert_eq!(mech.coords.len(), 5);
    let err = timed("65537 attributes", || {
        mechanism_of(&with(&format!("{attrs} b=\"1\"")), "attrs.urdf").unwrap_err()
    });
    assert!(
        err.to_string()
            .ends_with("<link> has more than the limit of 65536 attributes"),
        "{err}"
    );
    let err = timed("65536 attributes, one duplicate", || {
        mechanism_of(&with(&attrs.replacen(" a65535=", " a1=", 1)), "attrs.urdf").unwrap_err()
    });
    assert!(
        err.to_string()
            .ends_with("duplicate attribute 'a1' in <link>"),
        "{err}"
    );
    let long = format!(" {}=\"1\"", "b".repeat(1 << 17));
    let err = mechanism_of(&with(&long), "attrs.urdf").unwrap_err();
    assert!(
        err.to_string().ends_with(&format!(
            "the name '{}...' is longer than the limit of 65536 bytes",
            "b".repeat(40)
        )),
        "{}",
        &err.to_string()[..200]
    );
}

/// A JSON description with 20 000 joints, a lock entry and an inertial override for each
/// (linear: names are looked up), and the limit on patterns with `*`.
#[test]
fn many_locks_and_inertials_are_linear() {
    let n = 20_000;
    let inertia = "{\"mass\":0.01,\"inertia\":{\"ixx\":0.01,\"iyy\":0.01,\"izz\":0.01}}";
    let wheel = |name: &str| {
        format!("{{\"name\":\"{name}\",\"inertial\":{{\"mass\":1,\"inertia\":{{\"ixx\":0.0026,\"iyy\":0.005,\"izz\":0.0026}}}},\"collision\":[{{\"cylinder\":{{\"radius\":0.1,\"length\":0.02}},\"origin\":{{\"rpy\":[1.5707963267948966,0,0]}}}}]}}")
    };
    let mut links = vec![
        format!("{{\"name\":\"base\",\"inertial\":{inertia}}}"),
        wheel("wr"),
        wheel("wl"),
    ];
    let mut joints = vec![
        r#"{"name":"wr_joint","type":"continuous","parent":"base","child":"wr","origin":{"xyz":[0,-0.2,0.1]},"axis":[0,1,0]}"#.to_string(),
        r#"{"name":"wl_joint","type":"continuous","parent":"base","child":"wl","origin":{"xyz":[0,0.2,0.1]},"axis":[0,1,0]}"#.to_string(),
    ];
    let mut locks = Vec::new();
    let mut inertials = Vec::new();
    for i in 0..n {
        links.push(format!("{{\"name\":\"l{i}\"}}"));
        joints.push(format!(
            "{{\"name\":\"j{i}\",\"type\":\"revolute\",\"parent\":\"base\",\"child\":\"l{i}\",\"axis\":[0,0,1]}}"
        ));
        locks.push(format!("\"j{i}\":0.5"));
        inertials.push(format!("\"l{i}\":{inertia}"));
    }
    let json = |locks: &[String]| {
        format!(
            "{{\"name\":\"locks\",\"links\":[{}],\"joints\":[{}],\"lock\":{{{}}},\"inertials\":{{{}}}}}",
            links.join(","),
            joints.join(","),
            locks.join(","),
            inertials.join(",")
        )
    };
    let mech = timed("20000 locks and inertials", || {
        mechanism_of(&json(&locks), "locks.json").unwrap()
    });
    assert_eq!(mech.coords.len(), 5);
    assert_eq!(mech.locked.len(), n);
    let max = mechanism::MAX_LOCK_WILDCARDS;
    let wild: Vec<String> = (0..=max).map(|i| format!("\"j{i}*\":0")).collect();
    let err = timed("1001 lock patterns", || {
        mechanism_of(&json(&wild), "locks.json").unwrap_err()
    });
    assert_eq!(
        err.to_string(),
        format!("generated/locks.json: lock: {} patterns with '*' exceed the limit of {max}; name the joints without '*'", max + 1)
    );
    let wild: Vec<String> = (0..max).map(|i| format!("\"j{i}*\":0")).collect();
    let mech = timed("1000 lock patterns over 20000 joints", || {
        mechanism_of(&json(&wild), "locks.json").unwrap()
    });
    assert_eq!(mech.locked.len(), n);
}

/// A kinematic loop through 20 000 links is reported, with its links, in linear time.
#[test]
fn a_long_kinematic_loop_is_reported() {
    let n = 20_000;
    let mut extra = String::new();
    for i in 0..n {
        let parent = (i + n - 1) % n;
        writeln!(
            extra,
            "<link name=\"r_{i}\"/>\n<joint name=\"r_{i}_joint\" type=\"fixed\"><parent link=\"r_{parent}\"/><child link=\"r_{i}\"/></joint>"
        )
        .unwrap();
    }
    let text = urdf("ring", &extra);
    let err = timed("loop of 20000 links", || {
        mechanism_of(&text, "ring.urdf").unwrap_err()
    })
    .to_string();
    assert!(
        err.starts_with(
            "generated/ring.urdf: joint 'r_0_joint': is part of a kinematic loop through links '"
        ),
        "{}",
        &err[..200]
    );
}
