"""Exceptions raised by SoleDeburr.

Every error derives from :class:`DeburrError`. Messages name the bad value,
what is valid, and how to fix it.
"""

from __future__ import annotations

__all__ = [
    "ActionError",
    "ConfigError",
    "DeburrError",
    "InputError",
    "OutlineError",
    "PlacementError",
    "ReachError",
    "ViewError",
    "WeightsError",
]


class DeburrError(Exception):
    """Root of every SoleDeburr error."""


class ConfigError(DeburrError, ValueError):
    """A configuration value is out of its valid range or of the wrong type."""


class ActionError(DeburrError, ValueError):
    """An action has the wrong shape or holds NaN or inf."""


class InputError(DeburrError, ValueError):
    """An array handed to a stage has the wrong shape or dtype, or holds NaN or inf."""


class OutlineError(DeburrError, ValueError):
    """An outline is not a closed, simple, plausibly sized polygon."""


class PlacementError(DeburrError):
    """No placement of the sole satisfies the view and reach constraints."""


class ViewError(PlacementError):
    """The sole (with its burrs) would leave the home view of the wrist camera."""


class ReachError(PlacementError):
    """Part of the outline would be out of the arm's reach."""


class WeightsError(DeburrError):
    """A weights file is missing, corrupt, or does not fit its network."""
