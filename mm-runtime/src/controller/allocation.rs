//! Torque allocation within the effort limits: the actuator command u with `B* u = tau` and
//! `|u_j| <= l_j`, or, where no such u exists, the clip that the anti-windup then answers.
//!
//! On a square platform B* is invertible and u is `B*^-1 tau`: if an entry exceeds its limit,
//! no allocation within the limits gives tau. On an over-actuated platform (NU > NZ, four
//! mecanum wheels on three platform coordinates) every `u + N w`, N spanning B*'s null space,
//! gives the same tau: clipping the minimum-norm allocation per wheel afterwards breaks
//! `B* u = tau` although another u within the limits might keep it. [`allocate`] solves
//!
//! ```text
//! minimize |u|^2   subject to   B* u = tau,   -l_j <= u_j <= l_j,
//! ```
//!
//! with the dual active-set method of Goldfarb and Idnani (1983) for the objective `1/2 |u|^2`,
//! started
//! from the minimum-norm allocation (the optimum without the bounds). Each iteration adds the
//! most violated bound, moving u in the null space of the equations and the active bounds, and
//! drops an active bound whose multiplier would turn negative. The method ends at the smallest
//! |u| within the limits, or proves that none exists: the violated bound's normal is a
//! combination of the active constraints' with no bound to drop (it also gives up, as if none
//! existed, on an ill-conditioned set of active constraints or after `4 NU + 4` changes of the
//! set). No heap allocation, no `std`: the
//! scratch is the controller's workspace ([`scratch_len`]).

use super::linalg::{lu_solve, solve_b_star, MAX_B_STAR_CONDITION};
use crate::fault::Fault;

/// How the allocation met the effort limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Allocation {
    /// Within the limits as computed: `B*^-1 tau` (square) or the minimum-norm allocation.
    #[default]
    Free,
    /// Some entries held at their limits and the others redistributed in B*'s null space:
    /// `B* u = tau` still holds, and u is the smallest within the limits.
    Redistributed,
    /// No u within the limits gives tau (or the active-set method gave up): the method's last
    /// iterate is clipped to the limits, and `B* u != tau` (the anti-windup's case).
    Clipped,
}

/// Scratch entries [`allocate`] needs for NZ equations and NU actuators.
pub(crate) const fn scratch_len(nz: usize, nu: usize) -> usize {
    nz * nz + nu * nu + 4 * nu + nz
}

/// A bound is violated when `|u_j| > l_j (1 + VIOLATION)`.
const VIOLATION: f64 = 1e-12;

/// u with `B* u = tau` (B* NZ x NU row-major; the conditioning check of `solve_b_star`) within
/// the effort limits `effort` (NU entries, infinite for none; empty for no limits), the
/// smallest such u on an over-actuated platform; the clip where none exists. `tau` (NZ) is
/// overwritten; `scratch` holds [`scratch_len`] entries.
pub(crate) fn allocate(
    t: f64,
    b_star: &[f64],
    (nz, nu): (usize, usize),
    tau: &mut [f64],
    effort: &[f64],
    u: &mut [f64],
    scratch: &mut [f64],
) -> Result<Allocation, Fault> {
    let (lu, s) = scratch.split_at_mut(nz * nz);
    let (goal, s) = s.split_at_mut(nz);
    goal.copy_from_slice(tau);
    solve_b_star(t, b_star, lu, (nz, nu), tau, u)?;
    super::check_finite(t, "u", u)?;
    if effort.is_empty() || worst(u, effort).is_none() {
        return Ok(Allocation::Free);
    }
    if nu > nz && redistribute(b_star, (nz, nu), goal, effort, u, s) {
        for (x, l) in u.iter_mut().zip(effort) {
            *x = x.clamp(-l, *l);
        }
        return Ok(Allocation::Redistributed);
    }
    for (x, l) in u.iter_mut().zip(effort) {
        *x = x.clamp(-l, *l);
    }
    Ok(Allocation::Clipped)
}

/// The most violated bound: its index and the side it is violated on (+1 above, -1 below).
fn worst(u: &[f64], effort: &[f64]) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for (j, (x, l)) in u.iter().zip(effort).enumerate() {
        let excess = libm::fabs(*x) / l;
        if excess > 1.0 + VIOLATION && best.is_none_or(|b| excess > b.2) {
            best = Some((j, if *x > 0.0 { 1.0 } else { -1.0 }, excess));
        }
    }
    best.map(|(j, side, _)| (j, side))
}

/// The active-set iterations from the minimum-norm `u`; whether they ended within the limits
/// (false: no allocation within them gives `goal`, or the iterations ran out).
///
/// A bound is held as a signed code `side (j + 1)`: the constraint `-side u_j >= -l_j`, its
/// normal `-side e_j`.
fn redistribute(
    b: &[f64],
    (nz, nu): (usize, usize),
    goal: &[f64],
    effort: &[f64],
    u: &mut [f64],
    s: &mut [f64],
) -> bool {
    let (gram, s) = s.split_at_mut(nu * nu);
    let (r, s) = s.split_at_mut(nu);
    let (dir, s) = s.split_at_mut(nu);
    let (lambda, s) = s.split_at_mut(nu);
    let active = &mut s[..nu];
    let mut m = 0usize;
    // Every add or drop changes the active set; 4 NU of them is far more than a problem with
    // NU - NZ free directions needs.
    for _ in 0..4 * nu + 4 {
        let Some((jp, side)) = worst(u, effort) else {
            return residual_ok(b, (nz, nu), goal, u);
        };
        // The violated constraint: n_p = -side e_jp, n_p' u >= -l_jp.
        let mut lambda_p = 0.0;
        loop {
            if nz + m > nu {
                return false;
            }
            let k = nz + m;
            gram_of(b, (nz, nu), &active[..m], &mut gram[..k * k]);
            // r = N^+ n_p: N' n_p is -side B*[., jp] for the equations, 0 for the bounds (jp is
            // not among them: an active bound holds with equality).
            for (i, ri) in r.iter_mut().enumerate().take(k) {
                *ri = if i < nz { -side * b[i * nu + jp] } else { 0.0 };
            }
            if lu_solve(&mut gram[..k * k], k, &mut r[..k]) > MAX_B_STAR_CONDITION {
                return false;
            }
            // z = n_p - N r, the step's direction in u.
            for (j, d) in dir.iter_mut().enumerate() {
                let mut v = if j == jp { -side } else { 0.0 };
                for (i, ri) in r.iter().enumerate().take(nz) {
                    v -= b[i * nu + j] * ri;
                }
                *d = v;
            }
            for (a, code) in active[..m].iter().enumerate() {
                let (j, sa) = decode(*code);
                dir[j] -= -sa * r[nz + a];
            }
            let zz: f64 = dir.iter().map(|d| d * d).sum();
            // Full step: the slack n_p' u + l_jp to 0.
            let slack = -side * u[jp] + effort[jp];
            let t_full = if zz > 1e-14 {
                -slack / zz
            } else {
                f64::INFINITY
            };
            // Partial step: the first active bound whose multiplier reaches 0.
            let mut t_part = f64::INFINITY;
            let mut drop = 0;
            for a in 0..m {
                let ra = r[nz + a];
                if ra > 0.0 && lambda[a] / ra < t_part {
                    t_part = lambda[a] / ra;
                    drop = a;
                }
            }
            if t_full.is_infinite() && t_part.is_infinite() {
                return false;
            }
            let step = t_full.min(t_part);
            if t_full.is_finite() {
                for (x, d) in u.iter_mut().zip(dir.iter()) {
                    *x += step * d;
                }
            }
            for a in 0..m {
                lambda[a] -= step * r[nz + a];
            }
            lambda_p += step;
            if t_full <= t_part {
                active[m] = side * (jp as f64 + 1.0);
                lambda[m] = lambda_p;
                m += 1;
                break;
            }
            m -= 1;
            active[drop] = active[m];
            lambda[drop] = lambda[m];
        }
    }
    false
}

/// The bound of a code: its index and side.
fn decode(code: f64) -> (usize, f64) {
    (libm::fabs(code) as usize - 1, code.signum())
}

/// The Gram matrix N' N (k x k, k = NZ + the active bounds) of the active constraints' normals:
/// B*'s rows, then `-side e_j` per active bound.
fn gram_of(b: &[f64], (nz, nu): (usize, usize), active: &[f64], g: &mut [f64]) {
    let k = nz + active.len();
    let normal = |i: usize, j: usize| -> f64 {
        if i < nz {
            b[i * nu + j]
        } else {
            let (ja, sa) = decode(active[i - nz]);
            if ja == j {
                -sa
            } else {
                0.0
            }
        }
    };
    for r in 0..k {
        for c in 0..k {
            g[r * k + c] = (0..nu).map(|j| normal(r, j) * normal(c, j)).sum();
        }
    }
}

/// Whether `B* u` reproduces `goal` to round-off (relative to |B*| |u| and |goal|).
fn residual_ok(b: &[f64], (nz, nu): (usize, usize), goal: &[f64], u: &[f64]) -> bool {
    let scale = goal.iter().fold(0.0f64, |m, g| m.max(libm::fabs(*g)))
        + b.iter().fold(0.0f64, |m, x| m.max(libm::fabs(*x)))
            * u.iter().fold(0.0f64, |m, x| m.max(libm::fabs(*x)));
    (0..nz).all(|i| {
        let bu: f64 = (0..nu).map(|j| b[i * nu + j] * u[j]).sum();
        libm::fabs(bu - goal[i]) <= 1e-10 * scale
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(b: &[f64], nz: usize, tau: &[f64], effort: &[f64]) -> (Allocation, Vec<f64>) {
        let nu = b.len() / nz;
        let mut t = tau.to_vec();
        let mut u = vec![0.0; nu];
        let mut s = vec![0.0; scratch_len(nz, nu)];
        let a = allocate(0.0, b, (nz, nu), &mut t, effort, &mut u, &mut s).unwrap();
        (a, u)
    }

    fn product(b: &[f64], nz: usize, u: &[f64]) -> Vec<f64> {
        let nu = u.len();
        (0..nz)
            .map(|i| (0..nu).map(|j| b[i * nu + j] * u[j]).sum())
            .collect()
    }

    /// The smallest |u| within the limits by brute force for one null direction: u0 + s n over
    /// a fine grid of s.
    fn brute_force(u0: &[f64], n: &[f64], effort: &[f64]) -> Option<f64> {
        (-200_000..=200_000)
            .map(|i| f64::from(i) * 1e-4)
            .filter(|s| {
                u0.iter()
                    .zip(n)
                    .zip(effort)
                    .all(|((a, b), l)| (a + s * b).abs() <= *l + 1e-12)
            })
            .map(|s| {
                u0.iter()
                    .zip(n)
                    .map(|(a, b)| (a + s * b).powi(2))
                    .sum::<f64>()
            })
            .reduce(f64::min)
    }

    #[test]
    fn a_bound_moves_the_load_to_the_other_actuators() {
        // Two equations, three actuators: u3 helps both; the null space is (-1, 1, 1).
        let b = [1.0, 0.0, 1.0, 0.0, 1.0, -1.0];
        let tau = [2.0, -1.0];
        let (free, u0) = run(&b, 2, &tau, &[]);
        assert_eq!(free, Allocation::Free);
        // u0 = (1, 0, 1): limit u1 to 0.5 and the others are redistributed.
        let effort = [0.5, 10.0, 10.0];
        let (a, u) = run(&b, 2, &tau, &effort);
        assert_eq!(a, Allocation::Redistributed);
        for (x, y) in product(&b, 2, &u).iter().zip(tau) {
            assert!((x - y).abs() < 1e-14, "{u:?}");
        }
        assert!((u[0] - 0.5).abs() < 1e-15, "{u:?}");
        let best = brute_force(&u0, &[-1.0, 1.0, 1.0], &effort).unwrap();
        let norm: f64 = u.iter().map(|x| x * x).sum();
        assert!((norm - best).abs() < 1e-6, "|u|^2 = {norm}, best {best}");
    }

    #[test]
    fn limits_that_no_allocation_meets_clip() {
        let b = [1.0, 0.0, 1.0, 0.0, 1.0, -1.0];
        // u1 + u3 = 2 and u2 - u3 = -1 with every |u_j| <= 0.6: u3 = 2 - u1 >= 1.4. None.
        let (a, u) = run(&b, 2, &[2.0, -1.0], &[0.6, 0.6, 0.6]);
        assert_eq!(a, Allocation::Clipped);
        assert!(u.iter().all(|x| x.abs() <= 0.6), "{u:?}");
        // Square: any excess is infeasible.
        let (a, u) = run(&[2.0, 0.0, 0.0, 4.0], 2, &[3.0, 4.0], &[1.0, 2.0]);
        assert_eq!((a, u), (Allocation::Clipped, vec![1.0, 1.0]));
    }

    #[test]
    fn the_active_set_matches_brute_force_on_a_mecanum_like_matrix() {
        // Three platform rows over four wheels (the mecanum pattern), one null direction.
        let b = [
            1.0, 1.0, 1.0, 1.0, //
            -1.0, 1.0, 1.0, -1.0, //
            -1.0, 1.0, -1.0, 1.0,
        ];
        let null = [1.0, 1.0, -1.0, -1.0];
        let mut feasible = 0;
        let mut infeasible = 0;
        for k in 0..400 {
            let x = f64::from(k);
            let tau = [
                3.0 * (0.37 * x).sin(),
                2.0 * (0.71 * x).cos(),
                1.5 * (1.3 * x).sin(),
            ];
            let lim = 0.4 + 0.6 * (0.23 * x).sin().abs();
            let effort = [lim, 1.2 * lim, lim, 0.9 * lim];
            let (_, u0) = run(&b, 3, &tau, &[]);
            let (a, u) = run(&b, 3, &tau, &effort);
            match brute_force(&u0, &null, &effort) {
                Some(best) => {
                    // The grid's resolution (1e-4 in s) bounds how close brute force gets.
                    feasible += 1;
                    assert_ne!(a, Allocation::Clipped, "tau {tau:?}, limits {effort:?}");
                    for (p, q) in product(&b, 3, &u).iter().zip(tau) {
                        assert!((p - q).abs() < 1e-12, "{u:?}");
                    }
                    let norm: f64 = u.iter().map(|x| x * x).sum();
                    assert!(norm <= best + 1e-12 && norm > best - 1e-3, "{norm} {best}");
                    assert!(u.iter().zip(&effort).all(|(x, l)| x.abs() <= *l));
                }
                None => {
                    infeasible += 1;
                    assert_eq!(a, Allocation::Clipped, "tau {tau:?}, limits {effort:?}");
                }
            }
        }
        assert!(feasible > 50 && infeasible > 50, "{feasible} {infeasible}");
    }
}
