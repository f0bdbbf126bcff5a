// A negative mass in a JSON description.
mm_macros::robot_model!("tests/fixtures/errors/json_negative_mass.json");

fn main() {}
