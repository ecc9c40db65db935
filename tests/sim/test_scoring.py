"""Scores without the env: path errors on the true roots, clamp-free burrs."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.geometry.burrs import points_on_outline
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.cutting import CuttingModel
from deburr_env.sim.scoring import SCORE_KEYS, clamp_free_burrs, episode_scores, path_errors_mm

import numpy as np
import pytest

T = np.eye(4)
T[:3, 3] = (0.1, 0.4, 0.02)


def _root_points_world(wp, k, offset_mm=0.0):
    b = wp.burrs[k]
    p, n = points_on_outline(wp.nominal_mm, np.linspace(b.s0_mm, b.s1_mm, 40))
    p = p + offset_mm * n
    return np.c_[p * 1e-3, np.zeros(len(p))] + T[:3, 3]


def test_cut_points_on_a_root_have_no_path_error_and_an_offset_shows_as_is():
    wp = make_workpiece(2)
    assert path_errors_mm(_root_points_world(wp, 0), wp, T).max() < 0.02
    np.testing.assert_allclose(path_errors_mm(_root_points_world(wp, 0, 1.5), wp, T), 1.5, atol=0.05)
    assert len(path_errors_mm(np.zeros((0, 3)), wp, T)) == 0


def test_a_keep_out_zone_on_a_root_makes_that_burr_not_clamp_free():
    wp = make_workpiece(2)
    assert clamp_free_burrs(wp, T, ()).all()
    x, y, _ = _root_points_world(wp, 1)[20]
    free = clamp_free_burrs(wp, T, ((x, y, 0.01),))
    assert not free[1] and free.sum() == len(wp.burrs) - 1


def test_episode_scores_of_an_uncut_sole():
    wp = make_workpiece(3)
    s = episode_scores(CuttingModel(wp).scores(), wp, T, (), np.zeros((0, 3)), [], [])
    assert set(s) == set(SCORE_KEYS)
    assert s["removed_burr_fraction"] == 0.0 and s["gouge_mm2"] == 0.0 and s["burr_mm2"] > 0
    assert s["removed_clamp_free_fraction"] == pytest.approx(0.0) and s["tracking_error_mm"] == 0.0
