//! Friction and actuator terms of the actuated joints (the drive wheels and the manipulator
//! joints), as optional parameter columns of the model.
//!
//! For actuated joint j with rate `v_j` (the j-th entry of `B*^T z`, here the joint's own rate),
//! the joint-space force that the actuator must overcome is
//!
//! ```text
//! tau_f,j = f_v,j v_j + f_c,j s(v_j) + f_o,j + I_a,j qdd_j
//! ```
//!
//! with viscous friction f_v, Coulomb friction f_c, a constant offset f_o and the reflected
//! rotor inertia (armature) I_a. `s(v) = sign(v)` (0 at rest), or `tanh(v / v_s)` with a
//! smoothing velocity `v_s > 0` (for simulation). Reduced by `qdot = Gbar z`:
//!
//! - the armature adds `sum_j I_a,j b_j b_j^T` to Q* (`b_j` the j-th column of B*); it is
//!   constant, so C* and Property 2 are unchanged;
//! - friction and offset form the reduced force `F*(z) = sum_j b_j (f_v,j v_j + f_c,j s(v_j) +
//!   f_o,j)`, which the model (6) gains on its left-hand side:
//!   `Q* zdot + C* z + D* + F*(z) = B* u`.
//!
//! Each enabled term is one standard parameter per actuated joint, after the inertial ones
//! (`<joint>.fv`, `.fc`, `.fo`, `.Ia`), so the regressor
//! `Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z` stays linear in a and the base-parameter
//! reduction sees the new columns (an offset of a vertical prismatic joint is not separable
//! from gravity, an armature is not separable from a link inertia about the same axis).
//! F* is evaluated at the reference zd in Y_k: in the adaptive law the mismatch
//! `F*(z) - F*(zd)` is then dissipative (viscous and Coulomb terms are monotone in the rate),
//! and with zd = z (identification) it is the measured friction.
//!
//! This module holds the description's options and the parameters' names; the symbolic forms
//! (the armature's part of Q*, F*(z)) are built by the crate's `friction` module.
//!
//! The terms are off unless the description enables them (`actuators.terms` of the JSON
//! format) or a caller does (`mm identify --friction`): the paper's model has none, and a URDF's
//! `<dynamics damping friction>` is often a simulator setting rather than a measured value.

/// One friction or actuator term of an actuated joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Term {
    /// Viscous friction f_v (N m s/rad or N s/m): `f_v v`.
    Viscous,
    /// Coulomb friction f_c (N m or N): `f_c s(v)`.
    Coulomb,
    /// A constant offset f_o (N m or N).
    Offset,
    /// Reflected rotor inertia I_a (kg m^2 or kg): `I_a qdd` on the joint.
    Armature,
}

impl Term {
    /// Every term, in parameter order.
    pub const ALL: [Term; 4] = [Term::Viscous, Term::Coulomb, Term::Offset, Term::Armature];

    /// The term's name: `viscous`, `coulomb`, `offset`, `armature`.
    pub fn name(self) -> &'static str {
        match self {
            Term::Viscous => "viscous",
            Term::Coulomb => "coulomb",
            Term::Offset => "offset",
            Term::Armature => "armature",
        }
    }

    /// The parameter-name suffix: `fv`, `fc`, `fo`, `Ia`.
    pub fn suffix(self) -> &'static str {
        match self {
            Term::Viscous => "fv",
            Term::Coulomb => "fc",
            Term::Offset => "fo",
            Term::Armature => "Ia",
        }
    }

    /// The term of a parameter-name suffix.
    pub fn from_suffix(s: &str) -> Option<Term> {
        Term::ALL.into_iter().find(|t| t.suffix() == s)
    }

    /// The description field that holds the term's value: `damping`, `friction`, `offset`,
    /// `armature` (the first two as in URDF's `<dynamics>`).
    pub fn field(self) -> &'static str {
        match self {
            Term::Viscous => "damping",
            Term::Coulomb => "friction",
            Term::Offset => "offset",
            Term::Armature => "armature",
        }
    }

    /// Whether a physical value of the term is non-negative (all but the offset).
    pub fn non_negative(self) -> bool {
        self != Term::Offset
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

impl std::str::FromStr for Term {
    type Err = String;
    fn from_str(s: &str) -> Result<Term, String> {
        Term::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| {
                format!("unknown friction term '{s}' (viscous, coulomb, offset, armature)")
            })
    }
}

/// A set of enabled terms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Terms(u8);

impl Terms {
    /// No term (the default).
    pub const NONE: Terms = Terms(0);

    /// Every term.
    pub fn all() -> Terms {
        Term::ALL.into_iter().collect()
    }

    /// Whether a term is enabled.
    pub fn contains(self, t: Term) -> bool {
        self.0 & t.bit() != 0
    }

    /// The set with `t` added.
    pub fn with(self, t: Term) -> Terms {
        Terms(self.0 | t.bit())
    }

    /// Whether no term is enabled.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The enabled terms in parameter order.
    pub fn iter(self) -> impl Iterator<Item = Term> {
        Term::ALL.into_iter().filter(move |&t| self.contains(t))
    }

    /// The names of the enabled terms, in order.
    pub fn names(self) -> Vec<&'static str> {
        self.iter().map(Term::name).collect()
    }

    /// Parses a comma-separated list (`viscous,coulomb,offset,armature`; `none` or an empty
    /// string for no term).
    pub fn parse_list(s: &str) -> Result<Terms, String> {
        let s = s.trim();
        if s.is_empty() || s == "none" {
            return Ok(Terms::NONE);
        }
        s.split(',')
            .map(|p| p.trim().parse::<Term>())
            .collect::<Result<Terms, String>>()
    }
}

impl FromIterator<Term> for Terms {
    fn from_iter<I: IntoIterator<Item = Term>>(iter: I) -> Terms {
        iter.into_iter().fold(Terms::NONE, Terms::with)
    }
}

/// The description's friction and actuator values of one joint (URDF `<dynamics damping
/// friction>`; offset and armature from the JSON format). Zero when not given.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct JointActuation {
    /// Viscous friction f_v (URDF `damping`).
    pub damping: f64,
    /// Coulomb friction f_c (URDF `friction`).
    pub friction: f64,
    /// Constant offset f_o.
    pub offset: f64,
    /// Reflected rotor inertia I_a.
    pub armature: f64,
}

impl JointActuation {
    /// The value of one term.
    pub fn value(&self, t: Term) -> f64 {
        match t {
            Term::Viscous => self.damping,
            Term::Coulomb => self.friction,
            Term::Offset => self.offset,
            Term::Armature => self.armature,
        }
    }

    /// Sets the value of one term.
    pub fn set(&mut self, t: Term, v: f64) {
        match t {
            Term::Viscous => self.damping = v,
            Term::Coulomb => self.friction = v,
            Term::Offset => self.offset = v,
            Term::Armature => self.armature = v,
        }
    }
}

/// The model-wide options of the terms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuationOptions {
    /// The enabled terms (none by default).
    pub terms: Terms,
    /// Smoothing velocity v_s of the Coulomb term: 0 (the default) for `sign(v)`, positive for
    /// `tanh(v / v_s)`.
    pub coulomb_velocity: f64,
}

/// One actuator parameter: the entry of u (the actuated joint) and the term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ActuatorParam {
    /// Index of the actuated joint in u (its entry of z, unless the platform is over-actuated).
    pub u: usize,
    /// The term.
    pub term: Term,
}

/// The actuator parameters of a model with `nu` actuated joints and the enabled `terms`:
/// joint by joint (u order), each joint's enabled terms in [`Term::ALL`] order.
pub fn actuator_params(nu: usize, terms: Terms) -> Vec<ActuatorParam> {
    (0..nu)
        .flat_map(|u| terms.iter().map(move |term| ActuatorParam { u, term }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_lists_parse_and_name_the_bad_entry() {
        let t = Terms::parse_list("viscous, armature").unwrap();
        assert_eq!(t.names(), ["viscous", "armature"]);
        assert_eq!(Terms::parse_list("none").unwrap(), Terms::NONE);
        assert_eq!(Terms::all().names().len(), 4);
        let e = Terms::parse_list("viscous,stiction").unwrap_err();
        assert!(e.contains("'stiction'"), "{e}");
        assert_eq!(Term::from_suffix("Ia"), Some(Term::Armature));
        let p = actuator_params(2, t);
        assert_eq!(
            p,
            [
                ActuatorParam {
                    u: 0,
                    term: Term::Viscous
                },
                ActuatorParam {
                    u: 0,
                    term: Term::Armature
                },
                ActuatorParam {
                    u: 1,
                    term: Term::Viscous
                },
                ActuatorParam {
                    u: 1,
                    term: Term::Armature
                },
            ]
        );
    }
}
