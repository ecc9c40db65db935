"""``force-control``: a classical closed loop that holds the blade on the burr root by the cutting force.

The thesis names a force control algorithm as the way to absorb the cell's errors; this is
one, built from what a real cell senses (the flange F/T sensor, the plan it runs), never
from the drawn errors. Along a cut, the kerf reads three force levels
(:mod:`~deburr_env.sim.cutting_force`): nothing outside the burr, about ``G_c t`` in flash
alone, ``κ`` times that in the sole body, and values in between while the kerf straddles
the root. Holding a force between the first two levels therefore holds the kerf on the root.

Admittance on the normal offset ``u`` [m] (outward positive), while the path is in a cut:

    u̇ = clip(k (F - F*), -v_max, v_max)

with ``F`` the magnitude of the measured force: below the target the blade moves in, above
it out. Each action leads the env's residual filter (the env documents it), so that the
applied offset is the controller's.

The errors of a cell are mostly a rigid miss of the whole sole (hand–eye, plate, TCP), so
what the loop learned on one burr is worth keeping for the next: the offsets held where the
force was on target are fitted, by ridge least squares, with a planar rigid motion
``u(p, n) = n · (t + ω ẑ × (p - c))`` of the believed path (``t`` the shift [m], ``ω`` the
rotation [rad], ``c`` the path's centre: :class:`~deburr_env.residual.rigid_miss.RigidMissFit`),
and every cut starts from that prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.exceptions import ConfigError
from deburr_env.planning.toolpath import CUT
from deburr_env.residual.rigid_miss import RigidMissFit
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray

__all__ = ["ForceControl", "ForceControlConfig"]

#: How far apart the offsets are where the force is on target, along one cut [mm] (the kerf's
#: dither about the root): the noise of the rigid fit's samples.
_ON_ROOT_SCATTER_MM = 0.2


@dataclass(frozen=True)
class ForceControlConfig:
    """Settings of the force controller.

    Attributes:
        target_force_n: ``F*``, the force held [N]: between the force of flash alone (1-2 N for
            1-2 mm flash at the default ``G_c``) and of sole body alone (3 times that).
        gain_mm_s_per_n: ``k``, offset speed per newton of force error [mm/s/N].
        max_rate_mm_s: ``v_max``, the fastest offset change in a cut [mm/s]: well below the cutting
            speed (20 mm/s), for the edge's motion to stay within the angle at which it cuts.
        travel_rate_mm_s: The fastest offset change off the burr, toward the rigid fit's prediction [mm/s].
        on_target_n: A sample counts as on the root (for the rigid fit) within this of ``F*`` [N].
        ridge_mm: Expected size of the cell's shift, the prior of the rigid fit [mm].
        ridge_deg: Expected size of its rotation [deg].
    """

    target_force_n: float = 2.5
    gain_mm_s_per_n: float = 6.0
    max_rate_mm_s: float = 5.0
    travel_rate_mm_s: float = 10.0
    on_target_n: float = 0.5
    ridge_mm: float = 2.0
    ridge_deg: float = 1.0

    def __post_init__(self) -> None:
        check_ranges(self, {"target_force_n": (0.01, 100.0), "gain_mm_s_per_n": (0.0, 1e3),
                            "max_rate_mm_s": (0.0, 1e3), "travel_rate_mm_s": (0.0, 1e3), "on_target_n": (0.0, 100.0),
                            "ridge_mm": (1e-3, 1e3), "ridge_deg": (1e-3, 90.0)})


class ForceControl:
    """The force controller as a residual policy: call :meth:`on_reset` with the env after each reset.

    It reads the env's plan (``env.unwrapped.path``) and its documented action scaling and
    filter, which a cell's own controller knows; the observation gives the force and the
    segment. It needs an offset in the action (``"orientation+offset"`` or more).
    """

    def __init__(self, config: ForceControlConfig | None = None) -> None:
        self.config = config or ForceControlConfig()
        self._env = None

    def on_reset(self, env) -> None:
        """Take the new episode's plan; forget the last sole's offsets."""
        core = env.unwrapped
        slot = core.action_slot("offset")
        if slot is None:
            raise ConfigError("force-control needs an offset in the action: action_mode 'orientation+offset', "
                              "'orientation+offset+height', 'turn+offset+height' or 'offset'")
        self._env, self._slot = core, slot
        path = core.path
        cfg = self.config
        self._n_samples = len(path)
        self._fit = RigidMissFit(path.T_base_burr, _ON_ROOT_SCATTER_MM * 1e-3, cfg.ridge_mm * 1e-3,
                                 math.radians(cfg.ridge_deg))
        self._offset = 0.0  # [m], outward
        self._nudge = 0.0  # [m/s], the rate an agent adds (set-point residual)
        tau = core.residual_filter_s
        self._gain = 1.0 - math.exp(-core.dt / tau) if tau > 0 else 1.0
        self._force = core.observation_structure["force_n"]
        self._segment = core.observation_structure["segment"]
        self._applied = core.observation_structure["offset"]

    def nudge(self, rate_m_s: float) -> None:
        """Add ``rate_m_s`` [m/s] to the offset's rate from the next call on (a residual on the set-point).

        The push goes into the controller's own offset, so its force loop takes it as its state
        instead of pushing back against an offset added after it (Residual Feedback Learning,
        Ranjbar et al. 2021).
        """
        self._nudge = float(rate_m_s)

    def __call__(self, obs) -> NDArray[np.float32]:
        if self._env is None:
            raise ConfigError("ForceControl: call on_reset(env) after each reset")
        core, cfg = self._env, self.config
        state = obs["state"] if isinstance(obs, dict) else obs
        if not self._n_samples:  # nothing planned: nothing to hold
            return np.zeros(core.action_space.shape, np.float32)
        k = min(core._k, self._n_samples - 1)
        in_cut = int(np.argmax(state[self._segment])) == CUT
        if not in_cut:
            # Off the burr, glide toward where the rigid fit puts the root, so that the next cut starts there.
            step = cfg.travel_rate_mm_s * 1e-3 * core.dt
            predicted = self._fit.normal_miss(k)
            self._offset += float(np.clip(predicted - self._offset, -step, step)) + self._nudge * core.dt
        else:
            force = float(np.linalg.norm(state[self._force]))
            error = force - cfg.target_force_n
            rate = float(np.clip(cfg.gain_mm_s_per_n * error, -cfg.max_rate_mm_s, cfg.max_rate_mm_s)) * 1e-3
            # Anti-windup: the offset stays within what the action can apply.
            self._offset = float(np.clip(self._offset + (rate + self._nudge) * core.dt,
                                         -core.max_offset, core.max_offset))
            if abs(error) < cfg.on_target_n:
                self._fit.add(k, self._offset)
        action = np.zeros(core.action_space.shape, np.float64)
        desired = np.clip(self._offset / core.max_offset, -1.0, 1.0)
        applied = float(state[self._applied][0])
        # Ahead of the residual filter, so that the applied offset is the controller's.
        action[self._slot] = applied + (desired - applied) / self._gain
        return np.clip(action, -1.0, 1.0).astype(np.float32)
