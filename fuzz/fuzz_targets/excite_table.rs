//! The `excite_table` target: see `inputs::excite_table`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "inputs.rs"]
mod inputs;

fuzz_target!(|data: &[u8]| inputs::excite_table(data));
