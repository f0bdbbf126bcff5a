//! The `identify_csv` target: see `inputs::identify_csv`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "inputs.rs"]
mod inputs;

fuzz_target!(|data: &[u8]| inputs::identify_csv(data));
