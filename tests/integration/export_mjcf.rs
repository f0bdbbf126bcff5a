//! `mm export ROBOT --mjcf`: every description in robots/ becomes a MuJoCo model with the
//! model's joints, bodies and total mass (MuJoCo's own check of the mass matrix and bias
//! forces is the Python package's `test_mjcf.py`), and bad arguments are one-line errors.

use crate::support::{mm, root, scratch};

/// The values of attribute `attr` on every element `tag` of `xml`.
fn attributes(xml: &str, tag: &str, attr: &str) -> Vec<String> {
    xml.split(&format!("<{tag} "))
        .skip(1)
        .filter_map(|rest| {
            let element = format!(" {}", &rest[..rest.find('>')?]);
            let start = element.find(&format!(" {attr}=\""))? + attr.len() + 3;
            let end = start + element[start..].find('"')?;
            Some(element[start..end].to_string())
        })
        .collect()
}

/// The numbers of attribute `attr` of the one `geom` element on `line`.
fn numbers(line: &str, attr: &str) -> Vec<f64> {
    attributes(line, "geom", attr)[0]
        .split(' ')
        .map(|v| v.parse().expect("a number"))
        .collect()
}

fn export(robot: &str, extra: &[&str], out: &std::path::Path) -> (String, String) {
    let o = out.to_str().expect("a UTF-8 path");
    let mut args = vec!["export", robot, "--mjcf", "-o", o];
    args.extend_from_slice(extra);
    let r = mm(&args);
    let stderr = String::from_utf8_lossy(&r.stderr).to_string();
    assert!(r.status.success(), "{robot}: {stderr}");
    (
        std::fs::read_to_string(out).expect("the written model"),
        stderr,
    )
}

#[test]
fn every_robot_exports_with_its_joints_bodies_and_mass() {
    let dir = scratch("export_mjcf");
    let mut robots: Vec<_> = std::fs::read_dir(root().join("robots"))
        .expect("robots/")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "urdf" || e == "json"))
        .collect();
    robots.sort();
    let mut exported = 0;
    for path in robots {
        let robot = path.to_str().expect("a UTF-8 path");
        // (omni_3_0.urdf and mecanum_4_0.urdf need their JSON descriptions' platform options:
        // the export refuses them as every command does.)
        let mech = match mm_codegen::load_mechanism(&path) {
            Ok(m) => m,
            Err(e) => {
                let r = mm(&["export", robot, "--mjcf", "-o", "/dev/null"]);
                assert_eq!(r.status.code(), Some(2), "{robot}");
                assert_eq!(String::from_utf8_lossy(&r.stderr), format!("error: {e}\n"));
                continue;
            }
        };
        exported += 1;
        let (held, _) = export(robot, &["--held"], &dir.join("held.xml"));
        let (free, _) = export(robot, &[], &dir.join("free.xml"));
        let joints = attributes(&held, "joint", "name");
        for name in mech.coords.iter() {
            assert!(
                joints.contains(name),
                "{robot}: no joint '{name}' in {joints:?}"
            );
        }
        let fixed = mech.platform.kind == mm_codegen::PlatformKind::Fixed;
        assert_eq!(
            free.contains("<freejoint name=\"root\"/>"),
            !fixed,
            "{robot}"
        );
        assert!(!held.contains("<freejoint"), "{robot}");
        // One body per mechanism body, the rollers of wheels with rollers, the casters.
        let rollers = if mech.platform.kind == mm_codegen::PlatformKind::Omnidirectional {
            mech.platform.wheels.len() * mm_codegen::mjcf::ROLLERS
        } else {
            0
        };
        // Casters on joints the generator locked are bodies of their own, one per joint.
        let casters = mech
            .locked
            .iter()
            .filter(|l| l.reason == mm_codegen::mechanism::LockReason::Caster)
            .count();
        let bodies = attributes(&held, "body", "name");
        assert_eq!(
            bodies.len(),
            mech.bodies.len() + rollers + casters,
            "{robot}"
        );
        // The inertial elements carry the whole mass, to round-off.
        let total: f64 = mech.bodies.iter().map(|b| b.params[0]).sum();
        let written: f64 = attributes(&held, "inertial", "mass")
            .iter()
            .map(|m| m.parse::<f64>().expect("a number"))
            .sum();
        assert!(
            (written - total).abs() <= 1e-12 * total,
            "{robot}: mass {written} written, {total} in the model"
        );
        // A motor per actuated joint, named after it.
        assert_eq!(
            attributes(&held, "motor", "joint"),
            mech.u_names(),
            "{robot}"
        );
    }
    assert!(exported >= 12, "{exported} robots exported");
}

#[test]
fn a_base_without_casters_is_exported_with_a_warning() {
    let dir = scratch("export_mjcf_warning");
    let (_, stderr) = export("robots/toy_2_0.urdf", &[], &dir.join("toy.xml"));
    assert!(
        stderr.contains("warning: the platform has no caster wheel")
            && stderr.contains("can tip in MuJoCo"),
        "{stderr}"
    );
    let (xml, stderr) = export("robots/tiago_no_hand.urdf", &[], &dir.join("tiago.xml"));
    assert!(stderr.is_empty(), "{stderr}");
    // TIAGo's four caster wheels (spheres of 0.025 m) carry it with its two drive wheels.
    let casters: Vec<_> = attributes(&xml, "geom", "class")
        .into_iter()
        .filter(|c| c == "caster")
        .collect();
    assert_eq!(casters.len(), 4, "{xml}");
}

#[test]
fn bad_arguments_are_one_line_errors() {
    let dir = scratch("export_mjcf_errors");
    let out = dir.join("x.xml");
    let o = out.to_str().expect("a UTF-8 path");
    let below_a_file = dir.join("x.xml/below.xml");
    std::fs::write(&out, "a file").expect("a file");
    let cases: [(&[&str], &str); 4] = [
        (
            &["export", "robots/rtr_2_0.urdf", "-o", o],
            "mm export: name the format to write (--mjcf: a MuJoCo model)",
        ),
        (
            &[
                "export",
                "robots/rtr_2_0.urdf",
                "--mjcf",
                "--timestep=-1",
                "-o",
                o,
            ],
            "--timestep: -1: must be finite and > 0 (seconds)",
        ),
        (
            &[
                "export",
                "robots/rtr_2_0.urdf",
                "--mjcf",
                "--timestep=nan",
                "-o",
                o,
            ],
            "--timestep: NaN: must be finite and > 0 (seconds)",
        ),
        (
            &[
                "export",
                "robots/rtr_2_0.urdf",
                "--mjcf",
                "-o",
                below_a_file.to_str().expect("a UTF-8 path"),
            ],
            "cannot write file",
        ),
    ];
    for (args, message) in cases {
        let r = mm(args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    }
}

/// rtr_2_0's tyres (radius 2 m) and its caster wheel (0.5 m) touch the ground through narrow
/// collision cylinders of their radius about their axles, 0.2 % of the radius wide each side
/// (`mjcf::CONTACT_HALF_WIDTH`); the tyres' full width is only seen.
#[test]
fn rolling_contacts_are_narrow_cylinders_of_the_wheels_radius() {
    let dir = scratch("export_mjcf_contacts");
    let (xml, _) = export("robots/rtr_2_0.urdf", &[], &dir.join("rtr.xml"));
    let contacts: Vec<&str> = xml
        .lines()
        .filter(|l| l.contains("<geom ") && l.contains("class=\"contact\""))
        .collect();
    assert_eq!(contacts.len(), 3, "{contacts:?}");
    for (name, r) in [
        ("wheel_right_joint_tyre", 2.0),
        ("wheel_left_joint_tyre", 2.0),
        ("caster_wheel", 0.5),
    ] {
        let line = contacts
            .iter()
            .find(|l| l.contains(&format!("name=\"{name}\"")))
            .unwrap_or_else(|| panic!("no contact {name}"));
        assert_eq!(attributes(line, "geom", "type"), ["cylinder"], "{line}");
        let size = numbers(line, "size");
        assert_eq!(size[0], r, "{line}");
        assert!((size[1] - 0.002 * r).abs() <= 1e-15, "{line}");
        // The axle is horizontal: the cylinder's axis has no z component.
        let axis = numbers(line, "zaxis");
        assert!(axis[2].abs() < 1e-12 && (axis[0].hypot(axis[1]) - 1.0).abs() < 1e-12);
    }
}
