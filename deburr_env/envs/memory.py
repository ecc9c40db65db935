"""What the observation remembers of an episode (``history > 0``): a running estimate of the cell's miss and the last
decisions.

A residual agent must infer errors it never sees (hand–eye, plate, TCP: a rigid miss of the
whole sole and a height miss of the blade against the burr slab) from what the cell senses.
One observation holds the force of one control step; these blocks hold what the episode so
far tells, built from the flange F/T sensor and the applied residual alone:

* ``estimate_mm`` (4): the rigid miss fitted to the normal offsets at which the force was on
  the root (:class:`~deburr_env.residual.rigid_miss.RigidMissFit`, the force controller's
  own estimate), predicted at the current sample along the normal and along the tangent [mm];
  the mean height of the cutting force's line of action on the tool [mm]; and the fit's
  sample count [hundreds].
* ``history`` (5 per decision, most recent first): per past decision, the mean force
  magnitude [N], the mean applied normal and height offsets [mm], and the burr parted and the
  sole gouged [cm²].

The force's line of action: for a force ``F`` at a point ``r`` of the tool, the sensor reads
``τ = r × F``, so ``F × τ = r |F|² - F (F · r)`` and ``r⊥ = F × τ / |F|²`` is the point of
that line nearest the sensor. The cutting force is nearly horizontal and the tool nearly
vertical, so ``r⊥`` along the sensor's z is how far down the tool the kerf cuts: where the
blade meets the slab, which the height miss moves.
"""

from __future__ import annotations

from deburr_env.planning.toolpath import CUT, ToolPath
from deburr_env.residual.rigid_miss import RigidMissFit

import numpy as np
from numpy.typing import NDArray

__all__ = ["ESTIMATE_SIZE", "HISTORY_FIELDS", "EpisodeMemory"]

#: Entries of the ``estimate_mm`` block.
ESTIMATE_SIZE = 4
#: Entries per decision of the ``history`` block.
HISTORY_FIELDS = 5


class EpisodeMemory:
    """Running estimate and decision history of one env (filled in place, no allocation per step).

    Args:
        decisions: Past decisions kept in the ``history`` block.
        target_force_n: Force at which the kerf is on the root [N] (the force controller's target).
        on_target_n: A sample counts as on the root within this of ``target_force_n`` [N].
        contact_min_n: Least force whose line of action is averaged [N] (below it, noise dominates).
    """

    def __init__(self, decisions: int, target_force_n: float = 2.5, on_target_n: float = 0.5,
                 contact_min_n: float = 0.5) -> None:
        self.decisions = int(decisions)
        self.target_force_n, self.on_target_n, self.contact_min_n = target_force_n, on_target_n, contact_min_n
        self._ring = np.zeros((self.decisions, HISTORY_FIELDS))
        self._sum = np.zeros(HISTORY_FIELDS)
        self._fit: RigidMissFit | None = None

    def reset(self, path: ToolPath) -> None:
        """Start a new path (an episode, or its second pass): forget everything."""
        self._fit = RigidMissFit(path.T_base_burr) if len(path) else None
        self._ring[:] = 0.0
        self._sum[:] = 0.0
        self._steps = 0
        self._contact_sum, self._contact_n = 0.0, 0

    def record(self, k: int, segment: int, wrench: NDArray[np.float64], offset_m: float, height_m: float,
               separated_mm2: float, gouge_mm2: float) -> None:
        """One control step: the path sample, its segment, the F/T reading (sensor frame), the applied offsets [m],
        what the kerf parted and gouged [mm²]."""
        force = wrench[:3]
        magnitude = float(np.sqrt(force @ force))
        s = self._sum
        s[0] += magnitude
        s[1] += offset_m * 1e3
        s[2] += height_m * 1e3
        s[3] += separated_mm2 * 0.01
        s[4] += gouge_mm2 * 0.01
        self._steps += 1
        if segment != CUT or self._fit is None:
            return
        if abs(magnitude - self.target_force_n) < self.on_target_n:
            self._fit.add(k, offset_m)
        if magnitude > self.contact_min_n:
            lever_z = force[0] * wrench[4] - force[1] * wrench[3]  # (F × τ)_z
            self._contact_sum += float(lever_z) / (magnitude * magnitude) * 1e3
            self._contact_n += 1

    def end_decision(self) -> None:
        """Close the agent's decision: its means join the history, most recent first."""
        if not self.decisions:
            return
        self._ring[1:] = self._ring[:-1]
        self._ring[0] = self._sum
        self._ring[0, :3] /= max(self._steps, 1)
        self._sum[:] = 0.0
        self._steps = 0

    def fill(self, estimate: NDArray[np.float32], history: NDArray[np.float32], k: int) -> None:
        """Write the blocks at path sample ``k`` into the observation's slices."""
        fit = self._fit
        if fit is None:
            estimate[:] = 0.0
        else:
            estimate[0] = fit.normal_miss(k) * 1e3
            estimate[1] = fit.tangent_miss(k) * 1e3
            estimate[3] = fit.samples * 0.01
        estimate[2] = self._contact_sum / self._contact_n if self._contact_n else 0.0
        history[:] = self._ring.ravel()
