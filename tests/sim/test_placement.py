"""Placements: full-circle yaw, always in the home view and in reach; clear errors otherwise."""

from __future__ import annotations

import math

from deburr_env.exceptions import ReachError, ViewError
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.camera import project_points
from deburr_env.sim.placement import Placement, ReachModel, check_placement, sample_placement, workpiece_points_world

import numpy as np
import pytest


def test_sampled_placements_cover_the_circle_and_stay_in_view(scene):
    Tc, intr = scene.T_world_cam_home, scene.config.intrinsics
    yaws = []
    for seed in range(30):
        wp = make_workpiece(seed)
        pl = sample_placement(wp, np.random.default_rng(seed), centre=scene.config.layout.plate_centre,
                              plate_z=scene.plate_z, intrinsics=intr, T_world_cam=Tc)
        uv = project_points(intr, Tc, workpiece_points_world(wp, pl.T_world_sole(scene.plate_z)))
        assert np.all(uv >= 0) and np.all(uv[:, 0] <= 640) and np.all(uv[:, 1] <= 480)
        assert not ReachModel().unreachable(workpiece_points_world(wp, pl.T_world_sole(scene.plate_z))).any()
        yaws.append(pl.yaw)
    hist, _ = np.histogram(yaws, bins=4, range=(0, 2 * math.pi))
    assert (hist > 0).all()


def test_a_sole_outside_the_view_raises_view_error(scene):
    wp = make_workpiece(0)
    with pytest.raises(ViewError, match="leave the home view"):
        check_placement(wp, Placement(0.3, 0.513, 0.0), plate_z=scene.plate_z,
                        intrinsics=scene.config.intrinsics, T_world_cam=scene.T_world_cam_home)


def test_a_sole_out_of_reach_raises_reach_error(scene):
    wp = make_workpiece(0)
    with pytest.raises(ReachError, match="reach"):
        check_placement(wp, Placement(-0.017, 0.513, 0.0), plate_z=scene.plate_z,
                        intrinsics=scene.config.intrinsics, T_world_cam=scene.T_world_cam_home,
                        reach=ReachModel(arm_length=0.5))
