//! Signal processing for identification: linear resampling, a zero-phase Butterworth low-pass
//! filter and central differences.

/// Linear interpolation of (t, v) at `at` (inside [t_0, t_last]).
pub(super) fn interpolate(t: &[f64], v: &[f64], at: &[f64]) -> Vec<f64> {
    let mut j = 0;
    at.iter()
        .map(|&x| {
            while j + 2 < t.len() && t[j + 1] < x {
                j += 1;
            }
            let w = ((x - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
            v[j] + w * (v[j + 1] - v[j])
        })
        .collect()
}

/// A second-order Butterworth low-pass at `fc` for sampling step `dt`, run forward then
/// backward (zero phase). The signal is first extended at both ends by its odd reflection
/// (`2 x_0 - x_k`) over three settling lengths (`3 ceil(1 / (fc dt))` samples, at most the signal's
/// length), so that a ramp or a slope at the ends passes without a start-up transient; each pass
/// starts at rest at its first value.
pub fn filtfilt(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let n = x.len();
    let pad = (3.0 * (1.0 / (fc * dt)).ceil()).min((n - 1) as f64) as usize;
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
    let y = filtfilt_raw(&ext, dt, fc);
    y[pad..pad + n].to_vec()
}

/// [`filtfilt`] without the end extension.
fn filtfilt_raw(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let k = (std::f64::consts::PI * fc * dt).tan();
    let q = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + q * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - q * k + k * k) * norm;
    let pass = |x: &mut Vec<f64>| {
        let (mut x1, mut x2) = (x[0], x[0]);
        let (mut y1, mut y2) = (x[0], x[0]);
        for v in x.iter_mut() {
            let x0 = *v;
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            *v = y0;
        }
    };
    let mut y = x.to_vec();
    pass(&mut y);
    y.reverse();
    pass(&mut y);
    y.reverse();
    y
}

/// Central differences (one-sided at the ends).
pub(super) fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            if k == 0 {
                (x[1] - x[0]) / dt
            } else if k == n - 1 {
                (x[n - 1] - x[n - 2]) / dt
            } else {
                (x[k + 1] - x[k - 1]) / (2.0 * dt)
            }
        })
        .collect()
}
