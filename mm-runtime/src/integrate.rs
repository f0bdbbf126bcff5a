//! ODE integrators: fixed-step classical Runge-Kutta (RK4) and adaptive Dormand-Prince 5(4).

use crate::error::SimError;

/// An ODE `xdot = f(t, x)` whose evaluation can fail (a singular matrix, a bad gain).
pub trait Ode {
    /// Writes f(t, x) into `dx`.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError>;
}

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta with a fixed step.
    Rk4 {
        /// Step, s.
        dt: f64,
    },
    /// Dormand-Prince 5(4) with error control.
    DormandPrince {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step, s.
        max_step: f64,
    },
}

/// One RK4 step of size `h` from (t, x) into `out`.
pub fn rk4_step<O: Ode>(
    ode: &mut O,
    t: f64,
    x: &[f64],
    h: f64,
    out: &mut [f64],
) -> Result<(), SimError> {
    let n = x.len();
    let mut k1 = vec![0.0; n];
    let mut k2 = vec![0.0; n];
    let mut k3 = vec![0.0; n];
    let mut k4 = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    ode.rhs(t, x, &mut k1)?;
    for i in 0..n {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    ode.rhs(t + 0.5 * h, &tmp, &mut k2)?;
    for i in 0..n {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    ode.rhs(t + 0.5 * h, &tmp, &mut k3)?;
    for i in 0..n {
        tmp[i] = x[i] + h * k3[i];
    }
    ode.rhs(t + h, &tmp, &mut k4)?;
    for i in 0..n {
        out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    Ok(())
}

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Called after every accepted step with (t, x); an error stops the integration.
pub type Observer<'a> = dyn FnMut(f64, &[f64]) -> Result<(), SimError> + 'a;

/// Error-control settings and the step size carried from one call to the next.
#[derive(Clone, Copy, Debug)]
pub struct StepControl {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step.
    pub max_step: f64,
    /// The next step size to try (updated by each call).
    pub h: f64,
}

/// Adaptive Dormand-Prince integration from `t0` to `t1`; `x` is updated in place. `observe` is
/// called after every accepted step with (t, x). Returns the number of accepted steps.
pub fn dormand_prince<O: Ode>(
    ode: &mut O,
    t0: f64,
    t1: f64,
    x: &mut [f64],
    ctl: &mut StepControl,
    observe: &mut Observer<'_>,
) -> Result<usize, SimError> {
    let (rtol, atol, max_step) = (ctl.rtol, ctl.atol, ctl.max_step);
    let n = x.len();
    let mut k = vec![vec![0.0; n]; 7];
    let mut tmp = vec![0.0; n];
    let mut x5 = vec![0.0; n];
    let mut t = t0;
    let mut h = ctl.h.min(max_step).max(1e-12);
    let mut last_full = h;
    let mut steps = 0;
    ode.rhs(t, x, &mut k[0])?;
    while t < t1 {
        let clipped = t + h > t1;
        if clipped {
            last_full = h;
            h = t1 - t;
        }
        for s in 1..7 {
            for i in 0..n {
                let mut acc = x[i];
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += h * A[s][j] * kj[i];
                }
                tmp[i] = acc;
            }
            ode.rhs(t + C[s] * h, &tmp, &mut k[s])?;
        }
        let mut err: f64 = 0.0;
        for i in 0..n {
            let mut y5 = x[i];
            let mut y4 = x[i];
            for s in 0..7 {
                y5 += h * B5[s] * k[s][i];
                y4 += h * B4[s] * k[s][i];
            }
            x5[i] = y5;
            let sc = atol + rtol * x[i].abs().max(y5.abs());
            err = err.max(((y5 - y4) / sc).abs());
        }
        if !err.is_finite() {
            h *= 0.25;
            if h < 1e-14 * t1.abs().max(1.0) {
                return Err(SimError::StepUnderflow { t });
            }
            continue;
        }
        if err <= 1.0 {
            t += h;
            x.copy_from_slice(&x5);
            // FSAL: the last stage is f at the new point.
            k.swap(0, 6);
            steps += 1;
            observe(t, x)?;
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        h = (h * factor).min(max_step);
        if !clipped && h < 1e-14 * t1.abs().max(1.0) {
            return Err(SimError::StepUnderflow { t });
        }
    }
    // Carry the step size on (not the one clipped to the end of this interval).
    ctl.h = if last_full > h { last_full } else { h };
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator: x0 = cos t, x1 = -sin t.
    struct Test;
    impl Ode for Test {
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
            dx[0] = x[1];
            dx[1] = -x[0];
            Ok(())
        }
    }
    const T_END: f64 = 4.0;
    fn exact(t: f64) -> f64 {
        t.cos()
    }

    fn rk4_error(h: f64) -> f64 {
        let mut x = vec![1.0, 0.0];
        let mut out = vec![0.0; 2];
        let n = (T_END / h).round() as usize;
        for i in 0..n {
            rk4_step(&mut Test, i as f64 * h, &x, h, &mut out).unwrap();
            x.copy_from_slice(&out);
        }
        (x[0] - exact(T_END)).abs()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let (e1, e2) = (rk4_error(0.1), rk4_error(0.05));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }

    #[test]
    fn dormand_prince_meets_its_tolerance_and_is_fifth_order() {
        let mut x = vec![1.0, 0.0];
        let mut ctl = StepControl {
            rtol: 1e-10,
            atol: 1e-12,
            max_step: 0.5,
            h: 1e-3,
        };
        let steps =
            dormand_prince(&mut Test, 0.0, T_END, &mut x, &mut ctl, &mut |_, _| Ok(())).unwrap();
        assert!(
            (x[0] - exact(T_END)).abs() < 1e-9,
            "error {}",
            (x[0] - exact(T_END)).abs()
        );
        assert!(steps > 5);
        // Fixed steps through the same tableau: halving h divides the error by about 32.
        let err = |h: f64| {
            let mut x = vec![1.0, 0.0];
            let mut ctl = StepControl {
                rtol: 1e30,
                atol: 1e30,
                max_step: h,
                h,
            };
            dormand_prince(&mut Test, 0.0, T_END, &mut x, &mut ctl, &mut |_, _| Ok(())).unwrap();
            (x[0] - exact(T_END)).abs()
        };
        let order = (err(0.2) / err(0.1)).log2();
        assert!((order - 5.0).abs() < 0.4, "observed order {order}");
    }
}
