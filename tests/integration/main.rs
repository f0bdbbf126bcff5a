//! The integration tests of the toolkit, as one test binary: one link, and one expansion of
//! each compiled-in model (`support`), for every module below.

mod support;

mod allocation;
mod certificates;
mod cli_pipes;
mod closed_loop;
mod controller;
mod emitted_model;
mod errors;
mod eval_cli;
mod export_mjcf;
mod friction;
mod fuzz_regressions;
mod golden_model;
mod identify;
mod json_description;
mod limits;
mod natural_adaptation;
mod numerical_faults;
mod pinocchio_reference;
mod platforms;
mod readme_results;
mod robust_adaptation;
mod round_trips;
mod sampled_adaptation;
mod scenario_init;
mod simulate_cli;
mod sweep_cli;
mod user_crate;
