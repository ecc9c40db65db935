"""The handle's apparent width: its prediction, its reading on rendered frames, and what it adds to the colour fit."""

from __future__ import annotations

from deburr_env.lfd.depth_fit import HANDLE_RADIUS_M
from deburr_env.lfd.handle_width import MIN_PROFILES, measure_handle_widths, predicted_widths
from deburr_env.lfd.metrics import add_s
from deburr_env.lfd.pose_dataset import SPLIT_SEEDS, PoseDatasetConfig, _cell_samples
from deburr_env.lfd.pose_estimate import PoseEstimator
from deburr_env.sim.camera import CameraIntrinsics

import numpy as np
import pytest


@pytest.fixture(scope="module")
def fresh():
    """12 frames of cells no split uses, with their truth."""
    samples = [_cell_samples((SPLIT_SEEDS["test"] + 920_000 + i, PoseDatasetConfig(poses_per_cell=4), True))
               for i in range(3)]
    return {k: np.concatenate([s[k] for s in samples]) for k in ("image", "T_cam_tool", "keypoints")}


def test_a_handle_across_the_view_is_2_f_r_over_z_wide():
    K = CameraIntrinsics().K
    for z in (0.25, 0.4, 0.8):
        R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # tool z along the camera's x
        t = np.array([-0.1, 0.0, z])  # the handle's axis through the principal ray at depth z
        w = predicted_widths(R, t, K, np.array([[K[0, 2], K[1, 2]]]))
        assert w[0] == pytest.approx(2 * K[1, 1] * HANDLE_RADIUS_M / z, rel=(HANDLE_RADIUS_M / z) ** 2 + 1e-6)


def test_a_handle_that_tilts_away_narrows_along_its_axis():
    K = CameraIntrinsics().K
    c, s = np.cos(0.6), np.sin(0.6)
    R = np.c_[[s, 0.0, -c], [0.0, 1.0, 0.0], [c, 0.0, s]]  # tool z 34 deg into the view
    t = np.array([-0.05, 0.0, 0.3])
    near, far = t + 0.02 * R[:, 2], t + 0.12 * R[:, 2]
    px = np.array([(K @ p)[:2] / p[2] for p in (near, far)])
    w = predicted_widths(R, t, K, px)
    assert w[1] < w[0]
    assert w[0] / w[1] == pytest.approx(far[2] / near[2], rel=0.02)


def test_on_rendered_frames_the_width_read_is_the_true_one(fresh):
    K = CameraIntrinsics().K
    ratios = []
    for image, T, kp in zip(fresh["image"], fresh["T_cam_tool"], fresh["keypoints"]):
        widths = measure_handle_widths(image, kp)  # along the true axis
        if len(widths):
            ratios.append(np.median(widths.widths_px / predicted_widths(T[:3, :3], T[:3, 3], K, widths.centres_px)))
    assert len(ratios) >= 9, ratios
    assert abs(np.median(ratios) - 1.0) < 0.02 and np.percentile(np.abs(np.array(ratios) - 1.0), 75) < 0.05, ratios


def test_no_handle_no_width():
    kp = np.array([[300.0, 200.0]] * 4 + [[300.0, 240.0], [340.0, 240.0], [380.0, 240.0]])
    assert len(measure_handle_widths(np.full((480, 640, 3), 90, np.uint8), kp)) == 0  # a blank frame
    assert len(measure_handle_widths(np.zeros((480, 640, 3), np.uint8), np.full((7, 2), 300.0))) == 0  # no axis
    off = kp + (0.0, 300.0)  # the axis below the image
    assert len(measure_handle_widths(np.zeros((480, 640, 3), np.uint8), off)) == 0
    assert MIN_PROFILES >= 3


def test_the_width_brings_the_colour_pose_nearer(fresh):
    errors = {}
    for on in (False, True):
        poses = PoseEstimator(handle_width=on).estimate(fresh["image"])
        errors[on] = np.array([add_s(T, p.T_cam_tool) for T, p in zip(fresh["T_cam_tool"], poses)])
    assert np.median(errors[True]) < 0.75 * np.median(errors[False]), errors
    with pytest.raises(Exception, match="handle_width"):
        PoseEstimator(handle_width="yes")
