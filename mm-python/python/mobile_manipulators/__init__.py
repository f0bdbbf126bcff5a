"""Mobile-manipulator dynamics and adaptive control, from Python.

The reduced model of a robot arm on a wheeled base ((2,0) differential drive, (3,0) omnidirectional
wheels) or on a fixed base,

    Q*(q) zdot + C*(q, z) z + D*(q) = B*(q) u,    qdot = Gbar(q) z,    z = (eta, qdot_r),

derived from a URDF or JSON description, with its regressor Y_k (linear in the inertial
parameters), the product forms of a control step, and the simulator of the adaptive controllers.

    >>> import numpy as np, mobile_manipulators as mm
    >>> model = mm.load("robots/rtr_2_0.urdf")
    >>> q = np.zeros((4, len(model.q_names))); z = np.ones((4, len(model.z_names)))
    >>> out = model.eval(q, z, z, np.zeros_like(z))
    >>> out["Q_star"].shape
    (4, 5, 5)

Every error (a bad description, a wrong shape, a non-finite value, a bad scenario key) raises
``ValueError`` with the one-line message the ``mm`` command line prints.
"""

from __future__ import annotations

import io
import json
import math
import warnings
import os
import shutil
import tempfile
from typing import Any, Dict, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native, _toml

__version__: str = _native.__version__

__all__ = ["Model", "Controller", "ControllerFault", "load", "simulate", "write_logs",
           "__version__"]

ControllerFault = _native.ControllerFault

ArrayLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]
PathLike = Union[str, "os.PathLike[str]"]


def _array(name: str, x: Any) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of its real numbers (integers included); a
    ValueError naming the input for anything else (strings, booleans, complex numbers)."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise ValueError(f"'{name}': not an array of numbers: {e}") from None
    if a.dtype.kind not in "fiu":
        raise ValueError(f"'{name}': not an array of real numbers (dtype {a.dtype})")
    return np.ascontiguousarray(a, dtype=np.float64)


def _optional(name: str, x: Any) -> Optional[np.ndarray]:
    return None if x is None else _array(name, x)


class Model:
    """A robot's reduced model (6)-(7), loaded by :func:`load`.

    Inputs are one state (1-D arrays: ``q`` of ``len(q_names)``, ``z``, ``zd`` and ``zd_dot``
    of ``len(z_names)``) or ``k`` states (2-D arrays with ``k`` rows). Outputs have a leading
    ``k`` dimension for 2-D inputs and none for 1-D inputs; matrices are ``(rows, columns)``.
    Batches are evaluated in parallel over states, without the GIL.
    """

    def __init__(self, native: "_native.NativeModel") -> None:
        self._m = native

    def __repr__(self) -> str:
        return (
            f"Model({self.name!r}, N={len(self.q_names)}, NZ={len(self.z_names)}, "
            f"NU={len(self.u_names)}, "
            f"params={self.params!r}, compiled={self.compiled})"
        )

    @property
    def name(self) -> str:
        """The robot's name."""
        return self._m.name

    @property
    def compiled(self) -> bool:
        """True when the model runs code compiled into the package (the paper's rtr_2_0);
        otherwise the generator's evaluator runs the same expressions."""
        return self._m.compiled

    @property
    def params(self) -> str:
        """The default parameter set (``"standard"`` or ``"base"``) of ``param_names``,
        ``param_values`` and Y_k."""
        return self._m.params

    @property
    def q_names(self) -> list:
        """Names of q: ``x``, ``y``, ``theta`` (none for a fixed base), then the joints."""
        return self._m.q_names

    @property
    def z_names(self) -> list:
        """Names of z: the drive wheels (right first), then the manipulator joints."""
        return self._m.z_names

    @property
    def u_names(self) -> list:
        """Names of u: the actuated joints (every wheel, then the manipulator joints); one more
        than z on a four-wheel mecanum base, whose fourth wheel's rate follows from the others."""
        return self._m.u_names

    @property
    def q_units(self) -> list:
        """Units of q (``m`` or ``rad``); z is in the same units per second."""
        return self._m.q_units

    @property
    def param_names(self) -> list:
        """Names of the default parameter set (10 per body for ``standard``, then the friction and
        actuator parameters ``<joint>.fv``, ``.fc``, ``.fo``, ``.Ia`` if the model has them; ``<body>.<p>``
        with p in m, mx, my, mz (mass times centre of mass), Ixx, Ixy, Iyy, Ixz, Iyz, Izz
        (inertia about the body frame's origin))."""
        return self._m.param_names_of(self.params)

    @property
    def param_values(self) -> np.ndarray:
        """The description's values of the default parameter set."""
        return self._m.param_values_of(self.params)

    @property
    def standard_param_names(self) -> list:
        """Names of the standard parameters."""
        return self._m.param_names_of("standard")

    @property
    def standard_param_values(self) -> np.ndarray:
        """The description's standard parameters."""
        return self._m.param_values_of("standard")

    @property
    def base_param_names(self) -> list:
        """Names of the base (minimal) parameters."""
        return self._m.param_names_of("base")

    @property
    def base_param_values(self) -> np.ndarray:
        """The description's base parameters."""
        return self._m.param_values_of("base")

    @property
    def base_map(self) -> np.ndarray:
        """The standard-to-base map K, ``(p_base, p)``: ``a_base = K @ a``."""
        return self._m.base_map

    @property
    def wheel_radius(self) -> float:
        """The wheel radius r (m; 0 for a fixed base)."""
        return self._m.wheel_radius

    @property
    def track(self) -> float:
        """The largest distance between two wheel centres (m): 2 b on a (2,0) platform, 0 for
        a fixed base."""
        return self._m.track

    def inspect(self) -> Dict[str, Any]:
        """What ``mm inspect --json`` prints: coordinates, wheels, locked joints, bodies,
        parameters, base parameters, the Property 2 check, operation counts and timings."""
        return json.loads(self._m.inspect_json())

    def identify(
        self,
        data: Any,
        method: str = "ols",
        friction: Optional[Union[str, Sequence[str]]] = None,
        cutoff: Optional[float] = None,
        output: Optional[PathLike] = None,
    ) -> Dict[str, Any]:
        """``mm identify --json`` on measured data: a pandas DataFrame or a dict of arrays
        with the CSV's column names (``t``, ``q:<joint>``, ``qd:<joint>``, ``qdd:<joint>``,
        ``tau:<joint>``; docs/guide/identification.md). ``method`` is ``ols``, ``wls`` or
        ``consistent``; ``friction`` the terms to identify with the inertial parameters
        (``"viscous,coulomb"`` or a list; ``"none"``); ``output`` writes the identified
        description as ``-o`` does. Returns the same fields and numbers as the command line.
        Errors raise ``ValueError`` with the command line's message."""
        return json.loads(self._m.identify(
            _csv_text(data), "data", method, cutoff, _terms(friction),
            None if output is None else os.fspath(output), None))

    def validate(
        self, data: Any, identified: PathLike, cutoff: Optional[float] = None
    ) -> Dict[str, Any]:
        """``mm identify --validate``: the torque RMSE of an identified description (one
        ``identify(..., output=...)`` wrote) on ``data``, against the description's."""
        return json.loads(self._m.identify(
            _csv_text(data), "data", "ols", cutoff, None, None, os.fspath(identified)))

    def to_mjcf(self, held: bool = False, timestep: float = 1e-3) -> str:
        """The robot as a MuJoCo model (MJCF text), what ``mm export ROBOT --mjcf`` writes: the
        model's bodies and inertias, the platform on a free joint named ``root`` (or, with
        ``held``, on slides ``x``, ``y`` and a hinge ``theta``: the model's own coordinates),
        wheels in contact with a ground plane, a motor per actuated joint. The export's
        warnings (what it approximated) are issued as ``UserWarning``."""
        xml, notes = self._m.to_mjcf(held, timestep)
        for n in notes:
            warnings.warn(n, stacklevel=2)
        return xml

    def eval(
        self,
        q: ArrayLike,
        z: ArrayLike,
        zd: ArrayLike,
        zd_dot: ArrayLike,
        params: Optional[str] = None,
    ) -> Dict[str, np.ndarray]:
        """The model's quantities at each state, with the keys of ``mm eval``'s JSON:
        ``G`` (Gbar, N x NZ), ``Q_star``, ``C_star``, ``D_star`` (NZ), ``F_star`` (NZ, the
        friction and offset forces at z; zero without friction terms), ``B_star``, ``C_k``
        and ``Y_k`` (NZ x P, in ``params``, default :attr:`params`), with e_z = z - zd, so
        that ``Y_k @ a = Q_star @ zd_dot + C_star @ zd + D_star + F*(zd) - C_k @ (z - zd)``,
        F*(zd) being ``F_star`` evaluated with z = zd."""
        return self._m.eval(
            _array("q", q), _array("z", z), _array("zd", zd), _array("zd_dot", zd_dot), params
        )

    def control_terms(
        self,
        q: ArrayLike,
        z: ArrayLike,
        zd: ArrayLike,
        zd_dot: ArrayLike,
        e_z: Optional[ArrayLike] = None,
        a: Optional[ArrayLike] = None,
        params: Optional[str] = None,
    ) -> Dict[str, np.ndarray]:
        """The product forms of one adaptive control step, without forming Y_k:
        ``Y_a = Y_k a`` (NZ), ``Y_t_e = Y_k^T e_z`` (P) and ``B_star`` (NZ x NU). ``e_z``
        defaults to z - zd; ``a`` (in ``params``) to the description's values, and may be one
        vector for every state or one per state."""
        return self._m.control_terms(
            _array("q", q),
            _array("z", z),
            _array("zd", zd),
            _array("zd_dot", zd_dot),
            _optional("e_z", e_z),
            _optional("a", a),
            params,
        )

    def plant_terms(
        self, q: ArrayLike, z: ArrayLike, u: ArrayLike, a: Optional[ArrayLike] = None
    ) -> np.ndarray:
        """The reduced forward dynamics ``zdot = Q*^-1 (B* u - C* z - D* - F*)`` for torques
        ``u`` (NU, one per entry of ``u_names``) and standard parameters ``a`` (the description's unless given)."""
        return self._m.plant_terms(
            _array("q", q), _array("z", z), _array("u", u), _optional("a", a)
        )


def load(
    path: PathLike, drive_wheels: Optional[Sequence[str]] = None, params: str = "standard"
) -> Model:
    """Loads a robot description (``.urdf``, or ``.json`` in the project's format) and
    derives its reduced model, as ``robot_model!`` does.

    ``drive_wheels`` names the wheel joints instead of the detected or described ones: the two
    drive wheels of a (2,0) platform (right wheel first), or the three or four wheels of a (3,0)
    one in q order, the three of eta first (the kind itself is set in the JSON description); ``params`` (``"standard"`` or ``"base"``) is the default parameter set.
    Raises ``ValueError`` with the description's one-line error."""
    wheels = None
    if drive_wheels is not None:
        try:
            wheels = None if isinstance(drive_wheels, str) else list(drive_wheels)
        except TypeError:
            wheels = None
        if wheels is None or not all(isinstance(w, str) for w in wheels):
            raise ValueError(
                "drive_wheels: give the platform's wheel joint names (two, right wheel first, "
                "on a (2,0) platform; three or four on a (3,0) one) "
                f"(got {type(drive_wheels).__name__})"
            )
    return Model(_native.load(os.fspath(path), wheels, params))


def _csv_text(data: Any) -> str:
    """Measured data (a DataFrame or a dict of equal-length arrays) as CSV text, every number
    written so that it reads back as the same float64."""
    if hasattr(data, "columns") and hasattr(data, "__getitem__"):
        names = [str(c) for c in data.columns]
        cols = [np.asarray(data[c], dtype=float) for c in data.columns]
    elif isinstance(data, Mapping):
        names = [str(k) for k in data]
        cols = [_array(k, v) for k, v in data.items()]
    else:
        raise ValueError(
            f"data: a pandas DataFrame or a dict of arrays by column name, not {type(data).__name__}"
        )
    if not cols:
        raise ValueError("data: no columns")
    lengths = {c.shape for c in cols}
    if len(lengths) != 1 or cols[0].ndim != 1:
        raise ValueError("data: every column a 1-D array of the same length "
                         f"(got shapes {sorted(lengths)})")
    bad = [n for n in names if "," in n or "\n" in n]
    if bad:
        raise ValueError(f"data: column name {bad[0]!r} has a comma or a line break")
    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    # %.17g: 17 significant digits, which read back as the same float64.
    np.savetxt(buf, np.column_stack(cols), fmt="%.17g", delimiter=",")
    return buf.getvalue()


def _terms(friction: Optional[Union[str, Sequence[str]]]) -> Optional[str]:
    if friction is None or isinstance(friction, str):
        return friction
    return ",".join(friction)


class Controller:
    """One controller of a scenario, built on a loaded model as ``mm simulate`` builds it, for
    a control loop of your own (a MuJoCo plant, a robot): call ``update`` at the control rate
    with the measured q and z; it returns the same command the Rust controller gives for the
    same measurements, bit for bit.

    ``scenario`` is a scenario file (TOML) or a dict with a scenario's tables: ``trajectory``,
    ``arm``, ``initial``, ``kinematic``, ``dynamic``, ``simulation``, and ``runs`` or
    ``algorithms`` (docs/guide/scenario-format.md). In a dict, ``robot`` defaults to the
    model's description; ``simulation`` defaults to sampled timing at ``control_rate``
    (the rate the gain rule and the limits are sized for); ``algorithm`` replaces the runs by
    one run of that algorithm (``adaptive``, ``adaptive_explicit``, ``adaptive_natural``,
    ``exact_linearization``, ``slotine_li_known``, ``kinematic``). ``run`` picks a run by name
    when the scenario has several.

    Faults (a non-finite measurement, a measured rate or position outside the description's
    limits, a singular B*) raise :class:`ControllerFault` with the Rust message; a bad
    scenario raises ``ValueError``. The object belongs to the thread that built it."""

    def __init__(
        self,
        model: Model,
        scenario: Union[PathLike, Mapping[str, Any]],
        run: Optional[str] = None,
        algorithm: Optional[str] = None,
        control_rate: Optional[float] = None,
    ) -> None:
        if not isinstance(model, Model):
            raise ValueError(f"model: a loaded Model (mm.load), not {type(model).__name__}")
        if isinstance(scenario, Mapping):
            s = dict(scenario)
            s.setdefault("robot", os.fspath(model._m.source()))
            if algorithm is not None:
                s.pop("runs", None)
                s["algorithms"] = [algorithm]
            if "simulation" in s:
                if control_rate is not None:
                    raise ValueError("control_rate: the scenario's simulation table gives the "
                                     "rate (simulation.control_rate)")
            else:
                rate = 1000.0 if control_rate is None else float(control_rate)
                if not (math.isfinite(rate) and rate > 0):
                    raise ValueError(f"control_rate: {rate}: must be finite and > 0 (Hz)")
                s["simulation"] = {
                    "t_end": 1.0, "integrator": "rk4", "dt": 1.0 / rate,
                    "log_interval": 1.0 / rate, "control_rate": rate,
                }
            self._c = _native.NativeController(
                model._m, os.getcwd(), text=_toml.dumps(s), run=run
            )
        elif isinstance(scenario, (str, bytes)) or hasattr(scenario, "__fspath__"):
            if algorithm is not None or control_rate is not None:
                raise ValueError("algorithm, control_rate: give them in a dict scenario; a file "
                                 "names its runs and its rate")
            self._c = _native.NativeController(
                model._m, os.getcwd(), file=os.fsdecode(scenario), run=run
            )
        else:
            raise ValueError(
                f"scenario: a TOML file's path or a dict, not {type(scenario).__name__}"
            )
        self._out = np.zeros(self._c.command_len())

    @property
    def algorithm(self) -> str:
        """The controller's algorithm."""
        return self._c.algorithm()

    @property
    def command_kind(self) -> str:
        """``"torque"`` (u, one per ``Model.u_names``) or ``"velocity"`` (the kinematic law's
        wheel and joint rates)."""
        return self._c.command_kind()

    def update(
        self, t: float, q: ArrayLike, z: ArrayLike, out: Optional[np.ndarray] = None
    ) -> np.ndarray:
        """The command at time ``t`` (s) for the measured ``q`` (N) and ``z`` (NZ): between
        two updates the adaptive state advances by the time elapsed with the rates held from
        the previous one, as a sampled controller does. Written into ``out`` when given (a
        float64 array of the command's length); else into a new array."""
        q = _array("q", q)
        z = _array("z", z)
        if q.ndim != 1 or z.ndim != 1:
            raise ValueError("q and z: one state (1-D arrays)")
        if out is None:
            out = np.empty_like(self._out)
        elif not (isinstance(out, np.ndarray) and out.dtype == np.float64
                  and out.flags.c_contiguous and out.flags.writeable
                  and out.shape == self._out.shape):
            raise ValueError(f"out: a writeable C-contiguous float64 array of shape "
                             f"{self._out.shape}")
        self._c.update(float(t), q, z, out)
        return out

    def record(self) -> None:
        """Records the last update's sample (its time, measurement, command, errors, e_z, K,
        V, a_hat) for :func:`write_logs`, which writes the runs as ``mm simulate`` does. V and
        the powers are against the description's parameters."""
        self._c.record()

    def state(self) -> Dict[str, Any]:
        """The adaptive state: ``t`` (of the last update, None before the first), ``k`` (K),
        ``a_hat``, ``k_dot``, ``a_hat_dot`` (the rates held from the last update) and ``norm``
        (the normalized step's column norms), as arrays."""
        return self._c.state()

    def restore(self, state: Mapping[str, Any]) -> None:
        """Restores a state ``state()`` returned (lengths and values checked)."""
        try:
            args = [state["t"]] + [_array(k, state[k]) for k in
                                   ("k", "a_hat", "k_dot", "a_hat_dot", "norm")]
        except KeyError as e:
            raise ValueError(f"state: missing {e}") from None
        self._c.restore(*args)

    def reset_clock(self) -> None:
        """Forgets the time of the last update: after a pause, the next update integrates
        nothing."""
        self._c.reset_clock()


def write_logs(
    controllers: Sequence[Controller], output: PathLike, wall_seconds: float = 0.0
) -> Dict[str, Any]:
    """Writes the runs the controllers recorded (:meth:`Controller.record`; one scenario's
    runs on one model) into ``output`` as ``mm simulate`` writes them: ``<run>.csv`` with the
    same columns, the figures and ``summary.json``, whose content it returns."""
    natives = [c._c for c in controllers]
    return json.loads(_native.write_outputs(natives, os.fspath(output), float(wall_seconds)))


def _result(native: Any) -> Dict[str, Any]:
    summary, logs, output = native
    return {
        "algorithms": {
            name: {col: np.ascontiguousarray(table[:, j]) for j, col in enumerate(header)}
            for name, header, table in logs
        },
        "summary": json.loads(summary),
        "output": output,
    }


def simulate(
    scenario: Union[PathLike, Mapping[str, Any]], output: Optional[PathLike] = None
) -> Dict[str, Any]:
    """Runs a scenario as ``mm simulate`` does: a TOML file, or a dict with the same keys
    (``robot``, ``trajectory``, ``arm``, ``initial``, ``dynamic``, ``simulation``, ...; paths
    relative to the current directory).

    Returns ``{"algorithms": {run: {column: array}}, "summary": dict, "output": dir}``: per
    run the CSV log's columns (``t``, ``x``, ``e_x``, ``u1``, ``K1``, ``q:<joint>``, ...) as
    arrays, the summary (``summary.json``), and the directory where the logs, figures and
    summary were written (``output``; for a dict without ``output``, a new temporary
    directory)."""
    out = None if output is None else os.fspath(output)
    if isinstance(scenario, Mapping):
        text = _toml.dumps(scenario)
        temporary = None
        if out is None and "output" not in scenario:
            out = temporary = tempfile.mkdtemp(prefix="mm-simulate-")
        try:
            return _result(_native.simulate_toml(text, os.getcwd(), out))
        except ValueError:
            if temporary is not None:
                shutil.rmtree(temporary, ignore_errors=True)
            raise
    if not isinstance(scenario, (str, bytes)) and not hasattr(scenario, "__fspath__"):
        raise ValueError(
            f"scenario: a TOML file's path or a dict, not {type(scenario).__name__}"
        )
    return _result(_native.simulate_file(os.fsdecode(scenario), out))
