//! The `snapshot_json` target: see `inputs::snapshot_json`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::{Path, PathBuf};

#[path = "inputs.rs"]
mod inputs;

/// The repository's root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fuzz_target!(|data: &[u8]| inputs::snapshot_json(&root(), data));
