//! The result tables of the README and of the user guide (`docs/guide/*.md`) come from the
//! runs: each test here reruns what a table reports (the paper's study, which
//! `cargo run --example circle` runs; the noise study; the ablation; the initial-estimate
//! comparison) or reads the file a benchmark recorded, and compares every page's copy of the
//! block between `<!-- results:NAME -->` and `<!-- /results:NAME -->` with it, number by number,
//! within the printed rounding. Each test writes its fresh block to
//! `target/readme-check/<name>.md`, which `scripts/paste_readme_blocks.py` pastes after an
//! intended change.

use crate::support::Rtr20;
use mm_runtime::control::Sample;
use mm_runtime::noise::{noise_table, noise_variants, noisy_study, run_noise_study};
use mm_runtime::report::{results_block, settling_time};
use mm_runtime::sim::RunLog;
use mm_runtime::study::{run_study, CircleStudy};
use mm_runtime::trajectory::{paper_arm, Circle};
use std::path::Path;

/// Numbers of a text, in order (a leading '-' belongs to the number).
fn numbers(text: &str) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    let bytes: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let starts = c.is_ascii_digit()
            || (c == '-' && i + 1 < bytes.len() && bytes[i + 1].is_ascii_digit());
        // Digits inside names (e_x, K_1, e_z(0), a), ...) are not numbers.
        let word = |k: usize| bytes[k].is_ascii_alphanumeric() || bytes[k] == '_';
        let in_word = i > 0 && (word(i - 1) || (i > 1 && bytes[i - 1] == '(' && word(i - 2)));
        if starts && !in_word {
            let mut j = i + 1;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || bytes[j] == '.'
                    || bytes[j] == 'e'
                    || (bytes[j] == '-' && bytes[j - 1] == 'e'))
            {
                j += 1;
            }
            let tok: String = bytes[i..j].iter().collect();
            let tok = tok.trim_end_matches('.').to_string();
            if let Ok(v) = tok.parse::<f64>() {
                out.push((v, tok));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Half a unit in the last printed digit of `tok`.
fn half_ulp(tok: &str) -> f64 {
    let (mant, exp) = match tok.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (tok, 0),
    };
    let decimals = mant.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    0.5 * 10f64.powi(exp - decimals)
}

/// Compares every copy of the results block `name` (in the README or a guide page) with `fresh`,
/// number by number within the printed rounding;
/// the fresh block is written to `target/readme-check/<name>.md` first.
pub(crate) fn check_block(name: &str, fresh: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("target/readme-check");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(format!("{name}.md")), fresh).unwrap();
    let quoted = quoted_blocks(name);
    assert!(
        !quoted.is_empty(),
        "no page quotes the results block {name} (README.md, docs/guide/*.md)"
    );
    for (page, quoted) in quoted {
        let (q, f) = (numbers(&quoted), numbers(fresh.trim()));
        assert_eq!(
            q.len(),
            f.len(),
            "{page}: the block {name} has {} numbers, the run's {}; fresh block in target/readme-check/{name}.md",
            q.len(),
            f.len()
        );
        for ((qv, qt), (fv, ft)) in q.iter().zip(&f) {
            // Errors at the integrator's floor (below 1e-8) depend on the last bits of the
            // platform's trigonometry: a page may quote any value below 1e-8 there.
            let floor = qv.abs() < 1e-8 && fv.abs() < 1e-8;
            let ok = floor || (qv - fv).abs() <= half_ulp(qt) + 1e-12 * qv.abs();
            assert!(
                ok,
                "{page}: the block {name} quotes {qt}, the run gives {ft} ({fv:e}); fresh block in target/readme-check/{name}.md"
            );
        }
    }
}

/// The pages a user reads: the README and the guide.
pub(crate) fn pages() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = vec![root.join("README.md")];
    let mut guide: Vec<_> = std::fs::read_dir(root.join("docs/guide"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    guide.sort();
    paths.extend(guide);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.strip_prefix(root).unwrap().display().to_string(), text)
        })
        .collect()
}

/// Every page's copy of the results block `name`, with the page's path.
fn quoted_blocks(name: &str) -> Vec<(String, String)> {
    let (start, end) = (
        format!("<!-- results:{name} -->"),
        format!("<!-- /results:{name} -->"),
    );
    pages()
        .into_iter()
        .filter_map(|(page, text)| {
            let a = text.find(&start)? + start.len();
            let b = text[a..]
                .find(&end)
                .unwrap_or_else(|| panic!("{page}: the block {name} is not closed"));
            Some((page, text[a..a + b].trim().to_string()))
        })
        .collect()
}

/// The page that says `what`, for the tests of a sentence in the prose.
pub(crate) fn page_saying(what: &str) -> Option<String> {
    pages()
        .into_iter()
        .find(|(_, text)| text.contains(what))
        .map(|(page, _)| page)
}

#[test]
fn readme_noise_table_matches_the_noise_study() {
    let study = noisy_study(60.0, 1000.0);
    let variants = noise_variants(&Rtr20);
    let results =
        run_noise_study(&Rtr20, &Circle::default(), &paper_arm(), &study, &variants).unwrap();
    check_block("noise", &noise_table(&results));
}

#[test]
fn readme_results_match_the_study() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("target/readme-check");
    let (summary, logs) = run_study(
        &Rtr20,
        &Circle::default(),
        &paper_arm(),
        &CircleStudy::paper(),
        &out,
    )
    .unwrap();
    check_block("circle", &results_block(&summary.algorithms));
    check_block("circle-facts", &study_facts(&logs));
}

/// The figures the study page's prose (docs/guide/circle-study.md) quotes, from the study's logs.
fn study_facts(logs: &[RunLog]) -> String {
    let by = |name: &str| logs.iter().find(|l| l.name == name).unwrap();
    let (a, b, c, small) = (
        by("adaptive"),
        by("exact_linearization"),
        by("kinematic"),
        by("adaptive_small_gains"),
    );
    let platform = |s: &Sample| s.platform_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let arm = |s: &Sample| s.arm_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let all = |s: &Sample| platform(s).max(arm(s));
    let peak = |l: &RunLog, i: usize| {
        l.samples
            .iter()
            .map(|s| s.platform_error[i].abs())
            .fold(0.0, f64::max)
    };
    // b) against c): the largest difference of the world-frame errors, relative to c)'s peak.
    let bc = (0..3)
        .map(|i| {
            let d = b
                .samples
                .iter()
                .zip(&c.samples)
                .map(|(x, y)| (x.platform_error[i] - y.platform_error[i]).abs())
                .fold(0.0, f64::max);
            d / peak(c, i)
        })
        .fold(0.0, f64::max);
    let ratios = |l: &RunLog| -> Vec<f64> {
        let (s0, s1) = (&l.samples[0], l.samples.last().unwrap());
        s1.k.iter().zip(&s0.k).map(|(k1, k0)| k1 / k0).collect()
    };
    let (ra, rs) = (ratios(a), ratios(small));
    let span = |r: &[f64]| {
        (
            r.iter().copied().fold(f64::INFINITY, f64::min),
            r.iter().copied().fold(0.0, f64::max),
        )
    };
    let (ra_lo, ra_hi) = span(&ra);
    // Small gains: when every gain is within 1 % of its final value.
    let k_end = small.samples.last().unwrap().k.clone();
    let k_settled = settling_time(small, 0.01, |s| {
        s.k.iter()
            .zip(&k_end)
            .map(|(k, e)| (k - e).abs() / e)
            .fold(0.0, f64::max)
    });
    let rows = [
        (
            "b) and c): largest difference of the platform errors, relative to c)'s peak",
            format!("{bc:.1e}"),
        ),
        (
            "b): the platform errors below 1e-3 from t [s]",
            format!("{:.1}", settling_time(b, 1e-3, platform)),
        ),
        (
            "a) and b): peak \\|e_y\\| [m]",
            format!("{:.2}, {:.2}", peak(a, 1), peak(b, 1)),
        ),
        (
            "a): the platform errors below 1e-2 from t [s]",
            format!("{:.1}", settling_time(a, 1e-2, platform)),
        ),
        (
            "a): the platform errors below 1e-3 from t [s]",
            format!("{:.1}", settling_time(a, 1e-3, platform)),
        ),
        (
            "a): the arm errors below 1e-2 from t [s]",
            format!("{:.1}", settling_time(a, 1e-2, arm)),
        ),
        (
            "a): the arm errors below 1e-3 from t [s]",
            format!("{:.1}", settling_time(a, 1e-3, arm)),
        ),
        (
            "a): K_i(T) / K_i(0), smallest and largest",
            format!("{ra_lo:.4}, {ra_hi:.4}"),
        ),
        (
            "from small gains: K_i(T) / K_i(0), each",
            rs.iter()
                .map(|r| format!("{r:.2}"))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        (
            "from small gains: every K_i within 1 % of its final value from t [s]",
            format!("{k_settled:.0}"),
        ),
        (
            "from small gains: every error below 1e-3 from t [s]",
            format!("{:.0}", settling_time(small, 1e-3, all)),
        ),
    ];
    let mut out = String::from("| figure | value |\n| --- | ---: |\n");
    for (what, v) in rows {
        out.push_str(&format!("| {what} | {v} |\n"));
    }
    out
}

#[test]
fn the_number_reader_reads_tables() {
    let n = numbers("| a) x | 200 | 6.4e-4 | -1.0e-10 | K_1 e_z(0) = (-0.60, 0.35) |");
    let v: Vec<f64> = n.iter().map(|p| p.0).collect();
    assert_eq!(v, vec![200.0, 6.4e-4, -1.0e-10, -0.60, 0.35]);
    assert_eq!(half_ulp("6.4e-4"), 0.5e-5);
    assert_eq!(half_ulp("0.513"), 0.0005);
    assert_eq!(half_ulp("200"), 0.5);
}

/// The speed page's table (docs/guide/speed.md) is docs/scaling.csv's (benchmark results cannot run in the test
/// suite; the CSV is what benches/peer/RESULTS.md and docs/scaling.md report).
#[test]
fn readme_speed_table_matches_docs_scaling_csv() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let csv = std::fs::read_to_string(root.join("docs/scaling.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let mut fresh = String::from(
        "| robot | N | `control_terms` | `step_terms` | Pinocchio step | step / `control_terms` |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for l in lines {
        let r: Vec<&str> = l.split(',').collect();
        let (c, p): (f64, f64) = (
            r[col("control_ns")].parse().unwrap(),
            r[col("pinocchio_correct_ns")].parse().unwrap(),
        );
        fresh.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.1}x |\n",
            r[0],
            r[1],
            r[col("control_ns")],
            r[col("step_ns")],
            r[col("pinocchio_correct_ns")],
            p / c
        ));
    }
    check_block("speed", &fresh);
}

/// The control-loop page's controller-update table is docs/controller_update.csv's (written by `MM_BENCH_RECORD=1
/// cargo bench -p mm-bench --bench controller_update`), and the recorded medians meet the
/// targets: rtr_2_0 at most 2 µs, TIAGo at most 10 µs, nothing over the 1 ms budget.
/// The largest ratio of the normalized step's median update time to the explicit one's.
const NORMALIZED_OVER_EXPLICIT: f64 = 1.5;

#[test]
fn readme_controller_update_table_matches_docs_csv() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let csv = std::fs::read_to_string(root.join("docs/controller_update.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let mut fresh = String::from(
        "| robot | step | N | updates | median | 99.9 % | max | over 1 ms | median / 1 ms |\n| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let median = |robot: &str, step: &str| -> f64 {
        let r = rows
            .iter()
            .find(|r| r[col("robot")] == robot && r[col("step")] == step)
            .unwrap_or_else(|| panic!("no row {robot} {step}"));
        r[col("median_ns")].parse().unwrap()
    };
    for r in &rows {
        let get = |c: &str| -> f64 { r[col(c)].parse().unwrap() };
        let (med, over) = (get("median_ns"), get("over_1ms"));
        let (robot, step) = (r[col("robot")], r[col("step")]);
        // The update as it was (the explicit step) against its targets; the normalized step
        // (which forms Y_k) against the explicit one measured in the same run: within 1.5
        // times on both robots.
        if step == "explicit" {
            let target = if robot == "rtr_2_0" { 2000.0 } else { 10000.0 };
            assert!(med <= target, "{robot}: median {med} ns above {target}");
        } else {
            let ratio = med / median(robot, "explicit");
            assert!(
                ratio <= NORMALIZED_OVER_EXPLICIT,
                "{robot}: normalized {ratio} times the explicit"
            );
        }
        assert_eq!(over, 0.0, "{robot}: updates over 1 ms");
        fresh.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1e} |\n",
            robot,
            step,
            r[col("N")],
            r[col("updates")],
            r[col("median_ns")],
            r[col("p999_ns")],
            r[col("max_ns")],
            r[col("over_1ms")],
            med / 1e6
        ));
    }
    check_block("controller-update", &fresh);
}

/// The control-loop page's two-process loop numbers are docs/control_loop.json's (the `timing.json` of
/// `cargo run --release --example control_loop`, copied with its figure).
#[test]
fn readme_control_loop_block_matches_docs_json() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/control_loop.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    let f = |a: &str, b: &str| j[a][b].as_f64().unwrap();
    let fresh = format!(
        "| cycles | update median [µs] | update 99.9 % [µs] | update max [µs] | period median [µs] | period 99.9 % [µs] | period max [µs] | updates over 1 ms | late commands |\n| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n| {} | {:.2} | {:.2} | {:.1} | {:.1} | {:.0} | {:.0} | {} | {} |\n",
        j["updates"],
        f("update_us", "median"),
        f("update_us", "p99_9"),
        f("update_us", "max"),
        f("period_us", "median"),
        f("period_us", "p99_9"),
        f("period_us", "max"),
        j["updates_over_1ms"],
        j["late_commands"]
    );
    check_block("control-loop", &fresh);
}

/// The identification page's initial-estimate table is what `cargo run --example initial_estimate` prints
/// (the adaptive law from the description's values, 0.6 a and identified values on a loaded
/// rtr_2_0), and the identified estimate is the best start.
#[test]
fn readme_initial_estimate_table_matches_the_comparison() {
    let runs = mm_tool::initial_estimate::compare(&Rtr20).unwrap();
    let (desc, guess, id) = (&runs[0], &runs[1], &runs[2]);
    assert!(id.relative_error < 0.1 * desc.relative_error, "{runs:?}");
    assert!(id.settle.unwrap() < guess.settle.unwrap(), "{runs:?}");
    assert!(id.peak_wheels < guess.peak_wheels, "{runs:?}");
    check_block("initial-estimate", &mm_tool::initial_estimate::table(&runs));
}

/// The study page's ablation block: the paper's study from small gains (K(0) = 0.5 Q*_ii on every
/// entry) sampled at 1 kHz for 400 s, K fixed and K adapting (`cargo run -p mm-runtime
/// --example ablation`); the universal gains lower the integral of |e_z|^2 and the final error.
#[test]
fn readme_ablation_block_matches_the_runs() {
    use mm_runtime::ablation::{ablation_table, run_ablation, small_gain_study};
    let study = small_gain_study(&Rtr20, 400.0).unwrap();
    let a = run_ablation(&Rtr20, &Circle::default(), &paper_arm(), &study).unwrap();
    assert!(a.adapting.e_z_integral < a.fixed.e_z_integral);
    check_block("ablation", &ablation_table(&a));
}

/// Every relative link of the README and the guide (`[text](path)`, `![alt](path)`) names a file
/// that exists, anchors aside; every guide page is listed in the guide's index; and the README
/// stays a front door (at most 250 lines), the rest living in the guide.
#[test]
fn the_readme_and_the_guide_link_to_pages_that_exist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for (page, text) in pages() {
        let dir = root.join(&page).parent().unwrap().to_path_buf();
        for target in markdown_links(&text) {
            if target.contains("://") || target.starts_with('#') {
                continue;
            }
            let path = target.split('#').next().unwrap();
            assert!(
                dir.join(path).exists(),
                "{page}: the link ({target}) names no file"
            );
            checked += 1;
        }
    }
    assert!(
        checked > 50,
        "only {checked} links found: is the reader broken?"
    );
    let index = std::fs::read_to_string(root.join("docs/guide/index.md")).unwrap();
    for (page, _) in pages() {
        if let Some(name) = page.strip_prefix("docs/guide/") {
            assert!(
                name == "index.md" || index.contains(&format!("]({name})")),
                "docs/guide/index.md does not list {name}"
            );
        }
    }
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 250,
        "README.md has {lines} lines; move detail into docs/guide/"
    );
}

/// The targets of the Markdown links `](target)` in `text`.
fn markdown_links(text: &str) -> Vec<String> {
    text.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &text[i + 2..];
            let end = rest.find(')')?;
            Some(rest[..end].trim().to_string())
        })
        .collect()
}
