"""The IK's QP: mink.solve_ik's, term for term, assembled in place."""

from __future__ import annotations

from deburr_env.control.ik import IKController, IKFailure

import mink
import mujoco
import numpy as np
import pytest


def _target(ik: IKController, T: np.ndarray) -> None:
    wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(wxyz, np.ascontiguousarray(T[:3, :3]).ravel())
    ik.tcp_task.set_target(mink.SE3(np.r_[wxyz, T[:3, 3]]))


def test_the_in_place_qp_answers_what_mink_solve_ik_answers_bit_for_bit(scene):
    ik = IKController(scene.model)
    rng = np.random.default_rng(0)
    home = ik.configuration.q.copy()
    site = scene.model.site("tcp").id
    for _ in range(50):
        # Near the limits too, where the position rows bind; targets a few mm to cm away.
        ik.configuration.update(home + rng.normal(0.0, 0.3, home.shape))
        T = np.eye(4)
        T[:3, :3] = ik.configuration.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = ik.configuration.data.site_xpos[site] + rng.normal(0.0, 0.02, 3)
        _target(ik, T)
        for dt in (0.02, 0.002):
            expected = mink.solve_ik(configuration=ik.configuration, tasks=ik._tasks, dt=dt, solver="daqp",
                                     limits=ik.limits)
            assert np.array_equal(ik._solve_qp(dt), expected)


def test_an_infeasible_qp_is_an_ik_failure(scene, monkeypatch):
    ik = IKController(scene.model)
    _target(ik, np.eye(4))
    import deburr_env.control.ik as ik_module

    monkeypatch.setattr(ik_module.daqp, "solve", lambda *args: (np.zeros(6), 0.0, -1, {}))
    with pytest.raises(IKFailure, match="no solution"):
        ik.solve(ik.configuration.q.copy(), np.eye(4), 0.02)
