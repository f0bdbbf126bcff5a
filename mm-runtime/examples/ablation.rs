//! What the universal gains buy: the paper's study from small gains (K(0) = 0.5 Q*_ii on every
//! entry, the wheels' too), sampled at 1 kHz for 400 s, with K fixed and with K adapting.
//! `cargo run -p mm-runtime --example ablation` prints the table and writes
//! target/ablation/ablation.png.

use mm_runtime::ablation::{ablation_table, plot_ablation, run_ablation, small_gain_study};
use mm_runtime::trajectory::{paper_arm, Circle};

mm_macros::robot_model!("robots/rtr_2_0.urdf");

fn main() {
    let result = small_gain_study(&Rtr20, 400.0)
        .and_then(|study| run_ablation(&Rtr20, &Circle::default(), &paper_arm(), &study));
    let ablation = match result {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!("{}", ablation_table(&ablation));
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/ablation");
    let file = out.join("ablation.png");
    if let Err(e) = std::fs::create_dir_all(&out)
        .map_err(|e| e.to_string())
        .and_then(|_| plot_ablation(&ablation, &file).map_err(|e| e.to_string()))
    {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    println!("figure in {}", file.display());
}
