// A JSON description that is not well-formed JSON.
mm_macros::robot_model!("tests/fixtures/errors/json_syntax.json");

fn main() {}
