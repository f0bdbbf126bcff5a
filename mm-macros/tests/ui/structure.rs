// Compile-fail cases: invalid kinematic structures.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// Two joints of one name.
mm_macros::robot_model!("tests/fixtures/errors/duplicate_joint.urdf");

// Two links of one name.
mm_macros::robot_model!("tests/fixtures/errors/duplicate_link.urdf");

// A joint whose child link does not exist.
mm_macros::robot_model!("tests/fixtures/errors/missing_child.urdf");

// A joint whose parent link does not exist.
mm_macros::robot_model!("tests/fixtures/errors/missing_parent.urdf");

// A link that is the child of two joints.
mm_macros::robot_model!("tests/fixtures/errors/kinematic_loop.urdf");

// A floating joint (unsupported).
mm_macros::robot_model!("tests/fixtures/errors/floating_joint.urdf");

// A planar joint (unsupported).
mm_macros::robot_model!("tests/fixtures/errors/planar_joint.urdf");

// A joint axis of zero length.
mm_macros::robot_model!("tests/fixtures/errors/zero_axis.urdf");

fn main() {}
