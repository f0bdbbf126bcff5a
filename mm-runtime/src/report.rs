//! Logs, plots and summaries of simulation runs: CSV files, PNG figures (plotters) and the
//! summary JSON of the circle study.

use crate::sim::RunLog;
use plotters::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Writes a run's samples as CSV (one row per logged instant).
pub fn write_csv(log: &RunLog, path: &Path) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    let s0 = &log.samples[0];
    let mut head = vec![
        "t".to_string(),
        "x".into(),
        "y".into(),
        "theta".into(),
        "x_d".into(),
        "y_d".into(),
        "theta_d".into(),
        "e_x".into(),
        "e_y".into(),
        "e_theta".into(),
    ];
    head.extend((0..s0.arm_error.len()).map(|i| format!("e_{}", i + 1)));
    head.extend((0..s0.e_z.len()).map(|i| format!("e_z{}", i + 1)));
    head.extend((0..s0.u.len()).map(|i| format!("u{}", i + 1)));
    head.extend((0..s0.k.len()).map(|i| format!("K{}", i + 1)));
    head.push("V".into());
    head.extend((0..s0.a_hat.len()).map(|i| format!("a_hat{}", i + 1)));
    writeln!(f, "{}", head.join(","))?;
    for s in &log.samples {
        let mut row = vec![s.t];
        row.extend(s.pose);
        row.extend(s.desired);
        row.extend(s.platform_error);
        row.extend(&s.arm_error);
        row.extend(&s.e_z);
        row.extend(&s.u);
        row.extend(&s.k);
        row.push(s.v);
        row.extend(&s.a_hat);
        let line: Vec<String> = row.iter().map(|v| format!("{v:.10e}")).collect();
        writeln!(f, "{}", line.join(","))?;
    }
    Ok(())
}

/// One curve of a plot panel.
pub struct Curve<'a> {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: &'a [(f64, f64)],
}

/// One panel: a title, axis labels and curves.
pub struct Panel<'a> {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: String,
    /// Curves.
    pub curves: Vec<Curve<'a>>,
}

fn range(points: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in points.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0)).max(1e-12);
    (lo - pad, hi + pad)
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Draws panels stacked vertically into one PNG.
pub fn plot_panels(path: &Path, panels: &[Panel<'_>], equal_aspect: bool) -> Result<(), String> {
    register_font();
    let height = if equal_aspect {
        800
    } else {
        300 * panels.len() as u32
    };
    let root = BitMapBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len(), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (x0, x1) = range(
            panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0)),
        );
        let (mut y0, mut y1) = range(
            panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.1)),
        );
        let (mut x0, mut x1) = (x0, x1);
        if equal_aspect {
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            let half = ((x1 - x0).max(y1 - y0)) / 2.0;
            x0 = cx - half;
            x1 = cx + half;
            y0 = cy - half;
            y1 = cy + half;
        }
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, c) in panel.curves.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    c.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(c.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
        }
        if panel.curves.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

/// Per-algorithm figures of the circle study.
#[derive(Clone, Debug, Serialize)]
pub struct AlgorithmSummary {
    /// |error| at the end of the run.
    pub final_abs_error: ErrorSet,
    /// RMS error over the run.
    pub rms_error: ErrorSet,
    /// Largest |u_i| over the run.
    pub max_abs_torque: Vec<f64>,
    /// K at the end (empty for algorithms without adaptive gains).
    #[serde(rename = "K_final")]
    pub k_final: Vec<f64>,
    /// Whether V never increased by more than the tolerance between logged samples.
    #[serde(rename = "V_nonincreasing")]
    pub v_nonincreasing: bool,
    /// The largest increase of V between consecutive logged samples.
    #[serde(rename = "V_max_increase")]
    pub v_max_increase: f64,
}

/// Errors of the platform (unicycle point, world frame) and the arm joints.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorSet {
    /// x_d - x.
    pub x: f64,
    /// y_d - y.
    pub y: f64,
    /// theta_d - theta.
    pub theta: f64,
    /// e_i = q_ri - q_rdi.
    pub arm: Vec<f64>,
}

/// Summarizes a run; V counts as non-increasing when no increase exceeds `v_tol` times its
/// initial value.
pub fn summarize(log: &RunLog, v_tol: f64) -> AlgorithmSummary {
    let s = &log.samples;
    let last = s.last().expect("a run has samples");
    let n = s.len() as f64;
    let rms = |f: &dyn Fn(&crate::control::Sample) -> f64| {
        (s.iter().map(|x| f(x).powi(2)).sum::<f64>() / n).sqrt()
    };
    let arm_len = last.arm_error.len();
    let mut max_u = vec![0.0f64; last.u.len()];
    for x in s {
        for (m, u) in max_u.iter_mut().zip(&x.u) {
            *m = m.max(u.abs());
        }
    }
    let mut inc: f64 = 0.0;
    for w in s.windows(2) {
        inc = inc.max(w[1].v - w[0].v);
    }
    AlgorithmSummary {
        final_abs_error: ErrorSet {
            x: last.platform_error[0].abs(),
            y: last.platform_error[1].abs(),
            theta: last.platform_error[2].abs(),
            arm: last.arm_error.iter().map(|e| e.abs()).collect(),
        },
        rms_error: ErrorSet {
            x: rms(&|x| x.platform_error[0]),
            y: rms(&|x| x.platform_error[1]),
            theta: rms(&|x| x.platform_error[2]),
            arm: (0..arm_len).map(|i| rms(&|x| x.arm_error[i])).collect(),
        },
        max_abs_torque: max_u,
        k_final: last.k.clone(),
        v_nonincreasing: inc <= v_tol * s[0].v.abs().max(1e-300),
        v_max_increase: inc,
    }
}
