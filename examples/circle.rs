//! The paper's simulation study (section 6): the RTR arm on the (2,0) platform tracks the circle
//! x_d = 10 sin t, y_d = -10 cos t, theta_d = t with the arm at (pi/2, 1, pi/2), under
//! a) the adaptive law of Theorem 1, b) exact linearization, c) Lee-Lee-Teng alone.
//!
//! Run with `cargo run --example circle` (or `--release`). Writes CSV logs, PNG figures and
//! `summary.json` into `target/circle/`. The gains, initial offset and parameter guess are
//! `mm_runtime::study::CircleStudy::paper()`.

use mm_runtime::study::{run_study, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle};
use std::path::PathBuf;

mm_macros::robot_model!("robots/rtr_2_0.urdf");

fn main() {
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/circle");
    let study = CircleStudy::paper();
    match run_study(&Rtr20, &Circle::default(), &paper_arm(), &study, &out) {
        Ok((summary, logs)) => {
            println!(
                "{:<20} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12}",
                "algorithm", "|e_x|", "|e_y|", "|e_theta|", "|e_1|", "|e_2|", "|e_3|", "max|u|"
            );
            for (name, a) in &summary.algorithms {
                let f = &a.final_abs_error;
                let umax = a.max_abs_torque.iter().cloned().fold(0.0, f64::max);
                println!(
                    "{:<20} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>12.3}",
                    name, f.x, f.y, f.theta, f.arm[0], f.arm[1], f.arm[2], umax
                );
            }
            let ad = &summary.algorithms["adaptive"];
            println!(
                "adaptive: K_final = {:?}, V non-increasing: {} (largest increase {:.2e})",
                ad.k_final
                    .iter()
                    .map(|k| (k * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                ad.v_nonincreasing,
                ad.v_max_increase
            );
            // K settled: relative change over the last tenth of the run.
            if let Some(ad) = logs.iter().find(|l| l.algorithm.name() == "adaptive") {
                let s = &ad.samples;
                let end = s.last().expect("samples");
                let t90 = 0.9 * end.t;
                let at90 = s.iter().find(|x| x.t >= t90).expect("samples");
                let change = end
                    .k
                    .iter()
                    .zip(&at90.k)
                    .map(|(a, b)| (a - b).abs() / a.abs())
                    .fold(0.0, f64::max);
                println!("adaptive: K changed by at most {:.2e} (relative) over the last tenth of the run", change);
            }
            println!(
                "{} s simulated per algorithm in {:.2} s wall; logs, figures and summary.json in {}",
                summary.sim_seconds,
                summary.wall_seconds,
                out.display()
            );
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
