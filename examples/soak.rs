//! Soak runs: the tool and the controller over hours, with the process's memory watched.
//!
//!     cargo run --release --example soak -- loop [--hours 24] [--out target/soak]
//!     cargo run --release --example soak -- sweep --runs N [--out target/soak]
//!
//! - `loop`: the adaptive law on rtr_2_0 sampled at 1 kHz for `--hours` of simulated time
//!   (default 24 h) on the noise study's circle (measurement noise on q and z, an unmodelled
//!   disturbance torque, mm_runtime::noise::noisy_study) with every robust option on:
//!   sigma-modification of K and a_hat, the dead zone, projection of a_hat onto physical
//!   bounds and of K onto K(0) + 0.05. A thread samples the resident set every 2 s of wall
//!   time. It prints, per simulated hour, V, the largest K_i, the largest |a_hat_i - a_i| and
//!   the RMS errors, checks that K and a_hat stayed within their projections, and writes
//!   `<out>/loop.png`, `<out>/loop.csv` (per logged minute) and `<out>/loop_memory.csv`.
//! - `sweep`: runs `mm sweep scenarios/sweep_circle.toml --runs N` (the release binary, both
//!   cores) and samples the child's resident set every 5 s until it ends; writes
//!   `<out>/sweep_memory.csv` and `<out>/sweep.png`, and the sweep's own report under
//!   `<out>/sweep/`.
//!
//! docs/soak.md has the commands, the figures and what they measured.

use mm_runtime::control::Robust;
use mm_runtime::controller::Algorithm;
use mm_runtime::noise::noisy_study;
use mm_runtime::plot::{Figure, Panel, Series};
use mm_runtime::study::run_algorithm;
use mm_runtime::trajectory::{paper_arm, Circle};
use mm_runtime::{ParamSet, RobotModel};
use mm_tool::compiled::Rtr20;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The resident set of process `pid` ("self" for this one), bytes (`VmRSS` of
/// `/proc/<pid>/status`, which the kernel gives in kB whatever the page size).
fn resident(pid: &str) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// (wall s, resident MiB) samples, filled by [`watch`]'s thread.
type Memory = Arc<Mutex<Vec<(f64, f64)>>>;

/// Samples the resident set of `pid` every `every` until `stop`.
fn watch(
    pid: String,
    every: Duration,
    stop: Arc<AtomicBool>,
) -> (std::thread::JoinHandle<()>, Memory) {
    let samples = Arc::new(Mutex::new(Vec::new()));
    let out = samples.clone();
    let start = Instant::now();
    let handle = std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            if let Some(r) = resident(&pid) {
                let mut s = out.lock().unwrap_or_else(|e| e.into_inner());
                s.push((start.elapsed().as_secs_f64(), r as f64 / (1 << 20) as f64));
            }
            std::thread::sleep(every);
        }
    });
    (handle, samples)
}

fn write_memory(path: &Path, samples: &[(f64, f64)]) -> std::io::Result<()> {
    let mut text = String::from("wall_s,resident_mib\n");
    for (t, m) in samples {
        text.push_str(&format!("{t:.1},{m:.3}\n"));
    }
    std::fs::write(path, text)
}

/// The largest and smallest resident set after the first tenth of the samples (the warm-up).
fn settled(samples: &[(f64, f64)]) -> (f64, f64) {
    let tail = &samples[samples.len() / 10..];
    let lo = tail.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let hi = tail.iter().map(|s| s.1).fold(0.0, f64::max);
    (lo, hi)
}

/// The robust options of the soak: every one of them, the noise study's projection and dead
/// zone with its sigma-modification.
fn robust() -> Robust {
    let both = mm_runtime::noise::noise_variants(&Rtr20)
        .into_iter()
        .find(|v| v.name == "projection + dead zone")
        .expect("the noise study's variant")
        .robust;
    Robust {
        sigma_k: 0.05,
        sigma_a: 0.05,
        ..both
    }
}

fn run_loop(hours: f64, out: &Path) -> Result<(), String> {
    let mut study = noisy_study(hours * 3600.0, 1000.0);
    study.sim.log_interval = 60.0;
    study.robust = robust();
    let stop = Arc::new(AtomicBool::new(false));
    let (watcher, memory) = watch("self".into(), Duration::from_secs(2), stop.clone());
    let start = Instant::now();
    let log = run_algorithm(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &study,
        Algorithm::Adaptive,
    )
    .map_err(|e| format!("the soak loop stopped: {e}"))?;
    let wall = start.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    watcher.join().map_err(|_| "the memory watcher panicked")?;
    let memory = memory.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let a = Rtr20.param_values(ParamSet::Standard);
    let (lo_a, hi_a) = study.robust.projection.clone().expect("projection on");
    let k_bound = study.robust.gain_bound.clone().expect("gain bound on");
    let mut csv = String::from("t,V,max_K,max_abs_a_hat_minus_a,platform_error,arm_error\n");
    let (mut within, mut worst_k, mut worst_a) = (true, 0.0f64, 0.0f64);
    for s in &log.samples {
        let (max_k, da, pe, ae) = figures(s, a);
        within &= s.k.iter().zip(&k_bound).all(|(k, b)| *k <= b + 1e-12);
        within &= s
            .a_hat
            .iter()
            .zip(lo_a.iter().zip(&hi_a))
            .all(|(h, (lo, hi))| *h >= lo - 1e-12 && *h <= hi + 1e-12);
        worst_k = worst_k.max(max_k);
        worst_a = worst_a.max(da);
        csv.push_str(&format!("{},{},{max_k},{da},{pe},{ae}\n", s.t, s.v));
    }
    std::fs::write(out.join("loop.csv"), csv).map_err(|e| e.to_string())?;
    write_memory(&out.join("loop_memory.csv"), &memory).map_err(|e| e.to_string())?;
    println!("hour        V   max K_i   max|a_hat - a|   platform |e|   arm |e|");
    // The logged samples nearest each whole hour.
    let on_the_hour = |t: f64| (t - (t / 3600.0).round() * 3600.0).abs() < 1.0;
    for s in log.samples.iter().filter(|s| on_the_hour(s.t)) {
        let (max_k, da, pe, ae) = figures(s, a);
        println!(
            "{:>4} {:>9.3} {max_k:>9.3} {da:>16.4e} {pe:>14.3e} {ae:>9.3e}",
            (s.t / 3600.0).round(),
            s.v
        );
    }
    let (lo, hi) = settled(&memory);
    let log_mib = log_bytes(&log.samples) as f64 / (1 << 20) as f64;
    println!(
        "{hours} h simulated in {wall:.0} s wall, no fault; K and a_hat within their projections: {within} (largest K_i {worst_k:.3}, largest |a_hat_i - a_i| {worst_a:.3e}); resident set after the first tenth {lo:.1} to {hi:.1} MiB ({} samples), the log itself {log_mib:.2} MiB ({} samples of {:.0} bytes)",
        memory.len(),
        log.samples.len(),
        log_mib * (1 << 20) as f64 / log.samples.len().max(1) as f64
    );
    loop_figure(&log.samples, &memory, log_mib, &out.join("loop.png"))?;
    if within {
        Ok(())
    } else {
        Err("K or a_hat left its projection".into())
    }
}

/// A logged sample's largest K_i, largest |a_hat_i - a_i|, |platform error| and |arm error|.
fn figures(s: &mm_runtime::control::Sample, a: &[f64]) -> (f64, f64, f64, f64) {
    let max_k = s.k.iter().cloned().fold(0.0, f64::max);
    let da = s
        .a_hat
        .iter()
        .zip(a)
        .map(|(h, a)| (h - a).abs())
        .fold(0.0, f64::max);
    let pe = s.platform_error[0].hypot(s.platform_error[1]);
    let ae = s.arm_error.iter().map(|e| e * e).sum::<f64>().sqrt();
    (max_k, da, pe, ae)
}

/// The heap and inline bytes of a run's logged samples (what the run keeps by design; the
/// resident set may grow by this much and no more).
fn log_bytes(samples: &Vec<mm_runtime::control::Sample>) -> usize {
    let v = |x: &Vec<f64>| x.capacity() * std::mem::size_of::<f64>();
    samples
        .iter()
        .map(|s| {
            std::mem::size_of::<mm_runtime::control::Sample>()
                + [
                    &s.arm_error,
                    &s.e_z,
                    &s.u,
                    &s.k,
                    &s.a_hat,
                    &s.q,
                    &s.z,
                    &s.k_dot,
                    &s.a_hat_dot,
                ]
                .iter()
                .map(|x| v(x))
                .sum::<usize>()
        })
        .sum::<usize>()
        + samples.capacity().saturating_sub(samples.len())
            * std::mem::size_of::<mm_runtime::control::Sample>()
}

fn loop_figure(
    samples: &[mm_runtime::control::Sample],
    memory: &[(f64, f64)],
    log_mib: f64,
    path: &Path,
) -> Result<(), String> {
    let h = |s: &mm_runtime::control::Sample| s.t / 3600.0;
    let v: Vec<(f64, f64)> = samples.iter().map(|s| (h(s), s.v)).collect();
    let nz = samples.first().map_or(0, |s| s.k.len());
    let k0: Vec<f64> = samples.first().map(|s| s.k.clone()).unwrap_or_default();
    let k: Vec<Vec<(f64, f64)>> = (0..nz)
        .map(|i| samples.iter().map(|s| (h(s), s.k[i] / k0[i])).collect())
        .collect();
    let e: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (h(s), s.platform_error[0].hypot(s.platform_error[1])))
        .collect();
    let mut kp = Panel::new(
        "K_i(t) / K_i(0): bounded by the projection",
        "t [h]",
        "K_i / K_i(0) [1]",
    );
    for (i, d) in k.iter().enumerate() {
        kp = kp.with(Series::new(format!("K_{}", i + 1), d, i));
    }
    let panels = vec![
        Panel::new(
            "V(t) under noise (bounded, not decreasing)",
            "t [h]",
            "V [J]",
        )
        .with(Series::new("V", &v, 0)),
        kp,
        Panel::new("|platform error| at each logged minute", "t [h]", "|e| [m]")
            .log()
            .with(Series::new("platform", &e, 0)),
        Panel::new(
            format!(
                "resident set of the process (the log it keeps: {log_mib:.2} MiB in {} samples)",
                samples.len()
            ),
            "wall time [s]",
            "resident [MiB]",
        )
        .with(Series::new("resident set", memory, 3)),
    ];
    Figure::column(panels).save(path).map_err(|e| e.to_string())
}

fn run_sweep(runs: usize, out: &Path) -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mm = root.join("target/release/mm");
    let sweep_out = out.join("sweep");
    let start = Instant::now();
    let mut child = std::process::Command::new(&mm)
        .arg("sweep")
        .arg(root.join("scenarios/sweep_circle.toml"))
        .args(["--runs", &runs.to_string(), "--quiet", "--out"])
        .arg(&sweep_out)
        .spawn()
        .map_err(|e| {
            format!(
                "{}: {e} (build it with cargo build --release)",
                mm.display()
            )
        })?;
    let stop = Arc::new(AtomicBool::new(false));
    let (watcher, memory) = watch(child.id().to_string(), Duration::from_secs(5), stop.clone());
    let status = child.wait().map_err(|e| e.to_string())?;
    stop.store(true, Ordering::Relaxed);
    watcher.join().map_err(|_| "the memory watcher panicked")?;
    let wall = start.elapsed().as_secs_f64();
    let memory = memory.lock().unwrap_or_else(|e| e.into_inner()).clone();
    write_memory(&out.join("sweep_memory.csv"), &memory).map_err(|e| e.to_string())?;
    let (lo, hi) = settled(&memory);
    println!(
        "mm sweep of {runs} runs: {status} after {wall:.0} s wall; resident set after the first tenth {lo:.1} to {hi:.1} MiB ({} samples)",
        memory.len()
    );
    Figure::column(vec![Panel::new(
        format!("resident set of mm sweep ({runs} runs, {wall:.0} s)"),
        "wall time [s]",
        "resident [MiB]",
    )
    .with(Series::new("resident set", &memory, 3))])
    .save(&out.join("sweep.png"))
    .map_err(|e| e.to_string())?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("mm sweep: {status}"))
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let out = PathBuf::from(value("--out").unwrap_or_else(|| "target/soak".into()));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: {}: {e}", out.display());
        return ExitCode::from(2);
    }
    let number = |name: &str, default: f64| -> Result<f64, String> {
        match value(name) {
            None => Ok(default),
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or(format!("{name} {v}: must be a number > 0")),
        }
    };
    let result = match args.first().map(String::as_str) {
        Some("loop") => number("--hours", 24.0).and_then(|h| run_loop(h, &out)),
        Some("sweep") => number("--runs", 2000.0).and_then(|n| run_sweep(n as usize, &out)),
        _ => Err("usage: soak loop [--hours H] | soak sweep --runs N  [--out DIR]".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
