//! The paper's simulation study (section 6): the RTR arm on the (2,0) platform tracks the circle
//! x_d = 10 sin t, y_d = -10 cos t, theta_d = t with the arm at (pi/2, 1, pi/2), under
//! a) the adaptive law of Theorem 1, b) exact linearization (computed torque with the true
//! parameters), c) Lee-Lee-Teng alone, and the adaptive law once more from small gains.
//!
//! Run with `cargo run --example circle`. Writes CSV logs, PNG figures and `summary.json` into
//! `target/circle/`. The gains, initial offset and parameter guess are
//! `mm_runtime::study::CircleStudy::paper()`.

use mm_runtime::study::{run_study, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle};
use std::path::PathBuf;

mm_macros::robot_model!("robots/rtr_2_0.urdf");

/// The workspace root (this example belongs to mm-runtime, one level below it).
fn workspace_root() -> PathBuf {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

fn main() {
    let out = workspace_root().join("target/circle");
    let study = CircleStudy::paper();
    let (summary, _) = match run_study(&Rtr20, &Circle::default(), &paper_arm(), &study, &out) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let robot = workspace_root().join("robots/rtr_2_0.urdf");
    if let Err(e) = mm_runtime::study::record_description(&out, &robot) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    println!("largest |error| over the last 10 % of each run (m, rad; e_2 in m):");
    println!(
        "{:<22} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "run", "t_end", "|e_x|", "|e_y|", "|e_theta|", "|e_1|", "|e_2|", "|e_3|", "max|u|"
    );
    for (name, a) in &summary.algorithms {
        let f = &a.max_abs_error_last_10pct;
        let umax = a.max_abs_torque.iter().cloned().fold(0.0, f64::max);
        println!(
            "{:<22} {:>7} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>10.1}",
            name, a.t_end, f.x, f.y, f.theta, f.arm[0], f.arm[1], f.arm[2], umax
        );
    }
    for (name, a) in summary
        .algorithms
        .iter()
        .filter(|(_, a)| a.algorithm == "adaptive")
    {
        let round = |v: &[f64]| -> Vec<f64> { v.iter().map(|k| (k * 1e3).round() / 1e3).collect() };
        println!(
            "{name}: K(0) = {:?} -> K_final = {:?}; V non-increasing: {} (largest increase {:.1e})",
            round(&a.k_initial),
            round(&a.k_final),
            a.v_nonincreasing,
            a.v_max_increase
        );
    }
    let e0 = &summary.algorithms["adaptive"].initial_abs_error;
    println!(
        "initial error of the tracked point (axle midpoint): |e_x| = {:.3} m, |e_y| = {:.3} m, |e_theta| = {:.3} rad",
        e0.x, e0.y, e0.theta
    );
    println!(
        "{} runs in {:.2} s wall; logs, figures and summary.json in {}",
        summary.algorithms.len(),
        summary.wall_seconds,
        out.display()
    );
}
