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
//! Noise needs sampled-data control (the default timing): with `timing = "continuous"` the runs are noise-free
//! and the report says so.
//!
//! Files: `OUT/shard-K-of-N.jsonl` (a header line, then one line per run in index order, written
//! as the runs finish, under the name `shard-K-of-N.jsonl.part` until the last one has), and for
//! a whole sweep or a merge `OUT/report.json` and `OUT/histogram.png`; OUT is
//! `<scenario output>/sweep` unless given. Neither a sweep nor a merge keeps its runs in
//! memory: the report is tallied from the file a line at a time ([`Tally`] keeps the counts,
//! the failed runs' messages and two error norms a run).

use crate::scenario::Prepared;
use mm_runtime::study::CircleStudy;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod report;
mod run;
mod shard;
pub mod spec;

pub use report::{to_text, write_report, Quantiles, Report, Tally};
pub use run::execute;
pub use shard::{merge, shard_file_name, ShardReader, ShardWriter};
use spec::{algorithm, SweepSpec};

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
    pub fn parse(s: &str) -> crate::Result<Shard> {
        let bad = || format!("--shard: expected K/N with 1 <= K <= N, got '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k == 0 || k > n {
            return Err(crate::Error::Invalid(bad()));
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
    /// Whether noise was applied (needs sampled-data control).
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
) -> crate::Result<Plan> {
    let scenario_bytes = std::fs::read(path).map_err(crate::Error::io(path, "cannot read file"))?;
    if prep.gain_rule.is_some() || prep.projection.is_some() || prep.limits.is_none() {
        return Err(format!(
            "{}: the gain rule, the projection box and the limits' default are applied on the model before planning (Prepared::study_for)",
            path.display()
        ).into());
    }
    let mut spec = prep.sweep.clone().unwrap_or_default();
    if let Some(t) = opts.tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("--tolerance: need a positive value, got {t}").into());
        }
        spec.tolerance = t;
    }
    spec.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if !prep.dynamic_given && spec.algorithm != "kinematic" {
        return Err(format!(
            "{}: sweep.algorithm = \"{}\" needs the dynamic controllers' gains, and the scenario has no [dynamic] table (its runs are all kinematic); add one, or set sweep.algorithm = \"kinematic\"",
            path.display(),
            spec.algorithm
        ).into());
    }
    let runs = opts.runs.unwrap_or(spec.runs);
    if runs == 0 {
        let key = if opts.runs.is_some() {
            "--runs".to_string()
        } else {
            format!("{}: sweep.runs", path.display())
        };
        return Err(format!("{key}: need at least one run").into());
    }
    let seed = opts.seed.unwrap_or(spec.seed);
    let shard = opts.shard.unwrap_or(Shard::WHOLE);
    let mut study = prep.study.clone();
    if let Some(t) = opts.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("--t-end: need a positive time, got {t}").into());
        }
        study.sim.t_end = t;
    }
    let noise_applied =
        study.sim.control_rate.is_some() && spec.noise.iter().flatten().any(|v| *v > 0.0);
    let note = if study.sim.control_rate.is_none() && spec.noise.iter().flatten().any(|v| *v > 0.0)
    {
        Some(
            "noise off: the scenario's timing is continuous (measurement noise needs \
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs() {
        assert_eq!(Shard::parse("2/3").ok(), Some(Shard { k: 2, n: 3 }));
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
