//! The adaptive law sampled the way a robot runs it: the explicit step's stability boundary on
//! one coordinate (h y^2 / Gamma = K), the normalized step stable on both sides of it and
//! wherever the non-adaptive loop is, and the sampled V's increments on rtr_2_0 and TIAGo
//! within the bound docs/controller.md derives.

use crate::support::{Rtr20, Tiago};
use mm_runtime::controller::Algorithm;
use mm_runtime::controller::{
    Adaptive, AdaptiveConfig, KinematicLayer, Limits, RobustOptions, SampledStep,
};
use mm_runtime::integrate::Integrator;
use mm_runtime::kinematic::LltGains;
use mm_runtime::sim::RunLog;
use mm_runtime::sim::{simulate, Plant, SimOptions};
use mm_runtime::study::{run_algorithm, CircleStudy};
use mm_runtime::trajectory::{Circle, ConstantArm};
use mm_runtime::{Dims, Layout, ParamSet, PlatformGeometry, PlatformKind, RobotModel};

/// One coordinate with a known inertia m and one unknown load parameter a whose regressor is
/// the constant y: `m zdot = u - y a`. The regressor is frozen by construction, so the sampled
/// loop is the linear map of docs/controller.md exactly: `Y_k a_hat = y a_hat` (the known
/// inertia's feed-forward m zd_dot is left out of the law; the reference moves only by
/// Lambda's small in-period motion, and `control_terms` and `y_k` agree, as the trait requires).
struct OneCoordinate {
    m: f64,
    y: f64,
    a: [f64; 1],
}

const ONE: [f64; 1] = [1.0];

impl RobotModel for OneCoordinate {
    fn name(&self) -> &str {
        "one_coordinate"
    }
    fn dims(&self) -> Dims {
        Dims {
            n: 1,
            nz: 1,
            nu: 1,
            p: 1,
            p_base: 1,
            layout: Layout::of(PlatformKind::Fixed, 1),
        }
    }
    fn q_names(&self) -> &[&str] {
        &["joint"]
    }
    fn z_names(&self) -> &[&str] {
        &["joint"]
    }
    fn q_units(&self) -> &[&str] {
        &["rad"]
    }
    fn param_names(&self, _: ParamSet) -> &[&str] {
        &["load"]
    }
    fn param_values(&self, _: ParamSet) -> &[f64] {
        &self.a
    }
    fn base_map(&self) -> &[f64] {
        &ONE
    }
    fn platform(&self) -> PlatformGeometry {
        PlatformGeometry {
            kind: PlatformKind::Fixed,
            radius: 0.0,
            track: 0.0,
            velocity_map: [[0.0; 3]; 3],
            tracked_point: [0.0; 3],
        }
    }
    fn gbar(&self, _: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
    }
    fn q_star(&self, _: &[f64], _: &[f64], out: &mut [f64]) {
        out[0] = self.m;
    }
    fn c_star(&self, _: &[f64], _: &[f64], _: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
    }
    fn d_star(&self, _: &[f64], a: &[f64], out: &mut [f64]) {
        out[0] = self.y * a[0];
    }
    fn f_star(&self, _: &[f64], _: &[f64], _: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
    }
    fn b_star(&self, _: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
    }
    fn c_k(&self, _: &[f64], _: &[f64], _: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
    }
    /// The column of the unknown parameter (the known inertia is not a parameter here).
    fn y_k(
        &self,
        _: ParamSet,
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &[f64],
        out: &mut [f64],
    ) {
        out[0] = self.y;
    }
    fn control_terms(
        &self,
        _: ParamSet,
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &[f64],
        e_z: &[f64],
        a: &[f64],
        y_a: &mut [f64],
        y_t_e: &mut [f64],
        b_star: &mut [f64],
    ) {
        y_a[0] = self.y * a[0];
        y_t_e[0] = self.y * e_z[0];
        b_star[0] = 1.0;
    }
    fn plant_terms(&self, _: &[f64], _: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]) {
        zdot[0] = (u[0] - self.y * a[0]) / self.m;
    }
}

/// How a sampled run of the one-coordinate loop ended.
#[derive(Debug)]
enum Outcome {
    /// The largest |e_z| and |a_hat - a| over the last 10 % of the run, relative to their
    /// largest values over the first 10 %.
    Ratio(f64),
    /// The simulator stopped the run as diverged (state above its limit).
    Diverged(String),
}

/// Runs the adaptive law on the one-coordinate plant at `rate` Hz for `t_end` s: K held at
/// `k` (the gain bound), Gamma = `gamma`, from a_hat(0) = 1.5 a.
fn one_coordinate(step: SampledStep, m: f64, k: f64, gamma: f64, rate: f64, t_end: f64) -> Outcome {
    let model = OneCoordinate {
        m,
        y: 1.0,
        a: [1.0],
    };
    let layer = KinematicLayer::new(LltGains::default(), &model.platform()).unwrap();
    let arm = ConstantArm([0.0]);
    let standing = Circle::default();
    let cfg = AdaptiveConfig {
        layer,
        lambda: &[1e-2],
        k0: &[k],
        gamma: &[gamma],
        a_hat0: &[1.5],
        params: ParamSet::Base,
        robust: RobustOptions {
            gain_bound: Some(&[k]),
            ..Default::default()
        },
        limits: Limits::none(),
        adapt: true,
        step,
        natural: None,
    };
    let ws = vec![
        0.0;
        Adaptive::<OneCoordinate, Circle, ConstantArm<[f64; 1]>, Vec<f64>>::workspace_len(
            model.dims(),
            ParamSet::Base
        )
    ];
    let mut ctl = Adaptive::new(&model, &standing, &arm, cfg, ws).unwrap();
    let plant = Plant::nominal(&model, ParamSet::Base);
    let opts = SimOptions {
        t_end,
        integrator: Integrator::Rk4 { dt: 1.0 / rate },
        control_rate: Some(rate),
        log_interval: 1.0 / rate,
    };
    match simulate(&mut ctl, &plant, &[0.0], &[0.0], &opts) {
        Err(e) => Outcome::Diverged(e.to_string()),
        Ok(log) => {
            let n = log.samples.len();
            let size =
                |s: &mm_runtime::control::Sample| s.e_z[0].abs().max((s.a_hat[0] - 1.0).abs());
            let first = log.samples[..n / 10].iter().map(size).fold(0.0, f64::max);
            let last = log.samples[n - n / 10..]
                .iter()
                .map(size)
                .fold(0.0, f64::max);
            Outcome::Ratio(last / first)
        }
    }
}

fn diverged(o: &Outcome) -> bool {
    match o {
        Outcome::Diverged(e) => e.contains("diverged") || e.contains("state["),
        Outcome::Ratio(r) => *r > 1e2,
    }
}

fn converged(o: &Outcome) -> bool {
    matches!(o, Outcome::Ratio(r) if *r < 1e-2)
}

/// The explicit step diverges at 0.9 times the critical Gamma = h y^2 / K and converges at 1.1
/// times; the normalized step converges at both (here at 1 kHz, m = 1, K = 20, y = 1:
/// h K / m = 0.02, Gamma_c = 5e-5). Where it normalizes (h c > b, c = y^2 / (K Gamma), b the
/// step budget 0.9) its effective `h y^2 / (K Gamma n)` is b, so the loop contracts at the rate
/// its linear map predicts whatever Gamma: |lambda|^2 = det = 1 - (1 - b) h K / m
/// (docs/controller.md); checked at Gamma = Gamma_c / 1000 over 2 s.
#[test]
fn the_explicit_step_has_the_boundary_h_y2_over_gamma_equal_k_and_the_normalized_none() {
    let (m, k, rate, t_end) = (1.0, 20.0, 1000.0, 20.0);
    let h = 1.0 / rate;
    let critical = h * 1.0 / k;
    let run = |step, factor: f64, t_end| one_coordinate(step, m, k, factor * critical, rate, t_end);
    let below = run(SampledStep::Explicit, 0.9, t_end);
    let above = run(SampledStep::Explicit, 1.1, t_end);
    assert!(diverged(&below), "explicit at 0.9 Gamma_c: {below:?}");
    assert!(converged(&above), "explicit at 1.1 Gamma_c: {above:?}");
    for factor in [0.9, 1.1, 1e-3] {
        let o = run(SampledStep::Normalized, factor, t_end);
        assert!(converged(&o), "normalized at {factor} Gamma_c: {o:?}");
    }
    // The envelope decays by sqrt(det) per sample; the largest values of the first and last
    // 10 % of the run are about 0.9 t_end apart.
    let t_short = 2.0;
    let det: f64 = 1.0 - (1.0 - mm_runtime::controller::STEP_BUDGET) * h * k / m;
    let predicted = det.sqrt().powf(0.9 * t_short / h);
    match run(SampledStep::Normalized, 1e-3, t_short) {
        Outcome::Ratio(r) => assert!(
            (r / predicted).ln().abs() < 0.25,
            "normalized at 1e-3 Gamma_c: the error envelope shrank by {r}, the linear map predicts {predicted}"
        ),
        o => panic!("normalized at 1e-3 Gamma_c: {o:?}"),
    }
}

/// Stable wherever the non-adaptive loop is: with h K / m = 1.5 (Slotine-Li with the true
/// parameters contracts e_z by |1 - 1.5| per sample) and Gamma a thousandth of the explicit
/// step's critical value, the normalized step converges and the explicit one does not.
#[test]
fn the_normalized_step_is_stable_wherever_the_non_adaptive_loop_is() {
    let (m, k, rate) = (1.0, 1500.0, 1000.0);
    let critical = (1.0 / rate) / k;
    let normalized = one_coordinate(SampledStep::Normalized, m, k, 1e-3 * critical, rate, 20.0);
    assert!(converged(&normalized), "{normalized:?}");
    let explicit = one_coordinate(SampledStep::Explicit, m, k, 1e-3 * critical, rate, 20.0);
    assert!(diverged(&explicit), "{explicit:?}");
}

/// TIAGo's circle scenario (`scenarios/tiago_circle.toml`, the gain rule) at `rate` Hz, RK4
/// in steps of the sample period; with `gamma_one`, Gamma = 1 for every base parameter (the
/// rule's K(0) and bound on K kept).
fn tiago_study(rate: f64, gamma_one: bool) -> (mm_tool::scenario::Prepared, CircleStudy) {
    let root = crate::support::root();
    let mut prep = mm_tool::scenario::load(&root.join("scenarios/tiago_circle.toml")).unwrap();
    prep.study.sim.control_rate = Some(rate);
    prep.study.sim.integrator = Integrator::Rk4 { dt: 1.0 / rate };
    if gamma_one {
        let rule = prep
            .gain_rule
            .as_mut()
            .expect("the scenario uses the gain rule");
        rule.gamma = false;
        prep.study.gamma = 1.0;
    }
    let study = prep.study_for(&Tiago).unwrap();
    (prep, study)
}

/// The largest |platform error| (x, y, theta) and |arm error| over the last 10 % of a run.
fn final_errors(log: &RunLog) -> (f64, f64) {
    let e = mm_runtime::report::summarize(log, f64::INFINITY).max_abs_error_last_10pct;
    (
        e.x.max(e.y).max(e.theta),
        e.arm.iter().copied().fold(0.0, f64::max),
    )
}

fn run_tiago(
    prep: &mm_tool::scenario::Prepared,
    study: &CircleStudy,
    algorithm: Algorithm,
) -> Result<RunLog, String> {
    run_algorithm(&Tiago, &prep.trajectory, &prep.arm, study, algorithm).map_err(|e| e.to_string())
}

/// The explicit step's divergence time (the simulator's `t = ... s: diverged` message).
fn divergence_time(err: &str) -> f64 {
    assert!(err.contains("diverged"), "{err}");
    err.split("t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or(f64::NAN)
}

/// One row of the sampled block (docs/guide/control-loop.md).
fn row(what: &str, rate: f64, step: &str, outcome: &Result<RunLog, String>) -> String {
    match outcome {
        Ok(log) => {
            let (p, a) = final_errors(log);
            format!("| {what} | {rate} | {step} | {p:.1e} | {a:.1e} |")
        }
        Err(e) => format!(
            "| {what} | {rate} | {step} | diverged at t = {:.3} s | |",
            divergence_time(e)
        ),
    }
}

/// TIAGo's circle, sampled as a robot runs it, 60 s per run, the block `sampled` of docs/guide/control-loop.md
/// (largest error over the last 10 % of each run):
/// - the scenario as written (the rule's gains and the box of +- 100 % around the description's
///   base parameters) at 1 kHz and at 250 Hz: the normalized step converges, every error below
///   1e-4 m or rad; at 250 Hz without the box it diverges (the estimates of the last wrist
///   body drift until the law's own velocity feedback through Q*(a_hat) destabilizes that
///   joint: docs/controller.md, "When the estimate itself makes the loop unstable");
/// - Gamma = 1 for every base parameter (the rule's K(0) and bound on K kept): without the box
///   the explicit step diverges within 10 ms at 1 kHz and within 50 ms at 250 Hz; the
///   normalized one converges, at 1 kHz without the box (the platform below 3e-3, every arm
///   joint below 1e-3), at 250 Hz with it (both below 1e-2): the base's mass parameters adapt
///   at Gamma = 1's slow pace. Theorem 1's law under continuous timing with the same gains
///   ends with a platform error from which the normalized step's differs by at most 15 % of
///   it, at both rates: the floor is the law's with Gamma = 1, not the sampled step's.
#[test]
fn tiago_sampled_at_1_khz_and_250_hz_the_readme_block() {
    let mut rows = Vec::new();
    for rate in [1000.0, 250.0] {
        let (prep, study) = tiago_study(rate, false);
        let run = run_tiago(&prep, &study, Algorithm::Adaptive);
        let (p, a) = final_errors(run.as_ref().unwrap());
        assert!(p < 1e-4 && a < 1e-4, "{rate} Hz: platform {p:e}, arm {a:e}");
        rows.push(row("the scenario's (rule, box)", rate, "normalized", &run));
    }
    let (prep, mut open) = tiago_study(250.0, false);
    open.robust.projection = None;
    let run = run_tiago(&prep, &open, Algorithm::Adaptive);
    assert!(run.is_err(), "250 Hz, the rule without the box converged");
    rows.push(row("the rule, no box", 250.0, "normalized", &run));
    let limits = [(1000.0, 3e-3, 1e-3, 0.01), (250.0, 1e-2, 1e-2, 0.05)];
    for (rate, max_p, max_a, t_div) in limits {
        let (prep, boxed) = tiago_study(rate, true);
        let mut open = boxed.clone();
        open.robust.projection = None;
        let mut short = open.clone();
        short.sim.t_end = 1.0;
        let explicit = run_tiago(&prep, &short, Algorithm::AdaptiveExplicit);
        let t = divergence_time(explicit.as_ref().unwrap_err());
        assert!(
            t < t_div,
            "{rate} Hz: the explicit step diverged only at t = {t} s"
        );
        rows.push(row("Gamma = 1, no box", rate, "explicit", &explicit));
        // At 1 kHz without the box; at 250 Hz with it (without, the estimates' drift of the
        // scenario's rule above can set in at Gamma = 1 too).
        let (what, study) = if rate == 1000.0 {
            ("Gamma = 1, no box", &open)
        } else {
            ("Gamma = 1, the box", &boxed)
        };
        let normalized = run_tiago(&prep, study, Algorithm::Adaptive);
        let (p, a) = final_errors(normalized.as_ref().unwrap());
        assert!(
            p < max_p && a < max_a,
            "{rate} Hz: platform {p:e}, arm {a:e}"
        );
        rows.push(row(what, rate, "normalized", &normalized));
        // Theorem 1's law itself with the same gains, under continuous timing (Dormand-Prince,
        // no step rule in the loop): the error is the normalized step's within 15 %, so that
        // floor is the law's with Gamma = 1, not the step's.
        let mut cont = study.clone();
        cont.sim.control_rate = None;
        cont.sim.integrator = Integrator::DormandPrince {
            rtol: 1e-7,
            atol: 1e-9,
            max_step: 1.0 / rate,
        };
        let continuous = run_tiago(&prep, &cont, Algorithm::Adaptive);
        let (pc, ac) = final_errors(continuous.as_ref().unwrap());
        assert!(
            (pc - p).abs() <= 0.15 * pc,
            "{rate} Hz's gains: continuous {pc:e}, sampled {p:e}"
        );
        rows.push(format!(
            "| {what}, continuous timing | (the gains of {rate}) | none | {pc:.1e} | {ac:.1e} |"
        ));
    }
    // The natural law on the standard parameters with one scalar gain gamma = 1 (the rule's
    // K(0) and bound on K kept): within 1e-3 m or rad and 1e-2 rad, at both rates, without a box.
    for rate in [1000.0, 250.0] {
        let (prep, mut study) = tiago_study(rate, true);
        study.params = ParamSet::Standard;
        study.gamma_entries = None;
        study.natural_gamma = 1.0;
        study.robust.projection = None;
        let natural = run_tiago(&prep, &study, Algorithm::AdaptiveNatural);
        let (p, a) = final_errors(natural.as_ref().unwrap());
        assert!(
            p < 1e-3 && a < 1e-2,
            "natural law, {rate} Hz: platform {p:e}, arm {a:e}"
        );
        rows.push(row(
            "natural law, gamma = 1, no box",
            rate,
            "geodesic",
            &natural,
        ));
    }
    let block = format!(
        "| gains | rate [Hz] | step | max platform error | max arm error |\n| --- | ---: | --- | ---: | ---: |\n{}\n",
        rows.join("\n")
    );
    crate::readme_results::check_block("sampled", &block);
}

/// The sampled V's increments, measured the way docs/controller.md derives them: over one
/// period h with the torque held and the normalized step (n_j its divisors, g = Y_k' e_k,
/// a~ = a_hat - a),
/// `V_{k+1} - V_k = -h e'K e + h sum_j a~_j g_j (1 - 1/n_j) + 1/2 h^2 sum_j g_j^2 / (Gamma_j n_j^2)
/// + R_k`, where `R_k = int (r(t) - r(t_k)) dt`, `r(t) = e(t)' (tau_k - Y(t) a)`, is the plant's
/// motion within the period, `|R_k| <= 1/2 h^2 max |dr/dt|`. The test bounds the cross term by
/// its absolute value, takes the other terms as they are and dr/dt from r at both ends of the
/// period (with 50 % for that estimate), and checks every period. Returns the largest increment
/// over h^2, and c: the largest of the bound's terms beyond `-h e'K e`, over h^2.
fn v_increments<
    M: RobotModel,
    T: mm_runtime::trajectory::PlatformTrajectory,
    A: mm_runtime::trajectory::ArmTrajectory,
>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    t_end: f64,
) -> (f64, f64, usize) {
    use mm_runtime::controller::Measurement;
    use mm_runtime::sim::PlantStepper;
    use mm_runtime::study::{run_setup, RunSpec};
    let d = model.dims();
    let p = d.params(study.params);
    let h = 1.0 / study.sim.control_rate.unwrap();
    let setup = run_setup(model, study, &RunSpec::of(Algorithm::Adaptive)).unwrap();
    let mut ctl = setup
        .controller(study, platform, arm, Algorithm::Adaptive, Limits::none())
        .unwrap();
    let (plant, q0, z0) = (&setup.plant, &setup.q0, &setup.z0);
    let mut stepper = PlantStepper::new(plant, q0, z0).unwrap();
    let a = &plant.a_true_set;
    let (mut y_a, mut y_t_e, mut b) = (vec![0.0; d.nz], vec![0.0; p], vec![0.0; d.nz * d.nu]);
    let mut q_star = vec![0.0; d.nz * d.nz];
    // V, e'Ke, A_k, r_k, tau_k of the previous sample.
    let mut prev: Option<(f64, f64, f64, f64, Vec<f64>)> = None;
    let (mut worst, mut c) = (f64::NEG_INFINITY, 0.0f64);
    let mut normalized = 0;
    let steps = (t_end / h).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * h;
        let (q, z) = (stepper.q().to_vec(), stepper.z().to_vec());
        let u = ctl
            .update(t, &Measurement { q: &q, z: &z })
            .unwrap()
            .values()
            .to_vec();
        let r = ctl.report();
        let e = r.e_z.to_vec();
        // Y_k a (the true parameters), B*.
        model.control_terms(
            study.params,
            &q,
            &z,
            r.z_d,
            r.z_d_dot,
            &e,
            a,
            &mut y_a,
            &mut y_t_e,
            &mut b,
        );
        let tau: Vec<f64> = (0..d.nz)
            .map(|i| (0..d.nu).map(|j| b[i * d.nu + j] * u[j]).sum())
            .collect();
        model.q_star(&q, &plant.a_true, &mut q_star);
        let quad: f64 = (0..d.nz)
            .map(|i| e[i] * (0..d.nz).map(|j| q_star[i * d.nz + j] * e[j]).sum::<f64>())
            .sum();
        let v = 0.5 * quad
            + 0.5
                * (0..p)
                    .map(|j| r.gamma[j] * (r.a_hat[j] - a[j]).powi(2))
                    .sum::<f64>();
        let kappa: f64 = (0..d.nz).map(|i| r.k[i] * e[i] * e[i]).sum();
        // (Y'e)_j = -Gamma_j d a_hat_j/dt (no robust options on the rate); the step's divisors.
        let mu = mm_runtime::controller::step_threshold(r.norm, h);
        normalized += usize::from(mu.is_finite());
        let a_k: f64 = (0..p)
            .map(|j| {
                let n = if r.norm[j] > mu { r.norm[j] / mu } else { 1.0 };
                let g = -r.gamma[j] * r.a_hat_dot[j];
                h * ((r.a_hat[j] - a[j]) * g).abs() * (1.0 - 1.0 / n)
                    + 0.5 * h * h * g * g / (r.gamma[j] * n * n)
            })
            .sum();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let r_k = dot(&e, &tau) - dot(&e, &y_a);
        if let Some((v0, kappa0, a0, r0, tau0)) = &prev {
            // r at the end of the period, with the held torque.
            let r_end = dot(&e, tau0) - dot(&e, &y_a);
            let plant_term = 0.5 * h * (r_end - r0).abs();
            let bound = -h * kappa0 + a0 + 1.5 * plant_term;
            c = c.max((a0 + plant_term) / (h * h));
            let dv = v - v0;
            worst = worst.max(dv / (h * h));
            assert!(
                dv <= bound + 1e-12 * v0.abs(),
                "t = {t}: V rose by {dv:e}, the bound is {bound:e}"
            );
        }
        prev = Some((v, kappa, a_k, r_k, tau));
        if k < steps {
            stepper.step(&u, h, h / 4.0).unwrap();
        }
    }
    assert!(
        worst <= c,
        "the largest increment is {worst:e} h^2, c = {c:e}"
    );
    (worst, c, normalized)
}

/// On rtr_2_0 (the paper's study sampled at 1 kHz), on TIAGo (its scenario at 1 kHz) and on
/// TIAGo with Gamma = 1 (where the step normalizes: checked that it did at some samples), every
/// increment of the sampled V stays within the discrete bound, hence below `c h^2`.
#[test]
fn the_sampled_v_rises_at_most_by_c_h_squared_per_period() {
    let mut study = CircleStudy::paper();
    study.sim.control_rate = Some(1000.0);
    let arm = mm_runtime::trajectory::paper_arm();
    let (worst, c, n) = v_increments(&Rtr20, &Circle::default(), &arm, &study, 5.0);
    eprintln!("rtr_2_0 at 1 kHz: largest V increment {worst:.3e} h^2, c = {c:.3e}, {n} samples normalized");
    let (prep, study) = tiago_study(1000.0, false);
    let (worst, c, n) = v_increments(&Tiago, &prep.trajectory, &prep.arm, &study, 5.0);
    eprintln!(
        "TIAGo at 1 kHz: largest V increment {worst:.3e} h^2, c = {c:.3e}, {n} samples normalized"
    );
    let (prep, mut study) = tiago_study(1000.0, true);
    study.robust.projection = None;
    let (worst, c, n) = v_increments(&Tiago, &prep.trajectory, &prep.arm, &study, 5.0);
    eprintln!("TIAGo at 1 kHz, Gamma = 1: largest V increment {worst:.3e} h^2, c = {c:.3e}, {n} samples normalized");
    assert!(n > 100, "the step normalized at {n} samples only");
}

/// The text of `scenarios/tiago_circle.toml`, and a loader of edited copies of it (named
/// `s.toml`, their paths resolved as the file's).
fn tiago_circle_text() -> (
    String,
    impl Fn(&str) -> mm_tool::Result<mm_tool::scenario::Prepared>,
) {
    let path = crate::support::root().join("scenarios/tiago_circle.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let dir = path.parent().unwrap().to_path_buf();
    let load = move |t: &str| mm_tool::scenario::from_toml(t, "s.toml", &dir, "s");
    (text, load)
}

/// The gain rule's keys are checked by name: an unknown rule, a rule setting without the rule,
/// a bound or a box that is not positive, and missing gains without the rule.
#[test]
fn the_gain_rule_keys_are_checked_by_name() {
    let (text, load) = tiago_circle_text();
    let load = |t: &str| load(t).map(|_| ());
    assert!(load(&text).is_ok());
    let cases = [
        (
            "gains = \"model\"",
            "gains = \"magic\"",
            "dynamic.gains: unknown gains 'magic' (given, model)",
        ),
        (
            "gains = \"model\"",
            "gains = \"given\"\nk0_arm = 1.0\ngamma = 1.0\nbandwidth = 10.0",
            "dynamic.bandwidth = 10: only the gain rule takes it",
        ),
        (
            "gains = \"model\"",
            "gains = \"model\"\nbandwidth = -1.0",
            "dynamic.bandwidth = -1: must be a finite number > 0",
        ),
        (
            "gains = \"model\"",
            "gains = \"model\"\nk_max = [0.0]",
            "dynamic.k_max",
        ),
        (
            "projection = 1.0",
            "projection = 0.0",
            "dynamic.projection = 0: must be a finite number > 0",
        ),
        ("gains = \"model\"", "", "dynamic.k0_arm: missing"),
        (
            "k0_wheels = 20.0\nk0_arm = 20.0",
            "k0_wheels = 20.0",
            "runs[1] ('exact_linearization'): with gains = \"model\" a run gives both",
        ),
    ];
    for (from, to, message) in cases {
        // At the start of a line: the file's comments quote the keys too.
        let bad = text.replacen(&format!("\n{from}"), &format!("\n{to}"), 1);
        let err = load(&bad)
            .expect_err(&format!("{from} -> {to} was accepted"))
            .to_string();
        assert!(
            err.starts_with("s.toml: ") && err.contains(message),
            "{from} -> {to}: {err}"
        );
    }
}

/// With `gains = "model"`, `k0_wheels` or `k0_arm` alone replaces the rule's K(0) on those
/// entries and keeps the rule's on the others (it was silently ignored before).
#[test]
fn given_wheel_or_arm_gains_replace_the_rules_entries() {
    let (text, load) = tiago_circle_text();
    let k0 = |extra: &str| {
        let t = text.replacen(
            "\ngains = \"model\"",
            &format!("\ngains = \"model\"{extra}"),
            1,
        );
        let prep = load(&t).unwrap();
        prep.study_for(&Tiago)
            .unwrap()
            .k0
            .expect("the rule gives K(0)")
    };
    let lay = mm_runtime::RobotModel::dims(&Tiago).layout;
    let (rule, wheels, arm) = (k0(""), k0("\nk0_wheels = 55.0"), k0("\nk0_arm = 7.0"));
    assert!(rule[lay.wheels_z()].iter().all(|k| *k != 55.0));
    assert!(wheels[lay.wheels_z()].iter().all(|k| *k == 55.0));
    assert_eq!(wheels[lay.arm_z()], rule[lay.arm_z()]);
    assert!(arm[lay.arm_z()].iter().all(|k| *k == 7.0));
    assert_eq!(arm[lay.wheels_z()], rule[lay.wheels_z()]);
}

/// The gain rule on the other robots' circle scenarios (rtr_2_0, omni_3_0, mecanum_4_0), the
/// adaptive law sampled at 1 kHz for 60 s with every gain from the rule (no hand-written K(0) or
/// Gamma): the largest error over the last 10 % of each run below 1e-3 m or rad, docs/guide/control-loop.md's
/// block `gain-rule`.
#[test]
fn the_gain_rule_tracks_on_every_mobile_robot_sampled_at_1_khz() {
    use crate::support::{Mecanum40, Omni30};
    use mm_tool::scenario::GainRuleUse;
    let root = crate::support::root();
    let prepare = |file: &str| {
        let mut prep = mm_tool::scenario::load(&root.join("scenarios").join(file)).unwrap();
        prep.gain_rule = Some(GainRuleUse {
            rule: Default::default(),
            k0: true,
            gamma: true,
            k_max: true,
        });
        // The scenario's own k0_wheels and k0_arm removed: given, they replace the rule's.
        (prep.study.k0_wheels, prep.study.k0_arm) = (0.0, 0.0);
        prep.study.sim.control_rate = Some(1000.0);
        prep.study.sim.integrator = Integrator::Rk4 { dt: 1e-3 };
        prep.study.sim.t_end = 60.0;
        prep.study.sim.log_interval = 0.05;
        prep
    };
    let mut rows = Vec::new();
    let prep = prepare("circle.toml");
    let study = prep.study_for(&Rtr20).unwrap();
    let log = run_algorithm(
        &Rtr20,
        &prep.trajectory,
        &prep.arm,
        &study,
        Algorithm::Adaptive,
    );
    rows.push(("rtr_2_0", log));
    let prep = prepare("omni_circle.toml");
    let study = prep.study_for(&Omni30).unwrap();
    let log = run_algorithm(
        &Omni30,
        &prep.trajectory,
        &prep.arm,
        &study,
        Algorithm::Adaptive,
    );
    rows.push(("omni_3_0", log));
    let prep = prepare("mecanum_circle.toml");
    let study = prep.study_for(&Mecanum40).unwrap();
    let log = run_algorithm(
        &Mecanum40,
        &prep.trajectory,
        &prep.arm,
        &study,
        Algorithm::Adaptive,
    );
    rows.push(("mecanum_4_0", log));
    let mut block =
        String::from("| robot | max platform error | max arm error |\n| --- | ---: | ---: |\n");
    for (robot, log) in rows {
        let (p, a) = final_errors(&log.unwrap());
        eprintln!("{robot}: platform {p:.2e}, arm {a:.2e}");
        assert!(p < 1e-3 && a < 1e-3, "{robot}: platform {p:e}, arm {a:e}");
        block.push_str(&format!("| {robot} | {p:.1e} | {a:.1e} |\n"));
    }
    crate::readme_results::check_block("gain-rule", &block);
}
