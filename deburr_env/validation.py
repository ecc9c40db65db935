"""Argument checks shared by the configs and the env: one place that says what a valid number is."""

from __future__ import annotations

import math

from deburr_env.exceptions import ConfigError

import numpy as np

__all__ = ["MAX_SEED", "check_integer", "check_interval", "check_number", "check_ranges"]


#: The largest reset seed a command or a suite takes: what an int64 holds (rows, arrays, JSON readers).
MAX_SEED = 2**63 - 1

def check_number(name: str, value, lo: float = -math.inf, hi: float = math.inf) -> float:
    """``value`` as a float when it is a finite real number (not a bool) in [lo, hi]; else a ConfigError naming it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) or not (
            math.isfinite(value) and lo <= value <= hi):
        raise ConfigError(f"{name}={value!r} must be a finite number in [{lo}, {hi}]")
    return float(value)


def check_integer(name: str, value, lo: int, hi: int | None = None) -> int:
    """``value`` as an int when it is an integer (not a bool) in [lo, hi]; else a ConfigError naming it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < lo or (
            hi is not None and value > hi):
        bound = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise ConfigError(f"{name}={value!r} must be an integer {bound}")
    return int(value)


def check_interval(name: str, value, lo: float, hi: float, integer: bool = False) -> tuple:
    """``value`` as a ``(min, max)`` tuple when it is two finite numbers (integers with ``integer``) with
    ``lo <= min <= max <= hi``; else a ConfigError naming it and what it takes."""
    kind = "integers" if integer else "numbers"
    number = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    ok = isinstance(value, (tuple, list, np.ndarray)) and len(value) == 2 and all(
        isinstance(v, number) and not isinstance(v, (bool, np.bool_)) and math.isfinite(v) for v in value)
    if not ok or not (lo <= value[0] <= value[1] <= hi):
        raise ConfigError(f"{name}={value!r} must be a range [min, max] of two finite {kind} with "
                          f"{lo} <= min <= max <= {hi} (in YAML, e.g. {name.rsplit('.', 1)[-1]}: [{lo}, {hi}])")
    return tuple(value)


def check_ranges(config, ranges: dict[str, tuple[float, float]]) -> None:
    """Check each field ``name`` of a config with :func:`check_number` against ``ranges[name] = (lo, hi)``."""
    for name, (lo, hi) in ranges.items():
        check_number(f"{type(config).__name__}.{name}", getattr(config, name), lo, hi)
