"""Scenario dictionaries as TOML text, for the same parser and checks as `mm simulate` (TOML
writes nan and inf, which JSON cannot carry, so a non-finite value gets the key's own message)."""

from __future__ import annotations

import math
from typing import Any, List, Mapping

import numpy as np


def _plain(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, tuple):
        return list(x)
    return x


def _key(k: Any) -> str:
    k = str(k)
    if k and all(c.isalnum() or c in "_-" for c in k):
        return k
    return _string(k)


def _string(s: str) -> str:
    out = ['"']
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or c == "\x7f":
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def _value(key: str, v: Any) -> str:
    v = _plain(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if hasattr(v, "__fspath__"):
        return _string(str(v.__fspath__()))
    if isinstance(v, list):
        return "[" + ", ".join(_value(f"{key}[{i}]", x) for i, x in enumerate(v)) + "]"
    if isinstance(v, Mapping):
        items = ", ".join(f"{_key(k)} = {_value(f'{key}.{k}', x)}" for k, x in v.items())
        return "{" + items + "}"
    raise ValueError(f"scenario: {key}: {type(v).__name__} is not a scenario value")


def dumps(scenario: Mapping[str, Any]) -> str:
    """The scenario as TOML: scalars first, then tables, then arrays of tables (`runs`)."""
    head: List[str] = []
    tables: List[str] = []
    for k, v in scenario.items():
        v = _plain(v)
        if isinstance(v, Mapping):
            tables.append(f"\n[{_key(k)}]")
            tables += [f"{_key(f)} = {_value(f'{k}.{f}', x)}" for f, x in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            for i, t in enumerate(v):
                tables.append(f"\n[[{_key(k)}]]")
                tables += [f"{_key(f)} = {_value(f'{k}[{i}].{f}', x)}" for f, x in t.items()]
        else:
            head.append(f"{_key(k)} = {_value(str(k), v)}")
    return "\n".join(head + tables) + "\n"
