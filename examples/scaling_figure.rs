//! Draws docs/images/scaling.png from docs/scaling.csv: ns per call and counted operations of
//! the generated `control_terms` and `step_terms` (both strategies where built) against the
//! number of coordinates, with Pinocchio's step beside them. The numbers come from
//! `cargo bench -p mm-bench --bench model_step --features large-robots` and `benches/peer/build_and_run.sh` (docs/scaling.md).
//!
//!     cargo run --example scaling_figure

use mm_runtime::plot::{Figure, Panel, Series};
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/scaling.csv")).expect("docs/scaling.csv");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |name: &str| -> Vec<(f64, f64)> {
        let k = head.iter().position(|h| *h == name).expect("a column");
        rows.iter()
            .filter_map(|r| {
                let n: f64 = r[1].parse().ok()?;
                let v: f64 = r[k].parse().ok()?;
                Some((n, v))
            })
            .collect()
    };
    let (c, cc, s, sc) = (
        col("control_ns"),
        col("control_closed_ns"),
        col("step_ns"),
        col("step_closed_ns"),
    );
    let (pc, pl, cg) = (
        col("pinocchio_correct_ns"),
        col("pinocchio_lower_ns"),
        col("codegen_step_ns"),
    );
    let (co, cco, so, sco) = (
        col("control_ops"),
        col("control_closed_ops"),
        col("step_ops"),
        col("step_closed_ops"),
    );
    let time = Panel::new(
        "ns per call against the number of coordinates N (log scale)",
        "N [coordinates]",
        "time per call [ns]",
    )
    .log()
    .with(Series::new("control_terms (emitted)", &c, 0).markers())
    .with(
        Series::new("control_terms, closed form", &cc, 0)
            .dashed()
            .markers(),
    )
    .with(Series::new("step_terms (emitted)", &s, 1).markers())
    .with(
        Series::new("step_terms, closed form", &sc, 1)
            .dashed()
            .markers(),
    )
    .with(Series::new("Pinocchio correct step", &pc, 3).markers())
    .with(
        Series::new("Pinocchio lower bound", &pl, 3)
            .dashed()
            .markers(),
    )
    .with(Series::new("Pinocchio codegen step (CppADCodeGen)", &cg, 4).markers());
    let ops = Panel::new(
        "counted operations against N (log scale)",
        "N [coordinates]",
        "operations [1]",
    )
    .log()
    .with(Series::new("control_terms, recursive", &co, 0).markers())
    .with(
        Series::new("control_terms, closed form", &cco, 0)
            .dashed()
            .markers(),
    )
    .with(Series::new("step_terms, recursive", &so, 1).markers())
    .with(
        Series::new("step_terms, closed form", &sco, 1)
            .dashed()
            .markers(),
    );
    let out = root.join("docs/images/scaling.png");
    Figure::grid(vec![time, ops], 1, (900, 460))
        .save(&out)
        .expect("the figure is written");
    println!("wrote {}", out.display());
}
