//! Excitation design (`mm excite`): a periodic joint motion whose data identify the base
//! parameters well.
//!
//! Each chosen joint follows a finite Fourier series of `harmonics` terms at the base
//! frequency `w = 2 pi / period` (Swevers, Ganseman, Tukel, De Schutter and Van Brussel 1997),
//! started at the centre of its range:
//!
//! ```text
//! q_j(t) = c_j + sum_l [ a_jl / (w l) sin(w l t) - b_jl / (w l) (cos(w l t) - 1) ]
//! ```
//!
//! The coefficients minimize the condition number of the stacked base regressor (columns scaled
//! to unit norm, restricted to the base parameters the chosen joints can excite at all) over
//! `SAMPLES` points of one period, the other coordinates at rest at 0. Every candidate is made
//! feasible by scaling each joint's coefficients so that its motion (checked at `LIMIT_SAMPLES`
//! points) stays within 90 % of the
//! description's position range (or +-`DEFAULT_RANGE` where it gives none), velocity limit (or
//! `DEFAULT_VELOCITY`) and the acceleration limit asked for. The search is a (1+1) evolution
//! strategy with the one-fifth success rule, from a seeded random start: pure Rust, repeatable.

use mm_runtime::{ParamSet, RobotModel};
use nalgebra::DMatrix;

/// Points per period at which the condition number is evaluated.
pub const SAMPLES: usize = 120;
/// Points per period at which the limits are checked (the motion is a trigonometric polynomial
/// of a few harmonics; at this density its peaks are found to well within the 10 % margin).
pub const LIMIT_SAMPLES: usize = 4000;
/// Half range of a joint without position limits (rad or m).
pub const DEFAULT_RANGE: f64 = 1.0;
/// Velocity limit of a joint whose description gives none (rad/s or m/s).
pub const DEFAULT_VELOCITY: f64 = 2.0;

/// What `mm excite` is asked.
#[derive(Clone, Debug)]
pub struct ExciteSpec {
    /// The joints to move (entries of z).
    pub joints: Vec<usize>,
    /// The period, s.
    pub period: f64,
    /// Harmonics per joint.
    pub harmonics: usize,
    /// Acceleration limit (rad/s^2 or m/s^2).
    pub accel_limit: f64,
    /// Candidates evaluated.
    pub evaluations: usize,
    /// The random start's seed.
    pub seed: u64,
}

/// A designed excitation.
#[derive(Clone, Debug)]
pub struct Excitation {
    /// The joints (entries of z) and their centres.
    pub joints: Vec<usize>,
    /// Centre per joint.
    pub centre: Vec<f64>,
    /// Per joint, the `a` then the `b` coefficients.
    pub coefs: Vec<Vec<f64>>,
    /// The base frequency, rad/s.
    pub omega: f64,
    /// The period, s.
    pub period: f64,
    /// The condition number reached, and the random start's.
    pub condition: f64,
    /// The random start's condition number.
    pub initial_condition: f64,
    /// The base parameters the joints can excite (and the condition number is over).
    pub excitable: usize,
}

impl Excitation {
    /// Position, velocity and acceleration of joint `j` (index into `joints`) at `t`.
    pub fn state(&self, j: usize, t: f64) -> (f64, f64, f64) {
        motion(&self.coefs[j], self.centre[j], self.omega, t)
    }

    /// The motion as `mm identify`'s data format without torques: t, q:, qd:, qdd: of the
    /// joints over one period at `rate` Hz.
    pub fn to_csv<M: RobotModel + ?Sized>(&self, model: &M, rate: f64) -> String {
        let names = model.z_names();
        let mut head = vec!["t".to_string()];
        for &i in &self.joints {
            for p in ["q", "qd", "qdd"] {
                head.push(format!("{p}:{}", names[i]));
            }
        }
        let mut out = head.join(",") + "\n";
        let n = (self.period * rate).round().max(2.0) as usize;
        for k in 0..=n {
            let t = self.period * k as f64 / n as f64;
            let mut row = vec![format!("{t:.17e}")];
            for j in 0..self.joints.len() {
                let (q, qd, qdd) = self.state(j, t);
                row.extend([q, qd, qdd].map(|v| format!("{v:.17e}")));
            }
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }
}

/// The Fourier motion of one joint.
fn motion(c: &[f64], centre: f64, w: f64, t: f64) -> (f64, f64, f64) {
    let l = c.len() / 2;
    let (mut q, mut qd, mut qdd) = (centre, 0.0, 0.0);
    for k in 0..l {
        let wl = w * (k + 1) as f64;
        let (s, co) = (wl * t).sin_cos();
        let (a, b) = (c[k], c[l + k]);
        q += a / wl * s - b / wl * (co - 1.0);
        qd += a * co + b * s;
        qdd += -a * wl * s + b * wl * co;
    }
    (q, qd, qdd)
}

/// The joints' limits: (centre, half range, velocity) per chosen joint.
fn limits<M: RobotModel + ?Sized>(model: &M, joints: &[usize]) -> Vec<(f64, f64, f64)> {
    let d = model.dims();
    let (pos, vel) = (model.position_limits(), model.velocity_limits());
    joints
        .iter()
        .map(|&i| {
            let qi = d.layout.q_of_z(i);
            let (c, r) = match pos.get(qi) {
                Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() => {
                    (0.5 * (lo + hi), 0.5 * (hi - lo))
                }
                _ => (0.0, DEFAULT_RANGE),
            };
            let v = vel
                .get(i)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(DEFAULT_VELOCITY);
            (c, r, v)
        })
        .collect()
}

/// Scales each joint's coefficients so that its motion keeps within 90 % of its limits.
fn feasible(x: &mut [Vec<f64>], lim: &[(f64, f64, f64)], accel: f64, w: f64, period: f64) {
    for (c, &(centre, range, vmax)) in x.iter_mut().zip(lim) {
        let mut worst: f64 = 0.0;
        for k in 0..LIMIT_SAMPLES {
            let t = period * k as f64 / LIMIT_SAMPLES as f64;
            let (q, qd, qdd) = motion(c, centre, w, t);
            worst = worst
                .max((q - centre).abs() / range)
                .max(qd.abs() / vmax)
                .max(qdd.abs() / accel);
        }
        if worst > 0.0 {
            let s = 0.9 / worst;
            c.iter_mut().for_each(|v| *v *= s);
        }
    }
}

/// The column-scaled stacked regressor of a candidate, only the `cols` columns (all if empty).
fn regressor<M: RobotModel + ?Sized>(
    model: &M,
    x: &[Vec<f64>],
    lim: &[(f64, f64, f64)],
    spec: &ExciteSpec,
    w: f64,
) -> DMatrix<f64> {
    let d = model.dims();
    let (nz, pb, nj) = (d.nz, d.p_base, spec.joints.len());
    let mut m = DMatrix::<f64>::zeros(SAMPLES * nj, pb);
    let (mut q, mut z, mut zdot) = (vec![0.0; d.n], vec![0.0; nz], vec![0.0; nz]);
    let mut yk = vec![0.0; nz * pb];
    let zero = vec![0.0; nz];
    for k in 0..SAMPLES {
        let t = spec.period * k as f64 / SAMPLES as f64;
        for (j, &i) in spec.joints.iter().enumerate() {
            (q[d.layout.q_of_z(i)], z[i], zdot[i]) = motion(&x[j], lim[j].0, w, t);
        }
        model.y_k(ParamSet::Base, &zdot, &z, &zero, &z, &q, &mut yk);
        for (j, &i) in spec.joints.iter().enumerate() {
            for c in 0..pb {
                m[(k * nj + j, c)] = yk[i * pb + c];
            }
        }
    }
    m
}

/// Condition number of the unit-norm columns `cols` of `m` (infinite when singular).
fn condition(m: &DMatrix<f64>, cols: &[usize]) -> f64 {
    let sub = DMatrix::from_fn(m.nrows(), cols.len(), |r, c| m[(r, cols[c])]);
    let mut sub = sub;
    for mut c in sub.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    let s = sub.singular_values();
    let (hi, lo) = (s.max(), s.min());
    if lo > 0.0 {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// Designs the excitation.
pub fn design<M: RobotModel + ?Sized>(model: &M, spec: &ExciteSpec) -> crate::Result<Excitation> {
    if spec.joints.is_empty() {
        return Err("--joints: name at least one joint".into());
    }
    if !(spec.period.is_finite() && spec.period > 0.0) {
        return Err(format!("--period {}: must be a time > 0 (s)", spec.period).into());
    }
    if !(spec.accel_limit.is_finite() && spec.accel_limit > 0.0) {
        return Err(format!("--accel-limit {}: must be a number > 0", spec.accel_limit).into());
    }
    if spec.harmonics == 0 || spec.harmonics > 50 {
        return Err(format!("--harmonics {}: must be 1 to 50", spec.harmonics).into());
    }
    let w = 2.0 * std::f64::consts::PI / spec.period;
    let lim = limits(model, &spec.joints);
    let mut rng = mm_runtime::sim::Gaussian::new(spec.seed);
    let nc = 2 * spec.harmonics;
    let mut x: Vec<Vec<f64>> = (0..spec.joints.len())
        .map(|_| (0..nc).map(|_| rng.gaussian()).collect())
        .collect();
    feasible(&mut x, &lim, spec.accel_limit, w, spec.period);
    // The base parameters these joints can excite: the rank of the random start's regressor.
    let m0 = regressor(model, &x, &lim, spec, w);
    let cols = crate::identify::excited_columns(&m0);
    if cols.is_empty() {
        return Err("the chosen joints excite no base parameter".into());
    }
    let initial = condition(&m0, &cols);
    let (mut best, mut best_cond) = (x.clone(), initial);
    let mut sigma = 0.3;
    for _ in 0..spec.evaluations {
        let mut cand: Vec<Vec<f64>> = best
            .iter()
            .map(|c| {
                let scale = c.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-6);
                c.iter()
                    .map(|v| v + sigma * scale * rng.gaussian())
                    .collect()
            })
            .collect();
        feasible(&mut cand, &lim, spec.accel_limit, w, spec.period);
        let c = condition(&regressor(model, &cand, &lim, spec, w), &cols);
        if c < best_cond {
            best = cand;
            best_cond = c;
            sigma *= 1.5;
        } else {
            sigma *= 0.9;
        }
        sigma = sigma.clamp(1e-3, 2.0);
    }
    Ok(Excitation {
        joints: spec.joints.clone(),
        centre: lim.iter().map(|l| l.0).collect(),
        coefs: best,
        omega: w,
        period: spec.period,
        condition: best_cond,
        initial_condition: initial,
        excitable: cols.len(),
    })
}
