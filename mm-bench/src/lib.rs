//! Benchmarks of the generated models:
//! `cargo bench -p mm-bench --bench model_step --features large-robots` (see
//! `mm-bench/benches/model_step.rs` and, at the workspace root, `benches/peer/`). The library is
//! empty.
#![warn(missing_docs)]
