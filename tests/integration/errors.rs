//! The error corpus: every description under tests/fixtures/errors/ that is valid except for one
//! fault, with the exact one-line message `mm inspect` prints for it.
//!
//! For each case the `mm` binary must exit with status 2, print nothing on standard output and
//! exactly one line on standard error, and the library's `load_model` must return an error (not
//! panic) whose text is that line without `error: `. Paths are relative to the repository root,
//! as given on the command line. The valid fixtures (a caster, a mimic joint) must load and
//! report their locked joints. Truncations and byte mutations of a valid description must never
//! panic and must give one-line errors.

use crate::support::{mm, root};
use mm_codegen::mechanism::LockReason;
use std::path::Path;

const DIR: &str = "tests/fixtures/errors";

/// (fixture file, the exact line on standard error).
const CASES: &[(&str, &str)] = &[
    (
        "omni_five_wheels.json",
        "error: tests/fixtures/errors/omni_five_wheels.json: platform.drive_wheels: names 5 joint(s); an omnidirectional platform has 3 or 4 wheels (a platform with rollers has three wheels, or four like a mecanum base)",
    ),
    (
        "mecanum_degenerate.json",
        "error: tests/fixtures/errors/mecanum_degenerate.json: platform: the rolling constraints of the first three wheels are degenerate: their rollers' directions do not determine the platform's motion (v_x, v_y, omega); if three other wheels do, list those first in platform.drive_wheels",
    ),
    (
        "omni_missing_roller_angle.json",
        "error: tests/fixtures/errors/omni_missing_roller_angle.json: drive wheel 'wheel_c_joint': has no roller angle: set platform.roller_angles.wheel_c_joint (radians; 0 for an omni wheel, 0.7853981633974483 or -0.7853981633974483 for a mecanum wheel)",
    ),
    (
        "omni_roller_angle_90.json",
        "error: tests/fixtures/errors/omni_roller_angle_90.json: platform.roller_angles.wheel_a_joint: 1.5707963267948966: must be finite, with |gamma| < pi/2 and cos(gamma) >= 0.001 (a roller along the wheel axis does not roll)",
    ),
    (
        "omni_unknown_roller.json",
        "error: tests/fixtures/errors/omni_unknown_roller.json: platform.roller_angles: 'theta1' is not a wheel of the platform (the wheels are 'wheel_a_joint', 'wheel_b_joint', 'wheel_c_joint')",
    ),
    (
        "omni_two_wheels.json",
        "error: tests/fixtures/errors/omni_two_wheels.json: platform.drive_wheels: names 2 joint(s); an omnidirectional platform has 3 or 4 wheels",
    ),
    (
        "omni_unknown_kind.json",
        "error: tests/fixtures/errors/omni_unknown_kind.json: line 1, column 103: unknown variant `mecanum`, expected one of `differential`, `omnidirectional`, `fixed`",
    ),
    (
        "roller_angles_on_differential.json",
        "error: tests/fixtures/errors/roller_angles_on_differential.json: platform.roller_angles: only an omnidirectional platform has roller angles; this one is differential",
    ),
    (
        "fixed_with_drive_wheels.json",
        "error: tests/fixtures/errors/fixed_with_drive_wheels.json: platform.drive_wheels: names 2 wheel(s), but a fixed base has none (its wheels are locked)",
    ),
    (
        "omni_differential_default.json",
        "error: tests/fixtures/errors/omni_differential_default.json: platform: no pair of coaxial drive wheels: continuous joints attached to the root link 'chassis' with horizontal axes: 'wheel_a_joint', 'wheel_b_joint', 'wheel_c_joint', no two of them coaxial (for omnidirectional wheels, set platform.kind = \"omnidirectional\" in a JSON description)",
    ),
    (
        "no_such_file.urdf",
        "error: tests/fixtures/errors/no_such_file.urdf: cannot read file: No such file or directory (os error 2)",
    ),
    (
        "not_utf8.urdf",
        "error: tests/fixtures/errors/not_utf8.urdf: cannot read file: stream did not contain valid UTF-8",
    ),
    (
        "empty.urdf",
        "error: tests/fixtures/errors/empty.urdf: line 1, column 1: the file has no XML element (is it empty?)",
    ),
    (
        "xml_syntax.urdf",
        r#"error: tests/fixtures/errors/xml_syntax.urdf: line 51, column 3: found </lnk>, expected </link> to close <link name="arm"> from line 45, column 3"#,
    ),
    (
        "xml_unclosed_attribute.urdf",
        "error: tests/fixtures/errors/xml_unclosed_attribute.urdf: line 49, column 7: '<' in the value of attribute 'value' of <mass>, which opens at line 48, column 19: is a closing quote missing?",
    ),
    (
        "xml_truncated.urdf",
        r#"error: tests/fixtures/errors/xml_truncated.urdf: line 59, column 1: unexpected end of file: <robot name="xml_truncated"> from line 3, column 1 is not closed"#,
    ),
    (
        "not_a_robot.urdf",
        "error: tests/fixtures/errors/not_a_robot.urdf: <model> (line 3): the root element of a URDF must be <robot>",
    ),
    (
        "not_a_number.urdf",
        r#"error: tests/fixtures/errors/not_a_number.urdf: link 'arm': <mass> value "two" is not a number (line 48)"#,
    ),
    (
        "vector_count.urdf",
        r#"error: tests/fixtures/errors/vector_count.urdf: joint 'arm_joint': <origin> xyz "0 0.2" is not 3 numbers (line 55)"#,
    ),
    (
        "junk_in_vector.urdf",
        r#"error: tests/fixtures/errors/junk_in_vector.urdf: joint 'arm_joint': <origin> xyz "0 0 abc 0.2" is not 3 numbers (line 55)"#,
    ),
    (
        "infinite_mass.urdf",
        "error: tests/fixtures/errors/infinite_mass.urdf: link 'arm': mass must be finite, got inf",
    ),
    (
        "missing_mass.urdf",
        "error: tests/fixtures/errors/missing_mass.urdf: link 'arm': <inertial> has no <mass> (line 46)",
    ),
    (
        "missing_joint_type.urdf",
        "error: tests/fixtures/errors/missing_joint_type.urdf: joint 'arm_joint': has no type attribute (line 52)",
    ),
    (
        "missing_parent_element.urdf",
        "error: tests/fixtures/errors/missing_parent_element.urdf: joint 'arm_joint': <joint> has no <parent> (line 52)",
    ),
    (
        "unknown_joint_type.urdf",
        "error: tests/fixtures/errors/unknown_joint_type.urdf: joint 'arm_joint': unknown joint type 'hinge' (URDF types: revolute, continuous, prismatic, fixed, floating, planar, spherical) (line 52)",
    ),
    (
        "unknown_geometry.urdf",
        "error: tests/fixtures/errors/unknown_geometry.urdf: link 'wheel_left': unknown geometry <cone> (URDF shapes: box, cylinder, capsule, sphere, mesh) (line 36)",
    ),
    (
        "urdf_1_1_rpy_and_quat.urdf",
        r#"error: tests/fixtures/errors/urdf_1_1_rpy_and_quat.urdf: joint 'arm_joint': <origin> has both rpy and quat_xyzw; give one (line 55)"#,
    ),
    (
        "urdf_1_2_negative_radius.urdf",
        r#"error: tests/fixtures/errors/urdf_1_2_negative_radius.urdf: link 'wheel_left': <cylinder> radius "-0.1" must be positive and finite (line 36)"#,
    ),
    (
        "json_syntax.json",
        "error: tests/fixtures/errors/json_syntax.json: line 4, column 31: trailing comma",
    ),
    (
        "json_truncated.json",
        "error: tests/fixtures/errors/json_truncated.json: line 5, column 0: EOF while parsing an object (the file is cut short)",
    ),
    (
        "json_unknown_field.json",
        "error: tests/fixtures/errors/json_unknown_field.json: line 4, column 12: unknown field `platfrom`, expected one of `name`, `urdf`, `links`, `joints`, `platform`, `lock`, `actuated`, `inertials`, `effort`, `velocity`, `actuators`",
    ),
    (
        "json_wrong_type.json",
        r#"error: tests/fixtures/errors/json_wrong_type.json: line 4, column 37: invalid type: string "big", expected f64"#,
    ),
    (
        "json_urdf_and_links.json",
        "error: tests/fixtures/errors/json_urdf_and_links.json: field 'urdf': a description that references a URDF cannot also list links or joints",
    ),
    (
        "json_missing_urdf.json",
        "error: tests/fixtures/errors/json_missing_urdf.json: field 'urdf': cannot read 'tests/fixtures/errors/no_such_robot.urdf': No such file or directory (os error 2)",
    ),
    (
        "json_referenced_urdf_bad.json",
        r#"error: tests/fixtures/errors/xml_syntax.urdf: line 51, column 3: found </lnk>, expected </link> to close <link name="arm"> from line 45, column 3"#,
    ),
    (
        "json_lock_no_match.json",
        "error: tests/fixtures/errors/json_lock_no_match.json: lock 'gripper_*': matches no joint",
    ),
    (
        "json_lock_wheels.json",
        "error: tests/fixtures/errors/json_lock_wheels.json: platform: no pair of coaxial drive wheels: no continuous joint is attached to the root link 'base_link' (continuous joints locked by the lock table: 'wheel_right_joint', 'wheel_left_joint') (for an arm without a mobile base, set platform.kind = \"fixed\" in a JSON description)",
    ),
    (
        "json_inertial_unknown_link.json",
        "error: tests/fixtures/errors/json_inertial_unknown_link.json: inertials 'torso': no link of that name in the description",
    ),
    (
        "json_unknown_actuated.json",
        "error: tests/fixtures/errors/json_unknown_actuated.json: actuated 'turret_joint': no joint of that name",
    ),
    (
        "json_unknown_drive_wheel.json",
        "error: tests/fixtures/errors/json_unknown_drive_wheel.json: drive wheel 'wheel_back_joint': no joint of that name (the continuous joints: 'wheel_right_joint', 'wheel_left_joint')",
    ),
    (
        "json_same_drive_wheel.json",
        "error: tests/fixtures/errors/json_same_drive_wheel.json: platform.drive_wheels: names joint 'wheel_right_joint' twice; name the right and the left wheel",
    ),
    (
        "json_bad_wheel_radius.json",
        "error: tests/fixtures/errors/json_bad_wheel_radius.json: platform.wheel_radius: must be positive and finite, got -0.1",
    ),
    (
        "json_unknown_joint_type.json",
        "error: tests/fixtures/errors/json_unknown_joint_type.json: joint 'arm_joint': unknown joint type 'hinge'",
    ),
    (
        "json_floating_joint.json",
        "error: tests/fixtures/errors/json_floating_joint.json: joint 'arm_joint': unsupported joint type 'floating' (supported: fixed, revolute, continuous, prismatic)",
    ),
    (
        "json_negative_mass.json",
        "error: tests/fixtures/errors/json_negative_mass.json: link 'arm': mass must be positive, got -2",
    ),
    (
        "json_missing_child.json",
        "error: tests/fixtures/errors/json_missing_child.json: joint 'tool_joint': child link 'tool' does not exist",
    ),
    (
        "zero_mass.urdf",
        "error: tests/fixtures/errors/zero_mass.urdf: link 'arm': mass must be positive, got 0",
    ),
    (
        "negative_mass.urdf",
        "error: tests/fixtures/errors/negative_mass.urdf: link 'arm': mass must be positive, got -2",
    ),
    (
        "nan_mass.urdf",
        "error: tests/fixtures/errors/nan_mass.urdf: link 'arm': mass must be finite, got NaN",
    ),
    (
        "massless_moving_body.urdf",
        "error: tests/fixtures/errors/massless_moving_body.urdf: link 'arm': a moving body must have positive mass (missing or empty inertial)",
    ),
    (
        "infinite_origin.urdf",
        "error: tests/fixtures/errors/infinite_origin.urdf: joint 'arm_joint': origin must be finite, got inf",
    ),
    (
        "infinite_inertia.urdf",
        "error: tests/fixtures/errors/infinite_inertia.urdf: link 'arm': inertia must be finite, got inf",
    ),
    (
        "nan_axis.urdf",
        "error: tests/fixtures/errors/nan_axis.urdf: joint 'arm_joint': axis must be finite, got NaN",
    ),
    (
        "inertia_not_positive_definite.urdf",
        "error: tests/fixtures/errors/inertia_not_positive_definite.urdf: link 'arm': inertia is not positive definite (principal moments -1.000000e-2, 2.000000e-2, 2.000000e-2)",
    ),
    (
        "inertia_triangle.urdf",
        "error: tests/fixtures/errors/inertia_triangle.urdf: link 'arm': inertia breaks the triangle inequality (principal moments 1.000000e-2, 2.000000e-2, 5.000000e-2: the largest exceeds the sum of the others)",
    ),
    (
        "empty_robot.urdf",
        "error: tests/fixtures/errors/empty_robot.urdf: robot: the description has no links",
    ),
    (
        "missing_parent.urdf",
        "error: tests/fixtures/errors/missing_parent.urdf: joint 'arm_joint': parent link 'torso' does not exist",
    ),
    (
        "missing_child.urdf",
        "error: tests/fixtures/errors/missing_child.urdf: joint 'arm_joint': child link 'forearm' does not exist",
    ),
    (
        "duplicate_link.urdf",
        "error: tests/fixtures/errors/duplicate_link.urdf: link 'arm': duplicate link name",
    ),
    (
        "duplicate_joint.urdf",
        "error: tests/fixtures/errors/duplicate_joint.urdf: joint 'arm_joint': duplicate joint name",
    ),
    (
        "kinematic_loop.urdf",
        "error: tests/fixtures/errors/kinematic_loop.urdf: joint 'loop_joint': link 'arm' is already the child of joint 'arm_joint': kinematic loops are not supported",
    ),
    (
        "kinematic_cycle.urdf",
        "error: tests/fixtures/errors/kinematic_cycle.urdf: joint 'a_to_b': is part of a kinematic loop through links 'a' -> 'b' -> 'a', not connected to the root link 'base_link'",
    ),
    (
        "no_root.urdf",
        "error: tests/fixtures/errors/no_root.urdf: robot: every link is the child of a joint: kinematic loop through links 'arm' -> 'base_link' -> 'arm'",
    ),
    (
        "self_parent.urdf",
        "error: tests/fixtures/errors/self_parent.urdf: joint 'arm_joint': link 'arm' is its own parent: kinematic loop",
    ),
    (
        "two_roots.urdf",
        "error: tests/fixtures/errors/two_roots.urdf: robot: several root links (base_link, loose): the links must form one tree",
    ),
    (
        "floating_joint.urdf",
        "error: tests/fixtures/errors/floating_joint.urdf: joint 'arm_joint': unsupported joint type 'floating' (supported: fixed, revolute, continuous, prismatic)",
    ),
    (
        "planar_joint.urdf",
        "error: tests/fixtures/errors/planar_joint.urdf: joint 'arm_joint': unsupported joint type 'planar' (supported: fixed, revolute, continuous, prismatic)",
    ),
    (
        "zero_axis.urdf",
        "error: tests/fixtures/errors/zero_axis.urdf: joint 'arm_joint': joint axis has zero length",
    ),
    (
        "inverted_limits.urdf",
        "error: tests/fixtures/errors/inverted_limits.urdf: joint 'arm_joint': invalid limits [1.5, -1.5]",
    ),
    (
        "negative_effort.urdf",
        "error: tests/fixtures/errors/negative_effort.urdf: joint 'arm_joint': effort limit = -10: must be a number > 0 (or infinite)",
    ),
    (
        "json_effort_unknown_joint.json",
        "error: tests/fixtures/errors/json_effort_unknown_joint.json: effort 'arm_jont': no joint of that name in the description",
    ),
    (
        "json_negative_damping.json",
        "error: tests/fixtures/errors/json_negative_damping.json: joint 'arm_joint': damping = -0.5: must be a finite number >= 0 (the viscous term)",
    ),
    (
        "json_friction_unknown_term.json",
        "error: tests/fixtures/errors/json_friction_unknown_term.json: field 'actuators.terms': unknown friction term 'stiction' (viscous, coulomb, offset, armature)",
    ),
    (
        "json_friction_unknown_joint.json",
        "error: tests/fixtures/errors/json_friction_unknown_joint.json: actuators.joints 'arm_jont': no joint of that name in the description",
    ),
    (
        "json_negative_armature.json",
        "error: tests/fixtures/errors/json_negative_armature.json: joint 'arm_joint': armature = -0.1: must be a finite number >= 0 (the armature term)",
    ),
    (
        "json_negative_coulomb_velocity.json",
        "error: tests/fixtures/errors/json_negative_coulomb_velocity.json: actuators.coulomb_velocity: -0.01: must be a finite number >= 0 (0 for sign(v))",
    ),
    (
        "mimic_missing_leader.urdf",
        "error: tests/fixtures/errors/mimic_missing_leader.urdf: joint 'finger_joint': mimics joint 'gripper_joint', which does not exist",
    ),
    (
        "mimic_self.urdf",
        "error: tests/fixtures/errors/mimic_self.urdf: joint 'finger_joint': mimics itself",
    ),
    (
        "mimic_loop.urdf",
        "error: tests/fixtures/errors/mimic_loop.urdf: joint 'finger_a_joint': mimic joints follow each other in a loop: 'finger_a_joint' -> 'finger_b_joint' -> 'finger_a_joint'",
    ),
    (
        "no_wheels.urdf",
        "error: tests/fixtures/errors/no_wheels.urdf: platform: no pair of coaxial drive wheels: no continuous joint is attached to the root link 'base_link' (for an arm without a mobile base, set platform.kind = \"fixed\" in a JSON description)",
    ),
    (
        "one_wheel.urdf",
        "error: tests/fixtures/errors/one_wheel.urdf: platform: no pair of coaxial drive wheels: only one continuous joint is attached to the root link 'base_link': 'wheel_right_joint'",
    ),
    (
        "three_wheels.urdf",
        "error: tests/fixtures/errors/three_wheels.urdf: platform: ambiguous drive wheels: 3 coaxial pairs among 'wheel_right_joint', 'wheel_left_joint', 'wheel_middle_joint'; name the two in platform.drive_wheels of a JSON description",
    ),
    (
        "wheels_not_coaxial.urdf",
        "error: tests/fixtures/errors/wheels_not_coaxial.urdf: platform: no pair of coaxial drive wheels: continuous joints attached to the root link 'base_link' with horizontal axes: 'wheel_right_joint', 'wheel_left_joint', no two of them coaxial (for omnidirectional wheels, set platform.kind = \"omnidirectional\" in a JSON description)",
    ),
    (
        "wheels_same_place.urdf",
        "error: tests/fixtures/errors/wheels_same_place.urdf: platform: no pair of coaxial drive wheels: continuous joints 'wheel_right_joint', 'wheel_left_joint' attached to the root link 'base_link' are at the same place",
    ),
    (
        "vertical_wheel_axis.urdf",
        "error: tests/fixtures/errors/vertical_wheel_axis.urdf: platform: no pair of coaxial drive wheels: continuous joints attached to the root link 'base_link': 'wheel_right_joint', 'wheel_left_joint', only 'wheel_right_joint' with a horizontal axis",
    ),
    (
        "wheel_on_moving_body.urdf",
        "error: tests/fixtures/errors/wheel_on_moving_body.urdf: platform: no pair of coaxial drive wheels: no continuous joint is attached to the root link 'base_link' (continuous joints on links that move relative to the root: 'wheel_right_joint' (on 'arm'), 'wheel_left_joint' (on 'arm')) (for an arm without a mobile base, set platform.kind = \"fixed\" in a JSON description)",
    ),
    (
        "unequal_radii.urdf",
        "error: tests/fixtures/errors/unequal_radii.urdf: drive wheels 'wheel_right_joint' and 'wheel_left_joint': unequal wheel radii 0.1 and 0.12; set platform.wheel_radius to override",
    ),
    (
        "wheel_without_cylinder.urdf",
        "error: tests/fixtures/errors/wheel_without_cylinder.urdf: link 'wheel_left': drive wheel 'wheel_left_joint' has no collision cylinder along its axis to take the radius from; set platform.wheel_radius in a JSON description",
    ),
    (
        "wheel_cylinder_off_axis.urdf",
        "error: tests/fixtures/errors/wheel_cylinder_off_axis.urdf: link 'wheel_left': drive wheel 'wheel_left_joint' has no collision cylinder along its axis to take the radius from; set platform.wheel_radius in a JSON description",
    ),
    (
        "negative_wheel_radius.urdf",
        "error: tests/fixtures/errors/negative_wheel_radius.urdf: link 'wheel_left': wheel radius must be positive, got -0.1",
    ),
];

/// Fixtures that load: they are the bases of the faulty ones, or check what is reported.
const VALID: &[&str] = &[
    "valid_base.urdf",
    "valid_mimic_caster.urdf",
    "json_valid.json",
    "json_valid_locked_leader.json",
    "valid_urdf_1_2.urdf",
    // Warned about (`a_wheel_centre_comes_from_its_collision_cylinder`).
    "wheel_cylinder_along_axis.urdf",
    "wheel_cylinder_eccentric.urdf",
];

#[test]
fn every_case_fails_with_its_one_line_message() {
    let mut failures = Vec::new();
    for &(file, expected) in CASES {
        let rel = format!("{DIR}/{file}");
        let out = mm(&["inspect", &rel]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit status {:?}, expected 2", out.status.code()));
        }
        if !stdout.is_empty() {
            problems.push(format!("stdout is not empty: {stdout:?}"));
        }
        if stderr.lines().count() != 1 || !stderr.ends_with('\n') {
            problems.push(format!(
                "stderr has {} lines, expected exactly one",
                stderr.lines().count()
            ));
        }
        if stderr.trim_end_matches('\n') != expected {
            problems.push(format!(
                "stderr differs:\n      got      {:?}\n      expected {expected:?}",
                stderr.trim_end_matches('\n')
            ));
        }
        if !problems.is_empty() {
            failures.push(format!("{rel}:\n    {}", problems.join("\n    ")));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn the_library_returns_the_same_errors_without_panicking() {
    // Integration tests run in the package root, so relative paths resolve as for the binary.
    assert_eq!(std::env::current_dir().unwrap(), root());
    for &(file, expected) in CASES {
        let rel = format!("{DIR}/{file}");
        let result = std::panic::catch_unwind(|| mm_codegen::load_model(&rel));
        match result {
            Err(_) => panic!("{rel}: load_model panicked"),
            Ok(Ok(_)) => panic!("{rel}: load_model accepted a faulty description"),
            Ok(Err(e)) => {
                let text = e.to_string();
                assert!(!text.contains('\n'), "{rel}: multi-line error {text:?}");
                assert_eq!(format!("error: {text}"), expected, "{rel}");
            }
        }
    }
}

#[test]
fn every_fixture_is_a_case_or_valid() {
    let mut listed: Vec<&str> = CASES
        .iter()
        .map(|c| c.0)
        .chain(VALID.iter().copied())
        .collect();
    listed.sort_unstable();
    let mut files: Vec<String> = std::fs::read_dir(root().join(DIR))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort_unstable();
    for f in &files {
        assert!(listed.contains(&f.as_str()), "fixture {f} is in no table");
    }
    for &(file, _) in CASES {
        if file != "no_such_file.urdf" {
            assert!(
                files.iter().any(|f| f == file),
                "case {file} has no fixture"
            );
        }
    }
    assert!(!files.iter().any(|f| f == "no_such_file.urdf"));
    assert!(CASES.len() >= 25);
}

#[test]
fn valid_fixtures_load() {
    for file in VALID {
        let rel = format!("{DIR}/{file}");
        let out = mm(&["inspect", &rel]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{rel}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "{rel}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn mimic_joints_and_casters_are_locked_and_reported() {
    let rel = format!("{DIR}/valid_mimic_caster.urdf");
    let model = mm_codegen::load_model(&rel).unwrap();
    let m = &model.mechanism;
    let locked: Vec<(&str, f64, &LockReason)> = m
        .locked
        .iter()
        .map(|l| (l.joint.as_str(), l.value, &l.reason))
        .collect();
    assert_eq!(
        locked,
        [
            ("finger_right_joint", 0.0, &LockReason::Mimic),
            ("caster_joint", 0.0, &LockReason::Caster),
        ]
    );
    // The leader stays a coordinate; the mimic and the caster are merged into their parents.
    assert!(m.coords.iter().any(|c| c == "finger_left_joint"));
    assert!(!m
        .coords
        .iter()
        .any(|c| c == "finger_right_joint" || c == "caster_joint"));
    assert_eq!(m.platform.wheels, ["wheel_right_joint", "wheel_left_joint"]);

    let text = mm(&["inspect", &rel]);
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(
        text.contains("  finger_right_joint at 0 (Mimic)\n"),
        "{text}"
    );
    assert!(text.contains("  caster_joint at 0 (Caster)\n"), "{text}");

    let json = mm(&["inspect", &rel, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let locked = v["locked_joints"].as_array().unwrap();
    assert!(locked
        .iter()
        .any(|l| l["joint"] == "finger_right_joint" && l["reason"] == "mimic"));
    assert!(locked
        .iter()
        .any(|l| l["joint"] == "caster_joint" && l["reason"] == "caster"));
}

#[test]
fn a_mimic_joint_follows_a_locked_leader() {
    let rel = format!("{DIR}/json_valid_locked_leader.json");
    let m = mm_codegen::load_mechanism(&rel).unwrap();
    let find = |name: &str| m.locked.iter().find(|l| l.joint == name).unwrap();
    assert_eq!(find("finger_left_joint").reason, LockReason::Requested);
    assert_eq!(find("finger_left_joint").value, 0.02);
    assert_eq!(find("finger_right_joint").reason, LockReason::Mimic);
    assert_eq!(find("finger_right_joint").value, 0.02);
}

/// Loads description text as far as the mechanism; any error must be one line.
fn check_no_panic(text: &str, path: &Path, what: &str) {
    let result = std::panic::catch_unwind(|| {
        mm_codegen::parse_description(text, path).and_then(|d| mm_codegen::mechanism::build(&d))
    });
    match result {
        Err(_) => panic!("{what}: panicked on\n{text}"),
        Ok(Err(e)) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "{what}: multi-line error {s:?}");
            assert!(
                s.starts_with(&format!("{}: ", path.display())),
                "{what}: {s}"
            );
        }
        Ok(Ok(_)) => {}
    }
}

#[test]
fn truncated_descriptions_give_one_line_errors() {
    for file in ["valid_base.urdf", "json_valid.json"] {
        let path = root().join(DIR).join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut cuts: Vec<usize> = text.char_indices().map(|(i, _)| i).collect();
        cuts.push(text.len());
        for &cut in &cuts[..cuts.len() - 1] {
            let part = &text[..cut];
            let result = std::panic::catch_unwind(|| mm_codegen::parse_description(part, &path));
            match result {
                Err(_) => panic!("{file} cut at byte {cut}: panicked"),
                Ok(Ok(_)) if text[cut..].trim().is_empty() => {}
                Ok(Ok(_)) => panic!("{file} cut at byte {cut}: accepted"),
                Ok(Err(e)) => assert!(!e.to_string().contains('\n')),
            }
        }
    }
}

#[test]
fn mutated_descriptions_never_panic() {
    // Deterministic pseudo-random byte edits (xorshift), each on a fresh copy.
    let replacements: &[&str] = &[
        "", "<", ">", "\"", "/", "=", "&", "-", "0", "1e308", "-1", "nan", "inf", " ", "x", "\n",
    ];
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for file in [
        "valid_base.urdf",
        "valid_mimic_caster.urdf",
        "json_valid.json",
    ] {
        let path = root().join(DIR).join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let bounds: Vec<usize> = text
            .char_indices()
            .map(|(i, _)| i)
            .chain(std::iter::once(text.len()))
            .collect();
        for round in 0..1500 {
            let a = bounds[(next() as usize) % bounds.len()];
            let len = (next() % 4) as usize;
            let b = bounds
                .iter()
                .copied()
                .find(|&x| x >= a + len)
                .unwrap_or(text.len());
            let r = replacements[(next() as usize) % replacements.len()];
            let mutated = format!("{}{r}{}", &text[..a], &text[b..]);
            check_no_panic(&mutated, &path, &format!("{file} mutation {round}"));
        }
    }
}

#[test]
fn the_readme_counts_the_cases() {
    let quoted = format!(
        "**Bad input**: {} malformed descriptions with their exact one-line errors",
        CASES.len()
    );
    assert_eq!(
        crate::readme_results::page_saying(&quoted).as_deref(),
        Some("docs/guide/validation.md"),
        "docs/guide/validation.md should say: {quoted}"
    );
}

/// A wheel's contact point lies below its collision cylinder's centre (projected onto its
/// axis), not below its joint origin: the left wheel's cylinder moved 15 mm outwards along the
/// axis moves its contact point with it (hand derivation: wheel centres at y = -0.2 and 0.215,
/// so v_x = r (y_l phidot_r - y_r phidot_l) / (y_l - y_r) and omega = r (phidot_r - phidot_l)
/// / (y_l - y_r)), and `mm inspect` warns; a cylinder off the axis (an eccentric wheel) is
/// warned about and the contact point stays below the axis.
#[test]
fn a_wheel_centre_comes_from_its_collision_cylinder() {
    let (r, y_r, y_l) = (0.1, -0.2, 0.215);
    let m = mm_codegen::load_mechanism(format!("{DIR}/wheel_cylinder_along_axis.urdf")).unwrap();
    let want = [
        [r * y_l / (y_l - y_r), 0.0, r / (y_l - y_r)],
        [-r * y_r / (y_l - y_r), 0.0, -r / (y_l - y_r)],
    ];
    for (got, want) in m.platform.velocity_map.iter().zip(&want) {
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-15, "{got:?} {want:?}");
        }
    }
    assert!((m.platform.track - (y_l - y_r)).abs() < 1e-15);
    assert_eq!(m.platform.centre_from_cylinder, [true, true]);
    let text = String::from_utf8(
        mm(&["inspect", &format!("{DIR}/wheel_cylinder_along_axis.urdf")]).stdout,
    )
    .unwrap();
    assert!(text.contains("\nwarning: drive wheel 'wheel_left_joint': its collision cylinder's centre is 15.0 mm from the joint origin along the axis; the contact point is taken below the cylinder's centre\n"), "{text}");
    assert!(
        text.contains(
            "\nwheel centres: the collision cylinders' centres, projected onto the wheels' axes"
        ),
        "{text}"
    );

    let base = mm_codegen::load_mechanism(format!("{DIR}/valid_base.urdf")).unwrap();
    assert!(base.warnings.is_empty(), "{:?}", base.warnings);
    let m = mm_codegen::load_mechanism(format!("{DIR}/wheel_cylinder_eccentric.urdf")).unwrap();
    assert_eq!(m.platform.velocity_map, base.platform.velocity_map);
    assert_eq!(
        m.warnings,
        ["drive wheel 'wheel_left_joint': its collision cylinder's centre is 3.0 mm off the joint's axis (an eccentric wheel); the contact point is taken below the axis"]
    );
    // A wheel radius that the JSON file sets against the cylinders: used, and warned about.
    let path = root().join(DIR).join("wheel_radius_override.json");
    let desc = mm_codegen::json::parse_json(
        r#"{ "urdf": "valid_base.urdf", "platform": { "wheel_radius": 0.12 } }"#,
        &path,
        &|p| Ok(std::fs::read_to_string(p).unwrap()),
    )
    .unwrap();
    let m = mm_codegen::mechanism::build(&desc).unwrap();
    assert_eq!(m.platform.radius, 0.12);
    assert_eq!(
        m.warnings,
        [
            "drive wheel 'wheel_right_joint': platform.wheel_radius = 0.12 differs from its collision cylinder's radius 0.1; the description's 0.12 is used",
            "drive wheel 'wheel_left_joint': platform.wheel_radius = 0.12 differs from its collision cylinder's radius 0.1; the description's 0.12 is used"
        ]
    );
}
