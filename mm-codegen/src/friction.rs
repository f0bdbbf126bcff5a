//! The symbolic forms of the friction and actuator terms ([`crate::actuation`] describes them
//! and their options): the armature's part of Q*, `sum_j I_a,j b_j b_j^T`, and the reduced
//! friction F*(z) at the measured and at the reference rates, in the model's input symbols.

use crate::actuation::{ActuatorParam, Term};
use crate::expr::{Graph, Id};
use crate::inputs::Layout;
use crate::linear::{Lin, LinAcc};

/// The symbolic actuator contributions, parameter `first + k` for the k-th actuator parameter.
pub(crate) struct ActuatorForms {
    /// The armature's part of Q*, NZ x NZ: `sum_j I_a,j b_j b_j^T`.
    pub armature: Vec<Lin>,
    /// F*(z) at the measured rates z, NZ.
    pub friction: Vec<Lin>,
    /// F*(zd) at the reference rates zd (the regressor's), NZ.
    pub friction_ref: Vec<Lin>,
}

/// Builds the actuator contributions for the numeric-symbolic B* (`b_star`, NZ x NU row-major),
/// the parameters `params` (the last of the layout's standard parameters) and the Coulomb
/// smoothing `v_s`, in the input symbols of `layout`.
pub(crate) fn forms(
    g: &mut Graph,
    b_star: &[Id],
    params: &[ActuatorParam],
    v_s: f64,
    layout: Layout,
) -> ActuatorForms {
    let (nz, nu) = (layout.n_z, layout.n_u);
    let first = layout.n_p - params.len();
    let b = |r: usize, c: usize| b_star[r * nu + c];
    let mut armature: Vec<LinAcc> = (0..nz * nz).map(|_| LinAcc::default()).collect();
    for (k, p) in params.iter().enumerate() {
        if p.term != Term::Armature {
            continue;
        }
        for r in 0..nz {
            for s in 0..nz {
                if g.is_zero(b(r, p.u)) || g.is_zero(b(s, p.u)) {
                    continue;
                }
                let e = g.mul(b(r, p.u), b(s, p.u));
                armature[r * nz + s].add((first + k) as u32, e, 1.0);
            }
        }
    }
    let armature = armature.into_iter().map(|a| a.finish(g)).collect();
    let force = |vel_first: usize, g: &mut Graph| -> Vec<Lin> {
        if params.iter().all(|p| p.term == Term::Armature) {
            // No node is created: a model without friction keeps its expression graph.
            return vec![Lin::zero(); nz];
        }
        // v_j = (B*^T vel)_j.
        let rates: Vec<Id> = (0..nu)
            .map(|j| {
                let terms: Vec<(Id, f64)> = (0..nz)
                    .map(|r| {
                        let v = g.sym((vel_first + r) as u32);
                        (g.mul(b(r, j), v), 1.0)
                    })
                    .collect();
                g.linear(0.0, terms)
            })
            .collect();
        let mut acc: Vec<LinAcc> = (0..nz).map(|_| LinAcc::default()).collect();
        for (k, p) in params.iter().enumerate() {
            let shape = match p.term {
                Term::Viscous => rates[p.u],
                Term::Coulomb => g.coulomb(rates[p.u], v_s),
                Term::Offset => g.num(1.0),
                Term::Armature => continue,
            };
            for (r, a) in acc.iter_mut().enumerate() {
                if !g.is_zero(b(r, p.u)) {
                    let e = g.mul(b(r, p.u), shape);
                    a.add((first + k) as u32, e, 1.0);
                }
            }
        }
        acc.into_iter().map(|a| a.finish(g)).collect()
    };
    let friction = force(layout.z(), g);
    let friction_ref = force(layout.zd(), g);
    ActuatorForms {
        armature,
        friction,
        friction_ref,
    }
}
