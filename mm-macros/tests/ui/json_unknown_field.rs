// A JSON description with a misspelt field.
mm_macros::robot_model!("tests/fixtures/errors/json_unknown_field.json");

fn main() {}
