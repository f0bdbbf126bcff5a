"""Type stubs of the native module (built from mm-python/src by maturin)."""

from typing import List, Optional, Tuple

import numpy as np

__version__: str

class NativeModel:
    @property
    def name(self) -> str: ...
    @property
    def compiled(self) -> bool: ...
    @property
    def params(self) -> str: ...
    @property
    def q_names(self) -> List[str]: ...
    @property
    def z_names(self) -> List[str]: ...
    @property
    def u_names(self) -> List[str]: ...
    @property
    def q_units(self) -> List[str]: ...
    @property
    def base_map(self) -> np.ndarray: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def track(self) -> float: ...
    def param_names_of(self, params: str) -> List[str]: ...
    def param_values_of(self, params: str) -> np.ndarray: ...
    def inspect_json(self) -> str: ...
    def to_mjcf(self, held: bool = ..., timestep: float = ...) -> Tuple[str, List[str]]: ...
    def eval(
        self,
        q: np.ndarray,
        z: np.ndarray,
        zd: np.ndarray,
        zd_dot: np.ndarray,
        params: Optional[str] = None,
    ) -> dict[str, np.ndarray]: ...
    def control_terms(
        self,
        q: np.ndarray,
        z: np.ndarray,
        zd: np.ndarray,
        zd_dot: np.ndarray,
        e_z: Optional[np.ndarray] = None,
        a: Optional[np.ndarray] = None,
        params: Optional[str] = None,
    ) -> dict[str, np.ndarray]: ...
    def plant_terms(
        self,
        q: np.ndarray,
        z: np.ndarray,
        u: np.ndarray,
        a: Optional[np.ndarray] = None,
    ) -> np.ndarray: ...

def load(
    path: str, drive_wheels: Optional[List[str]] = None, params: str = "standard"
) -> NativeModel: ...

_Logs = List[Tuple[str, List[str], np.ndarray]]

def simulate_file(path: str, output: Optional[str] = None) -> Tuple[str, _Logs, str]: ...
def simulate_toml(
    text: str, dir: str, output: Optional[str] = None
) -> Tuple[str, _Logs, str]: ...
