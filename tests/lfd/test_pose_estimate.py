import shutil

from deburr_env.exceptions import ConfigError, WeightsError
from deburr_env.lfd.metrics import ADD_S_THRESHOLD_M, add_s
from deburr_env.lfd.pose_dataset import SPLIT_SEEDS, PoseDatasetConfig, _cell_samples
from deburr_env.lfd.pose_estimate import PoseEstimator
from deburr_env.lfd.pose_training import NETWORKS
from deburr_env.paths import WEIGHTS_DIR

import numpy as np
import pytest


@pytest.fixture(scope="module")
def estimator():
    return PoseEstimator()


def test_the_shipped_networks_find_the_tool_in_freshly_rendered_frames(estimator):
    # Cells no split uses: far above the test split's seeds. docs/results/lfd.md gives the chain's ADD-S
    # (about half the frames); this checks that the shipped networks place the tool, which
    # broken or mismatched weights do not (their keypoints land tens of pixels off).
    samples = [_cell_samples((SPLIT_SEEDS["test"] + 900_000 + i, PoseDatasetConfig(poses_per_cell=4), True))
               for i in range(3)]
    images = np.concatenate([s["image"] for s in samples])
    truth = np.concatenate([s["T_cam_tool"] for s in samples])
    keypoints = np.concatenate([s["keypoints"] for s in samples])
    poses = estimator.estimate(images)
    tip_px = [np.linalg.norm(p.keypoints_px[0] - k[0]) for p, k in zip(poses, keypoints)]
    assert np.median(tip_px) < 2.0 and np.mean(np.array(tip_px) < 5.0) >= 0.75, tip_px
    errors = [add_s(T, p.T_cam_tool) for T, p in zip(truth, poses)]
    assert np.median(errors) < 2 * ADD_S_THRESHOLD_M and np.mean(np.array(errors) <= ADD_S_THRESHOLD_M) >= 0.25
    assert all(np.isfinite(p.T_cam_tool).all() for p in poses)


def test_with_the_depth_image_the_shipped_chain_places_the_tool_within_add_s(estimator):
    # Fresh cells (no split uses them) with the D435i's depth: colour alone passes about 70 % of
    # such poses (docs/results/lfd.md); the depth fit fixes where along the line of sight the tool is.
    samples = [_cell_samples((SPLIT_SEEDS["test"] + 910_000 + i, PoseDatasetConfig(poses_per_cell=4), True))
               for i in range(3)]
    images, depths = np.concatenate([s["image"] for s in samples]), np.concatenate([s["depth"] for s in samples])
    truth = np.concatenate([s["T_cam_tool"] for s in samples])
    errors = np.array([add_s(T, p.T_cam_tool) for T, p in zip(truth, estimator.estimate(images, depths))])
    assert np.mean(errors <= ADD_S_THRESHOLD_M) >= 0.9 and np.median(errors) < 0.5 * ADD_S_THRESHOLD_M, errors


def test_depths_that_do_not_match_the_images_are_refused(estimator):
    images = np.zeros((2, 480, 640, 3), np.uint8)
    with pytest.raises(ConfigError, match="uint16"):
        estimator.estimate(images, np.zeros((2, 480, 640), np.float32))
    with pytest.raises(ConfigError, match="aligned"):
        estimator.estimate(images, np.zeros((1, 480, 640), np.uint16))


def test_wrong_images_are_refused(estimator):
    with pytest.raises(ConfigError, match="480, 640, 3"):
        estimator.estimate(np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ConfigError, match="uint8"):
        estimator.estimate(np.zeros((480, 640, 3), np.float32))


def test_missing_or_corrupt_weights_are_named(tmp_path):
    for name in NETWORKS.values():
        for suffix in (".safetensors", ".json"):
            shutil.copy(WEIGHTS_DIR / name.replace(".safetensors", suffix), tmp_path)
    pose = tmp_path / NETWORKS["pose"]
    data = bytearray(pose.read_bytes())
    data[-10] ^= 0xFF
    pose.write_bytes(bytes(data))
    with pytest.raises(WeightsError, match="sha256"):
        PoseEstimator(tmp_path)
    (tmp_path / NETWORKS["locator"].replace(".safetensors", ".json")).unlink()
    with pytest.raises(WeightsError, match="manifest"):
        PoseEstimator(tmp_path)


def _projected(T, K):
    from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL

    p = T[:3, :3] @ KEYPOINTS_TOOL.T + T[:3, 3:4]
    return ((K @ p)[:2] / p[2]).T


def test_estimates_that_cannot_be_right_are_flagged():
    from deburr_env.lfd.pose_estimate import POSE_FLAGS, pose_flags
    from deburr_env.sim.camera import CameraIntrinsics

    K = CameraIntrinsics().K
    T = np.eye(4)
    T[:3, 3] = (0.0, 0.0, 0.4)  # 0.4 m in front of the lens, on the optical axis
    kp = _projected(T, K)
    assert pose_flags(T, kp, 0.8, K) == ()
    behind = T.copy()
    behind[2, 3] = -0.09  # the silent failure: 9 cm behind the camera
    assert "behind-camera" in pose_flags(behind, kp, 0.8, K)
    off = kp.copy()
    off[0] = (700.0, 200.0)  # a keypoint past the right edge
    assert pose_flags(T, off, 0.8, K) == ("off-image",)
    side = T.copy()
    side[0, 3] = 0.5  # the pose itself puts the tool beside the image
    assert "off-image" in pose_flags(side, kp, 0.8, K)
    assert pose_flags(T, kp, 13.5, K) == ("far-from-keypoints",)
    assert pose_flags(T, kp, float("nan"), K) == ("far-from-keypoints",)
    assert set(pose_flags(behind, off, 13.5, K)) <= set(POSE_FLAGS)


def test_the_shipped_chain_flags_what_its_thresholds_say_and_no_pose_it_got_right(estimator):
    samples = [_cell_samples((SPLIT_SEEDS["test"] + 920_000 + i, PoseDatasetConfig(poses_per_cell=4), True))
               for i in range(2)]
    images = np.concatenate([s["image"] for s in samples])
    truth = np.concatenate([s["T_cam_tool"] for s in samples])
    from deburr_env.lfd.demonstration import tool_in_view

    in_view = tool_in_view(estimator.K, truth)  # the dataset's keypoint labels are clipped to the image
    poses = estimator.estimate(images)
    for p, T, seen in zip(poses, truth, in_view):
        assert ("far-from-keypoints" in p.flags) == (p.reprojection_px > estimator.max_reprojection_px)
        assert ("behind-camera" in p.flags) == (p.T_cam_tool[2, 3] < estimator.min_depth_m)
        if seen and add_s(T, p.T_cam_tool) <= ADD_S_THRESHOLD_M:
            assert p.valid, p.flags  # no false alarm on a pose within ADD-S of a tool in view
    assert sum(p.valid for p in poses) >= len(poses) // 2
    with pytest.raises(ConfigError, match="max_reprojection_px"):
        PoseEstimator(max_reprojection_px=-1.0)
