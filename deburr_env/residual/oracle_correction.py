"""The ceiling of a residual agent: the correction that cancels the drawn cell errors, read from the simulator.

It is privileged (it reads the episode's :class:`~deburr_env.sim.cell_errors.CellErrors`,
which no agent sees) and exists to measure how much a residual can win. At every path
sample ``k`` whose burr frame sits at the believed root point ``p_b``:

* the true point the cell meant is ``p_t``: ``p_b`` seen through the believed calibration,
  read with the true one on the true cut plane (the inverse of what the home image did);
* the real blade tip sits ``R_tcp · δ`` off the calibrated TCP (``δ`` the TCP error);
* the offset actions cancel the outward-normal and (with ``"orientation+offset+height"``)
  the vertical part of ``p_t - p_b - R_tcp δ`` (the tangential part moves the cut along itself);
* each action leads the env's residual filter, so that the applied residual is the correction;
* the rotation action cancels the blade's tilt: ``r = R_burr_tcp · (-tilt)``, so that
  ``R_burr · Exp(r) · R_burr_tcp · R_tilt = R_burr · R_burr_tcp``.
"""

from __future__ import annotations

from deburr_env.exceptions import ConfigError
from deburr_env.sim.camera import backproject_to_plane, project_points
from deburr_env.sim.cell_errors import belief_map, believed_camera

import numpy as np
from numpy.typing import NDArray

__all__ = ["OracleCorrection", "correction_offsets_m"]


class OracleCorrection:
    """A residual policy with the truth: call :meth:`on_reset` with the env after each reset, then ``policy(obs)``."""

    def __init__(self) -> None:
        self._actions: NDArray[np.float32] | None = None
        self._env = None

    def on_reset(self, env) -> None:
        """Work out the whole episode's actions from the env's path and drawn errors."""
        core = env.unwrapped
        if core.action_slot("offset") is None:
            raise ConfigError("oracle-correction needs an offset in the action: action_mode 'orientation+offset', "
                              "'orientation+offset+height', 'turn+offset+height' or 'offset'")
        e, path = core.cell_errors, core.path
        offsets_m, along, p_b, normal, true_ring = _offsets(core)
        R_burr_tcp = core._T_burr_tcp[:, :3, :3]
        r = -np.einsum("kij,j->ki", R_burr_tcp, e.tcp_tilt)
        # About z: turn the edge from the believed tangent to the true outline's tangent where it cuts
        # (a tangential miss on a curve turns the tangent by miss / radius).
        hit = p_b[:, :2] + along[:, None] * normal[:, :2]
        r[:, 2] += _tangent_turn(true_ring[:, :2], hit, path.T_base_burr[:, :2, 0])
        full = np.clip(np.c_[r / core.max_residual, offsets_m / [core.max_offset, core.max_height]],
                       -1.0, 1.0)
        #: ``(K, 5)``: the correction at each path sample, every residual component (the env's
        #: ``RESIDUAL_COMPONENTS``), in action units; what the privileged policy makes the arm apply.
        self.corrections = full
        self._actions = full[:, core._components].astype(np.float32)
        self._env = core
        # Held for action_repeat control steps, the filter closes 1 - (1 - g)^n of the gap.
        self._lead = 1.0 - (1.0 - core._filter_gain) ** core.action_repeat

    def __call__(self, obs) -> NDArray[np.float32]:
        if self._actions is None:
            raise ConfigError("OracleCorrection: call on_reset(env) after each reset")
        core = self._env
        k = min(core._k, len(self._actions) - 1)
        # Ahead of the residual filter, so that the applied residual is the correction at this step.
        applied = core._residual[core._components]
        return np.clip(applied + (self._actions[k] - applied) / self._lead, -1.0, 1.0).astype(np.float32)


def correction_offsets_m(env) -> NDArray[np.float64]:
    """``(K, 2)``: the privileged correction's outward-normal and vertical offsets at each path sample [m], before
    any bound (the env's ``max_offset_mm`` and ``max_height_mm`` clip them into the action)."""
    return _offsets(env.unwrapped)[0]


def _offsets(core):
    """The offsets ``(K, 2)`` [m] and what the turn reuses: the normal hit distances, the believed root points,
    the normals and the true outline ring (world)."""
    e, sc, path = core.cell_errors, core.scene, core.path
    T_bel, intr_bel = believed_camera(e, sc.T_world_cam_home, sc.config.intrinsics)
    # The burr frame's origin is the believed root point (on the believed cut plane); the TCP
    # target is a fixed offset from it, so the whole target must move by that point's miss.
    p_b = path.T_base_burr[:, :3, 3]
    uv = project_points(intr_bel, T_bel, p_b)
    p_t = backproject_to_plane(sc.config.intrinsics, sc.T_world_cam_home, uv, core._z_cut)
    tip = np.einsum("kij,j->ki", path.T_base_tcp[:, :3, :3], e.tcp_offset_m)
    normal, up = path.T_base_burr[:, :3, 1], path.T_base_burr[:, :3, 2]
    # Along the normal: from where the normal line through the target meets the believed outline to
    # where it meets the true one (on a curve, the normal part of the miss alone is off by about
    # tangential miss² / 2 radius); the planner's own offsets from the outline (the leads) stay.
    wp, T = core.workpiece, core._T_world_sole
    true_ring = np.c_[wp.nominal_mm * 1e-3, np.zeros(len(wp.nominal_mm))] @ T[:3, :3].T + T[:3, 3]
    true_ring[:, 2] = core._z_cut
    seen_ring = belief_map(e, sc.T_world_cam_home, sc.config.intrinsics)(true_ring, core._believed_z_cut)
    # The normal lines reach past the largest offset the action can apply (15 mm at least).
    reach = max(0.015, 1.5 * core.max_offset)
    along = (_normal_hits(true_ring[:, :2], p_b[:, :2], normal[:, :2], reach)
             - _normal_hits(seen_ring[:, :2], p_b[:, :2], normal[:, :2], reach))
    projected = np.einsum("ki,ki->k", p_t - p_b, normal)
    along = np.where(np.isfinite(along), along, projected)
    offsets = np.stack([along - np.einsum("ki,ki->k", tip, normal), np.einsum("ki,ki->k", p_t - p_b - tip, up)],
                       axis=1)
    return offsets, along, p_b, normal, true_ring


def _normal_hits(ring_xy: NDArray[np.float64], p_xy: NDArray[np.float64], n_xy: NDArray[np.float64],
                 reach_m: float = 0.015) -> NDArray[np.float64]:
    """Signed distance [m] along each normal line ``p + s n`` to its nearest crossing of the closed ring (nan: none)."""
    import shapely

    outline = shapely.LinearRing(ring_xy)
    lines = shapely.linestrings(np.stack([p_xy - reach_m * n_xy, p_xy + reach_m * n_xy], axis=1))
    hits = shapely.intersection(lines, outline)
    out = np.full(len(p_xy), np.nan)
    for i, h in enumerate(hits):
        if h.is_empty:
            continue
        s = (shapely.get_coordinates(h) - p_xy[i]) @ n_xy[i]
        out[i] = s[np.argmin(np.abs(s))]
    return out


def _tangent_turn(ring_xy: NDArray[np.float64], p_xy: NDArray[np.float64], t_xy: NDArray[np.float64],
                  step_m: float = 0.0005) -> NDArray[np.float64]:
    """Angle [rad] about z from each direction ``t`` to the ring's tangent nearest ``p`` (either way round)."""
    import shapely

    outline = shapely.LineString(np.vstack([ring_xy, ring_xy[:1]]))
    d = shapely.line_locate_point(outline, shapely.points(p_xy))
    a = shapely.get_coordinates(shapely.line_interpolate_point(outline, np.maximum(d - step_m, 0.0)))
    b = shapely.get_coordinates(shapely.line_interpolate_point(outline, np.minimum(d + step_m, outline.length)))
    v = b - a
    v[np.einsum("ki,ki->k", v, t_xy) < 0] *= -1.0  # the ring runs the other way round
    return np.arctan2(t_xy[:, 0] * v[:, 1] - t_xy[:, 1] * v[:, 0], np.einsum("ki,ki->k", t_xy, v))
