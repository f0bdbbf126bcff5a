// A JSON syntax error.
mm_macros::robot_model!("tests/fixtures/errors/json_syntax.json");

fn main() {}
