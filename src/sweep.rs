//! Monte Carlo sweeps (`mm sweep SCENARIO.toml --runs N`): many runs of one controller with the
//! initial parameter estimate, the initial offset and the measurement noise drawn at random, run
//! in parallel; the success rate and the distribution of the final errors.
//!
//! Run `i` draws everything from a seed derived from `(seed, i)` only, so its result does not
//! depend on the thread count or on sharding: `--shard K/N` runs the runs with
//! `i % N == K - 1`, and `mm sweep merge` combines the slices' files into the same report as a
//! whole run.
//!
//! The optional `[sweep]` table of a scenario (all keys optional):
//!
//! ```toml
//! [sweep]
//! runs = 100                     # default for --runs
//! seed = 1                       # default for --seed
//! tolerance = 1e-2               # success: final |platform error| and |arm error| below this
//! algorithm = "adaptive"         # adaptive | exact_linearization | kinematic
//! guess_factor = [0.3, 1.5]      # a_hat(0) = f a, f uniform in this range
//! position_offset = 0.5          # root x, y perturbed uniformly by +- this (m)
//! heading_offset = 0.3           # root theta perturbed by +- this (rad)
//! arm_offset = 0.3               # each arm joint perturbed by +- this
//! noise = [[0.0, 0.0], [1e-4, 1e-3], [1e-3, 1e-2]]   # (q_std, z_std) levels, one drawn per run
//! ```
//!
//! Noise needs sampled-data control: without `simulation.control_rate` the runs are noise-free
//! and the report says so.
//!
//! Files: `OUT/shard-K-of-N.jsonl` (a header line, then one line per run in index order, written
//! as the runs finish, under the name `shard-K-of-N.jsonl.part` until the last one has), and for
//! a whole sweep or a merge `OUT/report.json` and `OUT/histogram.png`; OUT is
//! `<scenario output>/sweep` unless given. Neither a sweep nor a merge keeps its runs in
//! memory: the report is tallied from the file a line at a time ([`Tally`] keeps the counts,
//! the failed runs' messages and two error norms a run).

use crate::scenario::Prepared;
use mm_runtime::control::{Algorithm, Noise};
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{ArmTrajectory, PlatformTrajectory};
use mm_runtime::RobotModel;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

mod report;
mod shard;

pub use report::{to_text, write_report, Quantiles, Report, Tally};
pub use shard::{merge, shard_file_name, ShardReader, ShardWriter};

/// The `[sweep]` table of a scenario.
#[derive(Deserialize, Serialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSpec {
    /// Default run count.
    pub runs: usize,
    /// Default base seed.
    pub seed: u64,
    /// Success threshold on the final error norms.
    pub tolerance: f64,
    /// The controller.
    pub algorithm: String,
    /// Range of the initial-estimate factor.
    pub guess_factor: [f64; 2],
    /// Half-width of the uniform root x, y offset (m).
    pub position_offset: f64,
    /// Half-width of the uniform root heading offset (rad).
    pub heading_offset: f64,
    /// Half-width of the uniform offset of each arm joint.
    pub arm_offset: f64,
    /// Noise levels (q_std, z_std); one drawn uniformly per run.
    pub noise: Vec<[f64; 2]>,
}

impl Default for SweepSpec {
    fn default() -> Self {
        SweepSpec {
            runs: 100,
            seed: 1,
            tolerance: 1e-2,
            algorithm: "adaptive".into(),
            guess_factor: [0.3, 1.5],
            position_offset: 0.5,
            heading_offset: 0.3,
            arm_offset: 0.3,
            noise: vec![[0.0, 0.0], [1e-4, 1e-3], [1e-3, 1e-2]],
        }
    }
}

impl SweepSpec {
    fn validate(&self) -> Result<(), String> {
        let [lo, hi] = self.guess_factor;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!(
                "sweep.guess_factor: need lo <= hi, got [{lo}, {hi}]"
            ));
        }
        for (name, v) in [
            ("position_offset", self.position_offset),
            ("heading_offset", self.heading_offset),
            ("arm_offset", self.arm_offset),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("sweep.{name}: need a finite value >= 0, got {v}"));
            }
        }
        if self
            .noise
            .iter()
            .flatten()
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err("sweep.noise: standard deviations must be finite and >= 0".into());
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!(
                "tolerance: need a positive value, got {}",
                self.tolerance
            ));
        }
        algorithm(&self.algorithm).map(|_| ())
    }
}

fn algorithm(name: &str) -> Result<Algorithm, String> {
    Algorithm::from_name(name).map_err(|e| format!("sweep.algorithm: {e}"))
}

/// A `--shard K/N` slice (1-based K).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, 1..=N.
    pub k: usize,
    /// N.
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N` with 1 <= K <= N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard: expected K/N with 1 <= K <= N, got '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether run `index` belongs to this slice.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// Command-line options of a sweep.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Run count (default: the `[sweep]` table's).
    pub runs: Option<usize>,
    /// The slice to run (default: whole).
    pub shard: Option<Shard>,
    /// Base seed.
    pub seed: Option<u64>,
    /// Success threshold.
    pub tolerance: Option<f64>,
    /// End time override.
    pub t_end: Option<f64>,
    /// Output directory (default `<scenario output>/sweep`).
    pub out: Option<PathBuf>,
}

/// What identifies a sweep; the first line of every shard file.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Header {
    /// Always "header".
    pub kind: String,
    /// The scenario file as given.
    pub scenario: String,
    /// FNV-1a 64 of the scenario file and the robot description, hex.
    pub scenario_hash: String,
    /// Total run count.
    pub runs: usize,
    /// N of the slicing.
    pub shards: usize,
    /// K of this file (1-based).
    pub shard: usize,
    /// Base seed.
    pub seed: u64,
    /// Success threshold.
    pub tolerance: f64,
    /// Simulated time per run.
    pub t_end: f64,
    /// The controller.
    pub algorithm: String,
    /// The draw settings.
    pub spec: SweepSpec,
    /// Whether noise was applied (needs simulation.control_rate).
    pub noise_applied: bool,
}

impl Header {
    pub(crate) fn same_sweep(&self, o: &Header) -> bool {
        self.scenario_hash == o.scenario_hash
            && self.runs == o.runs
            && self.shards == o.shards
            && self.seed == o.seed
            && self.tolerance == o.tolerance
            && self.t_end == o.t_end
            && self.algorithm == o.algorithm
            && self.spec == o.spec
            && self.noise_applied == o.noise_applied
    }
}

/// Parameters drawn for one run.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Drawn {
    /// a_hat(0) = guess_factor * a.
    pub guess_factor: f64,
    /// Initial root pose.
    pub root_pose0: Vec<f64>,
    /// Initial arm posture.
    pub arm0: Vec<f64>,
    /// (q_std, z_std) drawn; applied only with sampled-data control.
    pub noise: [f64; 2],
    /// Seed of the noise generator.
    pub noise_seed: u64,
}

/// One run's result; one line of a shard file.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Always "run".
    pub kind: String,
    /// Run index, 0-based.
    pub index: usize,
    /// The run's seed, from (base seed, index).
    pub seed: u64,
    /// What was drawn.
    pub drawn: Drawn,
    /// Completed and both final error norms below the tolerance.
    pub success: bool,
    /// Final platform error: the largest |e_x|, |e_y|, |e_theta| over the last 10 % of the run,
    /// if the run completed.
    pub final_platform_error: Option<[f64; 3]>,
    /// Final arm error: the largest |e_i| over the last 10 % of the run, if it completed.
    pub final_arm_error: Option<Vec<f64>>,
    /// The largest |(e_x, e_y, e_theta)| over the last 10 % of the run.
    pub platform_error_norm: Option<f64>,
    /// The largest |e| (arm) over the last 10 % of the run.
    pub arm_error_norm: Option<f64>,
    /// Why the run stopped, if it failed.
    pub error: Option<String>,
}

/// FNV-1a, 64 bits.
pub fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        // Separator, so that ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of a sweep with base seed `seed`.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    splitmix(splitmix(seed) ^ splitmix(index as u64 ^ 0x5EED_5EED_5EED_5EED))
}

/// SplitMix64 stream.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn sym(&mut self, half: f64) -> f64 {
        self.uniform(-half, half)
    }
}

/// The draws of run `index` (fixed order, so a run's draws depend on its seed only).
pub fn draw(spec: &SweepSpec, base: &CircleStudy, seed: u64) -> Drawn {
    let mut r = Rng(seed);
    let guess_factor = r.uniform(spec.guess_factor[0], spec.guess_factor[1]);
    let p = &base.root_pose0;
    // x, y, then theta (a fixed base has no pose and draws nothing for it).
    let root_pose0 = if p.is_empty() {
        vec![]
    } else {
        vec![
            p[0] + r.sym(spec.position_offset),
            p[1] + r.sym(spec.position_offset),
            p[2] + r.sym(spec.heading_offset),
        ]
    };
    let arm0 = base
        .arm0
        .iter()
        .map(|q| q + r.sym(spec.arm_offset))
        .collect();
    let noise = if spec.noise.is_empty() {
        [0.0, 0.0]
    } else {
        spec.noise[(r.next() % spec.noise.len() as u64) as usize]
    };
    let noise_seed = r.next();
    Drawn {
        guess_factor,
        root_pose0,
        arm0,
        noise,
        noise_seed,
    }
}

/// A sweep ready to run: the scenario, the header and the indices of this slice.
pub struct Plan {
    /// The header of the shard file.
    pub header: Header,
    /// The base study (t_end applied).
    pub study: CircleStudy,
    /// Where the files go.
    pub out: PathBuf,
    /// A note for the user (noise off), if any.
    pub note: Option<String>,
}

/// Builds the plan from a loaded scenario and the options.
pub fn plan(
    path: &Path,
    prep: &Prepared,
    robot_bytes: &[u8],
    opts: &Options,
) -> Result<Plan, String> {
    let scenario_bytes =
        std::fs::read(path).map_err(|e| format!("{}: cannot read file: {e}", path.display()))?;
    if prep.gain_rule.is_some() || prep.projection.is_some() || prep.limits.is_none() {
        return Err(format!(
            "{}: the gain rule, the projection box and the limits' default are applied on the model before planning (Prepared::study_for)",
            path.display()
        ));
    }
    let mut spec = prep.sweep.clone().unwrap_or_default();
    if let Some(t) = opts.tolerance {
        spec.tolerance = t;
    }
    spec.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let runs = opts.runs.unwrap_or(spec.runs);
    if runs == 0 {
        return Err("--runs: need at least one run".into());
    }
    let seed = opts.seed.unwrap_or(spec.seed);
    let shard = opts.shard.unwrap_or(Shard::WHOLE);
    let mut study = prep.study.clone();
    if let Some(t) = opts.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("--t-end: need a positive time, got {t}"));
        }
        study.sim.t_end = t;
    }
    let noise_applied =
        study.sim.control_rate.is_some() && spec.noise.iter().flatten().any(|v| *v > 0.0);
    let note = if study.sim.control_rate.is_none() && spec.noise.iter().flatten().any(|v| *v > 0.0)
    {
        Some(
            "noise off: the scenario has no simulation.control_rate (measurement noise needs \
             sampled-data control)"
                .to_string(),
        )
    } else {
        None
    };
    let header = Header {
        kind: "header".into(),
        scenario: path.display().to_string(),
        scenario_hash: format!("{:016x}", fnv1a(&[&scenario_bytes, robot_bytes])),
        runs,
        shards: shard.n,
        shard: shard.k,
        seed,
        tolerance: spec.tolerance,
        t_end: study.sim.t_end,
        algorithm: spec.algorithm.clone(),
        spec,
        noise_applied,
    };
    Ok(Plan {
        header,
        study,
        out: opts
            .out
            .clone()
            .unwrap_or_else(|| prep.output.join("sweep")),
        note,
    })
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn one_run<M, T, A>(model: &M, platform: &T, arm: &A, plan: &Plan, index: usize) -> RunRecord
where
    M: RobotModel,
    T: PlatformTrajectory,
    A: ArmTrajectory,
{
    let h = &plan.header;
    let seed = run_seed(h.seed, index);
    let drawn = draw(&h.spec, &plan.study, seed);
    let mut study = plan.study.clone();
    study.guess_factor = drawn.guess_factor;
    study.root_pose0 = drawn.root_pose0.clone();
    study.arm0 = drawn.arm0.clone();
    study.noise = if h.noise_applied && drawn.noise.iter().any(|v| *v > 0.0) {
        Some(Noise {
            q_std: drawn.noise[0],
            z_std: drawn.noise[1],
            seed: drawn.noise_seed,
        })
    } else {
        None
    };
    let alg = algorithm(&h.algorithm).unwrap_or(Algorithm::Adaptive);
    let mut rec = RunRecord {
        kind: "run".into(),
        index,
        seed,
        drawn,
        success: false,
        final_platform_error: None,
        final_arm_error: None,
        platform_error_norm: None,
        arm_error_norm: None,
        error: None,
    };
    match run_algorithm(model, platform, arm, &study, alg) {
        Ok(log) => {
            let end = log.samples.last().map_or(0.0, |s| s.t);
            let tail: Vec<_> = log.samples.iter().filter(|s| s.t >= 0.9 * end).collect();
            if tail.is_empty() {
                rec.error = Some("the run logged no samples".into());
            } else {
                let mut pe = [0.0f64; 3];
                let mut ae = vec![0.0f64; tail[0].arm_error.len()];
                let (mut pn, mut an) = (0.0f64, 0.0f64);
                for s in &tail {
                    for (m, e) in pe.iter_mut().zip(&s.platform_error) {
                        *m = m.max(e.abs());
                    }
                    for (m, e) in ae.iter_mut().zip(&s.arm_error) {
                        *m = m.max(e.abs());
                    }
                    pn = pn.max(norm(&s.platform_error));
                    an = an.max(norm(&s.arm_error));
                }
                rec.success =
                    pn.is_finite() && an.is_finite() && pn < h.tolerance && an < h.tolerance;
                rec.final_platform_error = Some(pe);
                rec.final_arm_error = Some(ae);
                rec.platform_error_norm = Some(pn);
                rec.arm_error_norm = Some(an);
            }
        }
        Err(e) => {
            rec.error = Some(
                e.to_string()
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" "),
            )
        }
    }
    rec
}

/// Runs this plan's slice on `model` on every thread of the pool and hands each run's record
/// to `sink` in index order, as the runs finish: the threads take the next index from one
/// counter, so the records waiting for an earlier run number at most a few per thread, and a
/// sweep's memory does not grow with its run count. The first error from `sink` stops the
/// sweep (the runs in flight finish; no new run starts) and is returned.
pub fn execute<M: RobotModel + Sync>(
    model: &M,
    prep: &Prepared,
    plan: &Plan,
    bar: &indicatif::ProgressBar,
    mut sink: impl FnMut(RunRecord) -> Result<(), String>,
) -> Result<(), String> {
    let shard = Shard {
        k: plan.header.shard,
        n: plan.header.shards,
    };
    let indices: Vec<usize> = (0..plan.header.runs)
        .filter(|&i| shard.contains(i))
        .collect();
    bar.set_length(indices.len() as u64);
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let workers = rayon::current_num_threads().clamp(1, indices.len().max(1));
    let (tx, rx) = mpsc::sync_channel::<(usize, RunRecord)>(4 * workers);
    std::thread::scope(|s| {
        for _ in 0..workers {
            let (tx, next, stop, indices) = (tx.clone(), &next, &stop, &indices);
            s.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= indices.len() || stop.load(Ordering::Relaxed) {
                    break;
                }
                let r = one_run(model, &prep.trajectory, &prep.arm, plan, indices[k]);
                bar.inc(1);
                if tx.send((k, r)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Records that came before an earlier run finished, by their place in `indices`.
        let mut waiting = BTreeMap::new();
        let mut due = 0;
        let mut result = Ok(());
        for (k, r) in rx {
            if result.is_err() {
                continue;
            }
            waiting.insert(k, r);
            while let Some(r) = waiting.remove(&due) {
                due += 1;
                if let Err(e) = sink(r) {
                    stop.store(true, Ordering::Relaxed);
                    result = Err(e);
                    break;
                }
            }
        }
        result
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped sweep scenario planned for `runs` runs of 0.05 s on the compiled rtr_2_0.
    fn short_plan(runs: usize, out: &Path) -> (Prepared, Plan) {
        let path = Path::new("scenarios/sweep_circle.toml");
        let mut prep = crate::scenario::load(path).unwrap();
        let study = prep.study_for(&crate::compiled::Rtr20).unwrap();
        prep.limits = Some(study.limits);
        prep.study = study;
        prep.gain_rule = None;
        prep.projection = None;
        let opts = Options {
            runs: Some(runs),
            t_end: Some(0.05),
            out: Some(out.to_path_buf()),
            ..Options::default()
        };
        let plan = plan(path, &prep, b"robot", &opts).unwrap();
        (prep, plan)
    }

    #[test]
    fn records_reach_the_sink_in_index_order_and_a_sink_error_stops_the_sweep() {
        let out = std::env::temp_dir().join(format!("mm-sweep-stream-{}", std::process::id()));
        let (prep, plan) = short_plan(64, &out);
        let bar = indicatif::ProgressBar::hidden();
        let mut seen = Vec::new();
        let r = execute(&crate::compiled::Rtr20, &prep, &plan, &bar, |r| {
            seen.push(r.index);
            if seen.len() == 3 {
                Err("disk full".into())
            } else {
                Ok(())
            }
        });
        assert_eq!(r, Err("disk full".to_string()));
        assert_eq!(seen, [0, 1, 2]);
        // The runs in flight finish, the channel holds at most 4 a thread; no further run starts.
        let started = bar.position() as usize;
        let bound = 3 + 5 * rayon::current_num_threads();
        assert!(
            started <= bound,
            "{started} runs started after the error (bound {bound})"
        );

        let mut all = Vec::new();
        execute(&crate::compiled::Rtr20, &prep, &plan, &bar, |r| {
            all.push(r.index);
            Ok(())
        })
        .unwrap();
        assert_eq!(all, (0..64).collect::<Vec<_>>());
    }

    #[test]
    fn a_shard_file_takes_its_name_only_when_finished() {
        let out = std::env::temp_dir().join(format!("mm-sweep-part-{}", std::process::id()));
        let (prep, plan) = short_plan(2, &out);
        let mut w = ShardWriter::create(&out, &plan.header).unwrap();
        let bar = indicatif::ProgressBar::hidden();
        execute(&crate::compiled::Rtr20, &prep, &plan, &bar, |r| w.write(&r)).unwrap();
        let name = shard_file_name(&plan.header);
        assert!(!out.join(&name).exists() && out.join(format!("{name}.part")).exists());
        let file = w.finish().unwrap();
        assert!(file.ends_with(&name) && !out.join(format!("{name}.part")).exists());
        let reader = ShardReader::open(&file).unwrap();
        assert_eq!(reader.header(), &plan.header);
        let indices: Vec<usize> = reader.map(|r| r.unwrap().index).collect();
        assert_eq!(indices, [0, 1]);
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn shard_specs() {
        assert_eq!(Shard::parse("2/3"), Ok(Shard { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "1/0", "x/2", "3", "1/2/3", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let s = Shard { k: 2, n: 3 };
        assert!(s.contains(1) && s.contains(4) && !s.contains(0));
    }

    #[test]
    fn seeds_depend_on_index_and_base() {
        assert_ne!(run_seed(1, 0), run_seed(1, 1));
        assert_ne!(run_seed(1, 0), run_seed(2, 0));
        assert_eq!(run_seed(7, 5), run_seed(7, 5));
    }
}
