//! Running a sweep: each run drawn from its seed, the runs on as many threads as rayon's pool
//! has, the records handed on in index order as they finish.

use super::{algorithm, draw, run_seed, Plan, RunRecord, Shard};
use crate::scenario::Prepared;
use mm_codegen::error::one_line;
use mm_runtime::control::Noise;
use mm_runtime::controller::Algorithm;
use mm_runtime::study::run_algorithm;
use mm_runtime::trajectory::{ArmTrajectory, PlatformTrajectory};
use mm_runtime::RobotModel;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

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
    let mut rec = unrun(plan, index);
    let drawn = &rec.drawn;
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
        Err(e) => rec.error = Some(one_line(e)),
    }
    rec
}

/// The record of run `index` before it runs: its seed and draws, no result.
fn unrun(plan: &Plan, index: usize) -> RunRecord {
    let h = &plan.header;
    let seed = run_seed(h.seed, index);
    RunRecord {
        kind: "run".into(),
        index,
        seed,
        drawn: draw(&h.spec, &plan.study, seed),
        success: false,
        final_platform_error: None,
        final_arm_error: None,
        platform_error_norm: None,
        arm_error_norm: None,
        error: None,
    }
}

/// Runs this plan's slice on `model` on as many threads as rayon's pool has and hands each run's record
/// to `sink` in index order, as the runs finish: the threads take the next index from one
/// counter, and none starts a run more than four places a thread ahead of the record due, so
/// the records held back for a slow run are at most that many, and a sweep's memory does not
/// grow with its run count. The first error from `sink` stops the sweep (the runs in flight
/// finish; no new run starts) and is returned.
pub fn execute<M: RobotModel + Sync>(
    model: &M,
    prep: &Prepared,
    plan: &Plan,
    bar: &indicatif::ProgressBar,
    mut sink: impl FnMut(RunRecord) -> crate::Result<()>,
) -> crate::Result<()> {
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
    // No run starts more than `window` places ahead of the next record due, so that the records
    // waiting for a slow run, and those in the channel, are at most `window` whatever the runs'
    // durations.
    let window = 4 * workers;
    let due_shared = AtomicUsize::new(0);
    let (tx, rx) = mpsc::sync_channel::<(usize, RunRecord)>(window);
    std::thread::scope(|s| {
        for _ in 0..workers {
            let (tx, next, stop, due, indices) = (tx.clone(), &next, &stop, &due_shared, &indices);
            s.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= indices.len() {
                    break;
                }
                // The run holding the record due is in flight (it took its index earlier and
                // never waits), so this wait ends.
                while k >= due.load(Ordering::Acquire) + window && !stop.load(Ordering::Relaxed) {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                // A run that panics is a run that stopped with an error: its record still comes,
                // so the record due always arrives and no thread waits for it forever.
                let i = indices[k];
                let run = || one_run(model, &prep.trajectory, &prep.arm, plan, i);
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run))
                    .unwrap_or_else(|p| panicked_run(plan, i, p.as_ref()));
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
                due_shared.store(due, Ordering::Release);
                if let Err(e) = sink(r) {
                    stop.store(true, Ordering::Relaxed);
                    result = Err(e);
                    break;
                }
            }
        }
        if result.is_ok() && due != indices.len() {
            return Err(crate::Error::Invalid(format!(
                "the sweep ended after {due} of its {} runs",
                indices.len()
            )));
        }
        result
    })
}

/// The record of run `index` when it panicked: an error naming the panic's message.
fn panicked_run(plan: &Plan, index: usize, payload: &(dyn std::any::Any + Send)) -> RunRecord {
    let message = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into());
    RunRecord {
        error: Some(format!("the run panicked: {}", one_line(message))),
        ..unrun(plan, index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{plan, shard_file_name, Options, ShardReader, ShardWriter};
    use std::path::Path;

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
        // Two threads, so that the bound below (11 runs) is far under the 64.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let r = pool.install(|| {
            execute(&crate::compiled::Rtr20, &prep, &plan, &bar, |r| {
                seen.push(r.index);
                if seen.len() == 3 {
                    Err("disk full".into())
                } else {
                    Ok(())
                }
            })
        });
        assert_eq!(r.map_err(|e| e.to_string()), Err("disk full".to_string()));
        assert_eq!(seen, [0, 1, 2]);
        // The runs in flight finish, none more than 4 a thread ahead of the record due (3 when
        // the sink refused); no further run starts.
        let started = bar.position() as usize;
        let bound = 3 + 4 * 2;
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
        // A header whose slicing cannot be is refused by name, not divided by.
        for (k, n) in [(0, 3), (4, 3), (1, 0)] {
            let mut h = plan.header.clone();
            (h.shard, h.shards) = (k, n);
            let file = ShardWriter::create(&out.join("bad"), &h)
                .unwrap()
                .finish()
                .unwrap();
            let e = ShardReader::open(&file).err().expect("refused").to_string();
            assert!(
                e.starts_with(&file.display().to_string()) && e.contains("need 1 <= K <= N"),
                "{e}"
            );
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}
