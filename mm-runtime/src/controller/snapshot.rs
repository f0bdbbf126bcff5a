//! The controller's state as an owned value that survives a restart: [`Snapshot`], serializable
//! with serde (the `serde` feature), refused when it belongs to another robot, controller or
//! parameter set.

use super::{Controller, ControllerState};
use crate::fault::Fault;
use crate::{ParamSet, RobotModel};

/// The format version written into every snapshot.
pub const SNAPSHOT_FORMAT: u32 = 2;

/// What restoring a snapshot can refuse.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    /// The snapshot could not be read.
    #[error("corrupt controller snapshot: {0}")]
    Corrupt(String),
    /// The snapshot was taken of another robot, controller or parameter set.
    #[error(
        "controller snapshot mismatch: {field} is '{found}' in the snapshot, '{expected}' here"
    )]
    Mismatch {
        /// Which field differs.
        field: &'static str,
        /// This controller's value.
        expected: String,
        /// The snapshot's value.
        found: String,
    },
    /// The controller refused the state.
    #[error("controller snapshot refused: {0}")]
    Refused(#[from] Fault),
}

/// A controller's adaptive state with what it belongs to: K, a_hat, their held rates and the
/// last update's time, the robot, the controller and the parameter set, and a fingerprint of
/// the model's parameter names and description values.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Snapshot {
    /// [`SNAPSHOT_FORMAT`].
    pub format: u32,
    /// The robot's name.
    pub robot: String,
    /// The controller's name.
    pub controller: String,
    /// The parameter set of a_hat (`standard` or `base`).
    pub params: String,
    /// FNV-1a hash of the robot's name, dimensions, parameter names and description values.
    pub fingerprint: String,
    /// The controller's settings hash ([`Controller::settings_hash`]: gains, a_hat(0), robust
    /// options, limits).
    pub settings: String,
    /// What the adaptation was doing ([`Controller::mode`]): `adapting`, `frozen` or `fixed`.
    pub mode: String,
    /// Time of the last update (none before the first).
    pub t: Option<f64>,
    /// K.
    pub k: Vec<f64>,
    /// a_hat.
    pub a_hat: Vec<f64>,
    /// dK/dt held from the last update.
    pub k_dot: Vec<f64>,
    /// d a_hat/dt held from the last update.
    pub a_hat_dot: Vec<f64>,
    /// The column norms s_j of the normalized sampled step held from the last update, one per
    /// parameter (zeros for the explicit step, empty for the other controllers): the next
    /// step of a_hat_j is `h / n_j` times `a_hat_dot_j` (docs/controller.md).
    #[cfg_attr(feature = "serde", serde(default))]
    pub norm: Vec<f64>,
    /// FNV-1a hash of every field above ([`Snapshot::compute_checksum`]): a value changed or
    /// damaged on disk is refused.
    pub checksum: String,
}

fn set_name(set: ParamSet) -> &'static str {
    match set {
        ParamSet::Standard => "standard",
        ParamSet::Base => "base",
    }
}

/// [`super::hash_bytes`] fed field by field (each field ends with a separator byte).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(super::HASH_START)
    }
    fn eat(&mut self, bytes: &[u8]) {
        self.0 = super::hash_bytes(super::hash_bytes(self.0, bytes), &[0xff]);
    }
    fn floats(&mut self, v: &[f64]) {
        for x in v {
            self.eat(&x.to_bits().to_le_bytes());
        }
        self.eat(&[]);
    }
    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// FNV-1a over the model's identity.
fn fingerprint<M: RobotModel + ?Sized>(model: &M, set: ParamSet) -> String {
    let mut h = Fnv::new();
    let mut eat = |bytes: &[u8]| h.eat(bytes);
    eat(model.name().as_bytes());
    let d = model.dims();
    for v in [d.n, d.nz, d.p, d.p_base] {
        eat(&(v as u64).to_le_bytes());
    }
    for n in model.param_names(set) {
        eat(n.as_bytes());
    }
    for v in model.param_values(ParamSet::Standard) {
        eat(&v.to_bits().to_le_bytes());
    }
    h.hex()
}

impl Snapshot {
    /// The state of `ctl`, a controller on `model`.
    pub fn of<M: RobotModel + ?Sized, C: Controller + ?Sized>(model: &M, ctl: &C) -> Snapshot {
        let s = ctl.state();
        let mut snap = Snapshot {
            format: SNAPSHOT_FORMAT,
            robot: model.name().to_string(),
            controller: ctl.name().to_string(),
            params: set_name(ctl.params()).to_string(),
            fingerprint: fingerprint(model, ctl.params()),
            settings: format!("{:016x}", ctl.settings_hash()),
            mode: ctl.mode().to_string(),
            t: s.t,
            k: s.k.to_vec(),
            a_hat: s.a_hat.to_vec(),
            k_dot: s.k_dot.to_vec(),
            a_hat_dot: s.a_hat_dot.to_vec(),
            norm: s.norm.to_vec(),
            checksum: String::new(),
        };
        snap.checksum = snap.compute_checksum();
        snap
    }

    /// The checksum of every field but `checksum`.
    pub fn compute_checksum(&self) -> String {
        let mut h = Fnv::new();
        h.eat(&self.format.to_le_bytes());
        for s in [
            &self.robot,
            &self.controller,
            &self.params,
            &self.fingerprint,
            &self.settings,
            &self.mode,
        ] {
            h.eat(s.as_bytes());
        }
        h.floats(self.t.as_slice());
        for v in [
            &self.k,
            &self.a_hat,
            &self.k_dot,
            &self.a_hat_dot,
            &self.norm,
        ] {
            h.floats(v);
        }
        h.hex()
    }

    /// Restores this state into `ctl`, a controller on `model`, after checking that it was
    /// taken of the same robot, controller and parameter set.
    pub fn restore<M: RobotModel + ?Sized, C: Controller + ?Sized>(
        &self,
        model: &M,
        ctl: &mut C,
    ) -> Result<(), SnapshotError> {
        // The file's own strings are escaped: an error is one line, whatever the file holds.
        let mismatch = |field, expected: &str, found: &str| {
            Err(SnapshotError::Mismatch {
                field,
                expected: expected.to_string(),
                found: found.escape_debug().to_string(),
            })
        };
        let sum = self.compute_checksum();
        if self.checksum != sum {
            return Err(SnapshotError::Corrupt(format!(
                "checksum {} does not match its contents ({sum}): the file was changed or damaged",
                self.checksum.escape_debug()
            )));
        }
        if self.format != SNAPSHOT_FORMAT {
            return mismatch(
                "format",
                &SNAPSHOT_FORMAT.to_string(),
                &self.format.to_string(),
            );
        }
        if self.robot != model.name() {
            return mismatch("robot", model.name(), &self.robot);
        }
        if self.controller != ctl.name() {
            return mismatch("controller", ctl.name(), &self.controller);
        }
        let set = set_name(ctl.params());
        if self.params != set {
            return mismatch("params", set, &self.params);
        }
        let fp = fingerprint(model, ctl.params());
        if self.fingerprint != fp {
            return mismatch(
                "fingerprint (parameter names and values)",
                &fp,
                &self.fingerprint,
            );
        }
        let settings = format!("{:016x}", ctl.settings_hash());
        if self.settings != settings {
            return mismatch(
                "settings (gains, a_hat(0), robust options, limits)",
                &settings,
                &self.settings,
            );
        }
        if let Some(t) = self.t {
            if !t.is_finite() {
                return Err(SnapshotError::Corrupt(format!("t = {t}")));
            }
        }
        ctl.restore(&ControllerState {
            t: self.t,
            k: &self.k,
            a_hat: &self.a_hat,
            k_dot: &self.k_dot,
            a_hat_dot: &self.a_hat_dot,
            norm: &self.norm,
        })?;
        Ok(())
    }

    /// The snapshot as JSON.
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a snapshot of numbers and strings serializes")
    }

    /// A snapshot from JSON; a file that is not one is [`SnapshotError::Corrupt`] (non-finite
    /// numbers cannot appear: JSON has none).
    #[cfg(feature = "serde")]
    pub fn from_json(text: &str) -> Result<Snapshot, SnapshotError> {
        serde_json::from_str(text).map_err(|e| SnapshotError::Corrupt(e.to_string()))
    }
}
