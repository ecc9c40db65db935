"""Closed-form inverse kinematics of the A0509: a whole path's joint angles in one vectorised call.

The A0509 is a 6R arm with a spherical wrist and no shoulder offset
(``docs/a0509_kinematics.md``: a2 = 0.409, d4 = 0.367, d6 = 0.124, d1 = 0.1555 m),
so Pieper's decoupling solves it exactly:

1. wrist centre ``p_w = p_flange - d6 · z_flange`` (J6's axis is the flange's z);
2. ``q1 = atan2(y_w, x_w)`` (shoulder ``s = +1``) or that plus π (``s = -1``); in the arm's
   vertical plane, with ``x = s · hypot(x_w, y_w)`` and ``h = z_w - d1``, the upper arm
   and forearm make angles ``q2`` and ``q2 + q3`` with the vertical:

   .. math:: x = a_2 \\sin q_2 + d_4 \\sin(q_2 + q_3), \\quad h = a_2 \\cos q_2 + d_4 \\cos(q_2 + q_3),

   so ``cos q3 = (x² + h² - a2² - d4²) / (2 a2 d4)``, ``q3 = e · acos(.)`` (elbow ``e = ±1``) and
   ``q2 = atan2(x, h) - atan2(d4 sin q3, a2 + d4 cos q3)``;
3. the wrist: with the joint origins' fixed rotations (Rx(π/2), Rx(-π/2), Rx(π/2)),
   ``R_36 Rx(-π/2) = Ry(-q4) Rz(q5) Ry(-q6)``, a Y-Z-Y Euler decomposition whose two
   answers (wrist ``w = ±1``) differ by ``(q4 + π, -q5, q6 + π)``.

:func:`joint_path` follows one branch from a start configuration, switches the
wrist where the continuous motion does (q5 through zero), and unwinds the joints
that turn more than once (J1, J2, J4-J6 have ±360° of travel), so its answer is
the configuration sequence a differential IK started there tracks, when the
arm can keep up. It costs about 1 ms for 2 000 poses, against 0.25 ms a pose for
a mink QP.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.sim.robot import urdf_flange_poses

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["A2_M", "D1_M", "D4_M", "D6_M", "ArmKinematics", "flange_ik"]

#: Link lengths of the A0509 [m] (DRCF DH table, ``docs/a0509_kinematics.md``).
D1_M, A2_M, D4_M, D6_M = 0.1555, 0.409, 0.367, 0.124


def _wrapped(d: NDArray[np.float64]) -> NDArray[np.float64]:
    return (d + np.pi) % (2 * np.pi) - np.pi


def flange_ik(T_base_flange: NDArray[np.float64], shoulder: int, elbow: int
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Both wrist solutions of one shoulder/elbow branch for ``(N, 4, 4)`` flange poses in the base frame [m].

    Returns:
        ``(q_a, q_b, reachable)``: ``(N, 6)`` joint angles [rad] of the wrist branches ``w = +1`` and
        ``w = -1`` (angles in (-π, π]), and whether the wrist centre is within the arm's reach (where it
        is not, the angles are those of the nearest stretched arm).
    """
    p = T_base_flange[:, :3, 3] - D6_M * T_base_flange[:, :3, 2]
    q1 = np.arctan2(p[:, 1], p[:, 0]) + (0.0 if shoulder > 0 else np.pi)
    x = shoulder * np.hypot(p[:, 0], p[:, 1])
    h = p[:, 2] - D1_M
    c3 = (x * x + h * h - A2_M**2 - D4_M**2) / (2 * A2_M * D4_M)
    reachable = np.abs(c3) <= 1.0
    q3 = elbow * np.arccos(np.clip(c3, -1.0, 1.0))
    q2 = np.arctan2(x, h) - np.arctan2(D4_M * np.sin(q3), A2_M + D4_M * np.cos(q3))
    # Columns of R_03 = Rz(q1) R_origin2 Rz(q2 + q3 + π/2), written out (batched 3x3 products cost more).
    c1, s1 = np.cos(q1), np.sin(q1)
    ct, st = np.cos(q2 + q3 + np.pi / 2), np.sin(q2 + q3 + np.pi / 2)
    x3 = np.stack([c1 * st, s1 * st, ct], axis=1)
    y3 = np.stack([c1 * ct, s1 * ct, -st], axis=1)
    z3 = np.stack([-s1, c1, np.zeros_like(c1)], axis=1)
    R06 = T_base_flange[:, :3, :3]
    # The entries of M = R_03^T R_06 Rx(-π/2) that the Y-Z-Y decomposition reads.
    m10 = np.einsum("ni,ni->n", y3, R06[:, :, 0])
    m11 = -np.einsum("ni,ni->n", y3, R06[:, :, 2])
    m12 = np.einsum("ni,ni->n", y3, R06[:, :, 1])
    m01 = -np.einsum("ni,ni->n", x3, R06[:, :, 2])
    m21 = -np.einsum("ni,ni->n", z3, R06[:, :, 2])
    b = np.arctan2(np.hypot(m10, m12), m11)
    a = np.arctan2(m21, -m01)
    c = np.arctan2(m12, m10)
    q_a = np.stack([q1, q2, q3, -a, b, -c], axis=1)
    q_b = np.stack([q1, q2, q3, -a + np.pi, -b, -c + np.pi], axis=1)
    return _wrapped(q_a), _wrapped(q_b), reachable


@dataclass(frozen=True)
class ArmKinematics:
    """The cell's arm as closed-form kinematics: the base pose and the tool's TCP on the flange.

    Attributes:
        T_world_base: Pose of the robot base in the world [m].
        T_flange_tcp: Pose of the ``tcp`` site in the flange (link_6) frame [m].
    """

    T_world_base: NDArray[np.float64]
    T_flange_tcp: NDArray[np.float64]

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> ArmKinematics:
        """Read the base and the TCP offset from the cell model (its ``base``, ``link_6`` and ``tcp``)."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)

        def pose(xpos, xmat):
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = np.asarray(xmat).reshape(3, 3), xpos
            return T

        base, flange, tcp = model.body("base").id, model.body("link_6").id, model.site("tcp").id
        T_flange = pose(data.xpos[flange], data.xmat[flange])
        T_tcp = pose(data.site_xpos[tcp], data.site_xmat[tcp])
        return cls(pose(data.xpos[base], data.xmat[base]), np.linalg.inv(T_flange) @ T_tcp)

    def joint_path(self, T_world_tcp: NDArray[np.float64], q_start: NDArray[np.float64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Joint angles ``(N, 6)`` [rad] that put the TCP at ``T_world_tcp`` ``(N, 4, 4)``, followed from ``q_start``.

        The shoulder and elbow branch and the first wrist branch are those of the solution nearest
        ``q_start`` at the first pose; after that the wrist takes, at each pose, the solution nearer the
        previous one, and every joint is unwound (continuous, and starting within π of ``q_start``).

        Returns:
            ``(q, reachable)``: the joint angles, and per pose whether it is within reach.
        """
        T_base_flange = np.linalg.inv(self.T_world_base) @ T_world_tcp @ np.linalg.inv(self.T_flange_tcp)
        best = None
        for shoulder in (1, -1):
            for elbow in (1, -1):
                qa, qb, ok = flange_ik(T_base_flange[:1], shoulder, elbow)
                for wrist, q in ((0, qa), (1, qb)):
                    d = float(np.abs(_wrapped(q[0] - q_start[:6])).sum())
                    if best is None or d < best[0]:
                        best = (d, shoulder, elbow, wrist)
        _, shoulder, elbow, wrist = best
        qa, qb, reachable = flange_ik(T_base_flange, shoulder, elbow)
        # Wrist branch per pose: keep the previous branch unless the other is nearer (q5 through zero).
        dist = lambda u, v: np.abs(_wrapped(u[:, 3:] - v[:, 3:])).sum(axis=1)  # noqa: E731
        stay_a, to_b_from_a = dist(qa[1:], qa[:-1]), dist(qb[1:], qa[:-1])
        stay_b, to_a_from_b = dist(qb[1:], qb[:-1]), dist(qa[1:], qb[:-1])
        switch_a = (to_b_from_a < stay_a).tolist()
        switch_b = (to_a_from_b < stay_b).tolist()
        branch = np.empty(len(qa), np.bool_)
        on_b = bool(wrist)
        branch[0] = on_b
        for k in range(1, len(qa)):  # a loop over booleans: about 0.2 µs a pose
            if (switch_b if on_b else switch_a)[k - 1]:
                on_b = not on_b
            branch[k] = on_b
        q = np.where(branch[:, None], qb, qa)
        q = np.unwrap(q, axis=0)
        q += 2 * np.pi * np.round((q_start[:6] - q[0]) / (2 * np.pi))
        return q, reachable

    def tcp_poses(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(N, 4, 4)`` TCP poses in the world [m] for ``(N, 6)`` joint angles [rad] (forward kinematics)."""
        return self.T_world_base @ urdf_flange_poses(q) @ self.T_flange_tcp
