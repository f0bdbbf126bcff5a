// A JSON description that references a URDF that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/json_missing_urdf.json");

fn main() {}
