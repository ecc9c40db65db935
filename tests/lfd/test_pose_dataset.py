from deburr_env.exceptions import ConfigError
from deburr_env.lfd.pose_dataset import (
    CROP_SIZE,
    CROP_WINDOW,
    SPLIT_SEEDS,
    PoseDatasetConfig,
    _cell_samples,
    crop_at,
    generate_pose_dataset,
    load_pose_dataset,
)
from deburr_env.lfd.pose_training import crop_targets

import numpy as np
import pytest


def test_the_crop_maps_image_pixels_as_documented():
    image = np.zeros((480, 640, 3), np.uint8)
    image[200:204, 300:304] = 255  # a 4 px square, centre (301.5, 201.5)
    crop, origin = crop_at(image, np.array([310.0, 190.0]))
    s = CROP_SIZE / CROP_WINDOW
    expected = (np.array([301.5, 201.5]) - origin + 0.5) * s - 0.5
    ys, xs = np.nonzero(crop[..., 0])
    w = crop[ys, xs, 0].astype(float)
    assert np.allclose([np.average(xs, weights=w), np.average(ys, weights=w)], expected, atol=0.05)


def test_samples_are_deterministic_and_their_labels_consistent():
    cfg = PoseDatasetConfig(poses_per_cell=2)
    a = _cell_samples((SPLIT_SEEDS["test"] + 7, cfg, True))
    b = _cell_samples((SPLIT_SEEDS["test"] + 7, cfg, True))
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    K = np.array([[615.0, 0, 320], [0, 615.0, 240], [0, 0, 1]])
    # keypoints = K (R x + t): recomputed from the stored pose
    from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
    from deburr_env.sim.camera import CameraIntrinsics

    K = CameraIntrinsics().K
    for T, kp in zip(a["T_cam_tool"], a["keypoints"]):
        p = KEYPOINTS_TOOL @ T[:3, :3].T + T[:3, 3]
        assert np.allclose((p @ K.T)[:, :2] / p[:, 2:], kp)
    q = crop_targets({"keypoints": a["keypoints"], "origin": a["origin"]})
    assert np.all((q > -20) & (q < CROP_SIZE + 20))  # the tool is in its crop
    # The crop is the full frame's window.
    crop, origin = crop_at(a["image"][0], a["origin"][0] + CROP_WINDOW // 2)
    assert np.array_equal(crop, a["crop"][0]) and np.array_equal(origin, a["origin"][0])


def test_bad_requests_and_files_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="split"):
        generate_pose_dataset("holdout", 10, tmp_path)
    with pytest.raises(ConfigError, match="deburr-lfd data"):
        load_pose_dataset(tmp_path / "train.npz")
    (tmp_path / "val.npz").write_bytes(b"not an npz")
    with pytest.raises(ConfigError, match="not a pose dataset"):
        load_pose_dataset(tmp_path / "val.npz")
