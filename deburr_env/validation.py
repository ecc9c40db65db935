"""Argument checks shared by the configs and the env: one place that says what a valid number is."""

from __future__ import annotations

import math

from deburr_env.exceptions import ConfigError

import numpy as np

__all__ = ["check_integer", "check_number", "check_ranges"]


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


def check_ranges(config, ranges: dict[str, tuple[float, float]]) -> None:
    """Check each field ``name`` of a config with :func:`check_number` against ``ranges[name] = (lo, hi)``."""
    for name, (lo, hi) in ranges.items():
        check_number(f"{type(config).__name__}.{name}", getattr(config, name), lo, hi)
