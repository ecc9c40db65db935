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

Height search, where the action has a height: a blade that sits above or below the flash
meets no force at any normal offset (the flash is a slab about as thick as the blade's reach
in height; under severe cell errors the height miss reaches 2.5 mm). When the loop has pushed
the blade all the way in (``u ≤ -0.9 u_max``) and the force, through a 0.1 s low-pass, is
still under ``found_force_n``, the height is lost: the offset glides back to the rigid fit's
prediction and the height sweeps from the planned one up to ``search_span_mm`` and back (down to
``-search_below_mm``, 0 by default: the blade cuts just above the fixture plate) at
``search_rate_mm_s``,

    ḣ = d v_s,   d ← -d at h = h_max or h = -h_below,

until the force comes back; the force loop then resumes at that height, which is held for the
rest of the sole (the miss is rigid). Once the force has been on target at a height for 0.5 s
in all (a passing kerf crosses the target band for a step or two), that height is the flash's
and no search starts again: a cut that then meets no force misses along the normal, or has no
burr.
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
#: Time on target at one height that makes it the flash's [s]: no search after.
_CONFIRM_S = 0.5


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
        search_rate_mm_s: Height sweep speed while the blade is lost [mm/s]; 0 turns the search off.
        search_span_mm: How far the sweep goes above the planned height [mm].
        search_below_mm: How far it goes below [mm]: 0 by default, as the blade cuts just above the
            fixture plate (a sweep 2.5 mm down collided in 2 of 40 severe episodes, and no sole it
            saved needed a lower blade).
        found_force_n: A force above this ends the search [N]: flash alone reads 1-2 N.
    """

    target_force_n: float = 2.5
    gain_mm_s_per_n: float = 6.0
    max_rate_mm_s: float = 5.0
    travel_rate_mm_s: float = 10.0
    on_target_n: float = 0.5
    ridge_mm: float = 2.0
    ridge_deg: float = 1.0
    search_rate_mm_s: float = 2.0
    search_span_mm: float = 2.5
    search_below_mm: float = 0.0
    found_force_n: float = 1.0

    def __post_init__(self) -> None:
        check_ranges(self, {"target_force_n": (0.01, 100.0), "gain_mm_s_per_n": (0.0, 1e3),
                            "max_rate_mm_s": (0.0, 1e3), "travel_rate_mm_s": (0.0, 1e3), "on_target_n": (0.0, 100.0),
                            "ridge_mm": (1e-3, 1e3), "ridge_deg": (1e-3, 90.0), "search_rate_mm_s": (0.0, 1e3),
                            "search_span_mm": (0.0, 100.0), "search_below_mm": (0.0, 100.0),
                            "found_force_n": (0.0, 100.0)})


class ForceControl:
    """The force controller as a residual policy: call :meth:`on_reset` with the env after each reset.

    It reads the env's plan (``env.unwrapped.path``) and its documented action scaling and
    filter, which a cell's own controller knows; the observation gives the force and the
    segment. It needs an offset in the action (``"orientation+offset"`` or more); with a
    height in the action too it searches the height where the blade meets no flash.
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
        self._ff = 0.0  # [m], the predicted miss an agent or a map feeds forward; the loop's state is the rest
        tau = core.residual_filter_s
        self._gain = 1.0 - math.exp(-core.dt / tau) if tau > 0 else 1.0
        self._force = core.observation_structure["force_n"]
        self._segment = core.observation_structure["segment"]
        self._applied = core.observation_structure["offset"]
        self._height_slot = core.action_slot("height")
        self._search = self._height_slot is not None and cfg.search_rate_mm_s > 0
        self._height, self._sweep, self._searching = 0.0, 1.0, False  # [m], direction, lost
        self._on_target_here = 0  # control steps on target at this height: enough of them and it is the flash's
        self._confirm_steps = round(_CONFIRM_S / core.dt)
        self._height_own = 0.0  # its own share of the applied height, through the env's filter [action units]
        # The sweep turns at its ends, and never beyond what the action can apply.
        self._span = (-min(cfg.search_below_mm * 1e-3, core.max_height),
                      min(cfg.search_span_mm * 1e-3, core.max_height))
        # Lost and found read the force through 0.1 s: the arm's own jerks spike it for a step.
        self._force_lp, self._force_gain = 0.0, 1.0 - math.exp(-core.dt / 0.1)

    def feed_forward(self, offset_m: float) -> None:
        """Take ``offset_m`` [m, outward] as the miss predicted at the sample now (a residual on the loop's prediction).

        The controller's offset becomes ``u_ff + δ``: the force loop and the rigid fit act on ``δ``, the
        miss the feed-forward leaves, so a learned prediction of the cell's miss along the path reaches
        the blade as it is, and the loop still absorbs what the prediction gets wrong (as the
        run-to-run baseline's map and iterative learning control do). With no feed-forward (0), the
        controller is the plain one, bit for bit.
        """
        self._ff = float(offset_m)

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
            self._glide_to_fit(k)  # off the burr: so that the next cut starts where the rigid fit puts the root
        else:
            force = float(np.linalg.norm(state[self._force]))
            if self._searching:
                self._search_height(k, force)
            else:
                error = force - cfg.target_force_n
                rate = float(np.clip(cfg.gain_mm_s_per_n * error, -cfg.max_rate_mm_s, cfg.max_rate_mm_s)) * 1e-3
                # Anti-windup: the offset, feed-forward and all, stays within what the action can apply.
                self._offset = float(np.clip(self._offset + (rate + self._nudge) * core.dt,
                                             -core.max_offset - self._ff, core.max_offset - self._ff))
                if abs(error) < cfg.on_target_n:
                    self._fit.add(k, self._offset)
                    self._on_target_here += 1
                if self._search and self._on_target_here < self._confirm_steps:
                    self._force_lp += self._force_gain * (force - self._force_lp)
                    # All the way in and nothing: the blade is not at the flash's height.
                    self._searching = (self._ff + self._offset <= -0.9 * core.max_offset
                                       and self._force_lp < cfg.found_force_n)
        action = np.zeros(core.action_space.shape, np.float64)
        desired = np.clip((self._ff + self._offset) / core.max_offset, -1.0, 1.0)
        applied = float(state[self._applied][0])
        # Ahead of the residual filter, so that the applied offset is the controller's.
        action[self._slot] = applied + (desired - applied) / self._gain
        if self._height_slot is not None:
            # Led through a model of the filter on its own share alone, so that an agent's height adds to it
            # instead of being undone (the applied height holds both).
            desired = self._height / core.max_height
            command = float(np.clip(self._height_own + (desired - self._height_own) / self._gain, -1.0, 1.0))
            self._height_own += self._gain * (command - self._height_own)
            action[self._height_slot] = command
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def _glide_to_fit(self, k: int) -> None:
        """Move the offset toward the rigid fit's prediction at sample ``k`` (0 with no samples), at the travel rate."""
        step = self.config.travel_rate_mm_s * 1e-3 * self._env.dt
        predicted = self._fit.normal_miss(k)
        self._offset += float(np.clip(predicted - self._offset, -step, step)) + self._nudge * self._env.dt

    def _search_height(self, k: int, force_n: float) -> None:
        """One control step of the lost blade (module docstring): back to the fit, sweep the height."""
        core, cfg = self._env, self.config
        self._force_lp += self._force_gain * (force_n - self._force_lp)
        if self._force_lp > cfg.found_force_n:  # flash: the force loop takes over at this height
            self._searching = False
            return
        self._glide_to_fit(k)
        self._height += self._sweep * cfg.search_rate_mm_s * 1e-3 * core.dt
        self._on_target_here = 0
        low, high = self._span
        if not low < self._height < high:
            self._height, self._sweep = min(max(self._height, low), high), -self._sweep
