from deburr_env.lfd.depth_fit import HANDLE_RADIUS_M, _model_depth, depth_samples, refine_with_depth
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
from deburr_env.lfd.metrics import ADD_S_THRESHOLD_M, add_s
from deburr_env.lfd.pose_dataset import SPLIT_SEEDS, PoseDatasetConfig, _cell_samples
from deburr_env.lfd.pose_estimate import _point_line_residuals
from deburr_env.sim.camera import CameraIntrinsics

import numpy as np
import pytest
from scipy.spatial.transform import Rotation


def _x(T):
    return np.r_[Rotation.from_matrix(T[:3, :3]).as_rotvec(), T[:3, 3]]


def test_a_ray_meets_the_handle_on_its_front_surface():
    # The handle's axis along camera x, 0.4 m ahead: the ray through its axis meets it r nearer.
    x = np.r_[Rotation.from_euler("y", 90, degrees=True).as_rotvec(), 0.0, 0.0, 0.4]
    rays = np.array([[0.0, 0.0, 1.0], [0.0, 0.003 / 0.4, 1.0], [0.0, 0.1, 1.0]])
    s = _model_depth(x, rays, np.array([True, True, True]))
    assert s[0] == pytest.approx(0.4 - HANDLE_RADIUS_M, abs=1e-9)
    assert 0.4 - HANDLE_RADIUS_M < s[1] < 0.4  # off the axis: the surface curves away
    assert s[2] == pytest.approx(0.4 / (1 + 0.1 ** 2), rel=1e-6)  # a miss: the closest approach


@pytest.fixture(scope="module")
def rendered():
    # Cells no split uses, rendered with the D435i's depth.
    samples = [_cell_samples((SPLIT_SEEDS["test"] + 950_000 + i, PoseDatasetConfig(poses_per_cell=3), True))
               for i in range(3)]
    out = {k: np.concatenate([s[k] for s in samples]) for k in ("image", "depth", "T_cam_tool", "keypoints")}
    out["K"] = [CameraIntrinsics().K] * len(out["image"])
    return out


def test_depth_on_the_rendered_handle_matches_the_model(rendered):
    for T, kp, depth, K in zip(rendered["T_cam_tool"], rendered["keypoints"], rendered["depth"], rendered["K"]):
        px, z, on_handle, clear = depth_samples(depth, kp)
        rays = np.c_[(px - K[:2, 2]) / np.diag(K)[:2], np.ones(len(px))]
        res_mm = 1e3 * (_model_depth(_x(T), rays, on_handle) - z)
        # the first samples are on the handle's bottom, which the fist (on its top) leaves in view:
        # they agree to about the camera's noise; the hand hides the rest with something nearer
        assert np.median(np.abs(res_mm[clear])) < 1.5, res_mm
        assert np.all(res_mm[on_handle] > -3.0), res_mm


def test_depth_puts_a_tool_placed_wrongly_along_the_line_of_sight_back(rendered):
    for T, kp, depth, K in zip(rendered["T_cam_tool"], rendered["keypoints"], rendered["depth"], rendered["K"]):
        T_off = T.copy()
        T_off[:3, 3] *= 1 + 0.025 / np.linalg.norm(T[:3, 3])  # 25 mm farther: the keypoints barely move
        assert add_s(T, T_off) > ADD_S_THRESHOLD_M
        x, used, _ = refine_with_depth(_x(T_off), lambda y: _point_line_residuals(y, K, kp), K, depth, kp)
        assert used >= 5
        T_fit = np.eye(4)
        T_fit[:3, :3], T_fit[:3, 3] = Rotation.from_rotvec(x[:3]).as_matrix(), x[3:]
        assert add_s(T, T_fit) < 0.3 * ADD_S_THRESHOLD_M


def test_no_depth_leaves_the_colour_pose():
    kp = np.array([[300.0, 300.0], [305, 290], [310, 300], [300, 290], [320, 250], [330, 200], [340, 160]])
    x0 = np.r_[0.1, 0.2, 0.3, 0.0, 0.0, 0.4]
    K = np.array([[615.0, 0, 320], [0, 615, 240], [0, 0, 1]])
    x, used, cost = refine_with_depth(x0, lambda y: _point_line_residuals(y, K, kp), K,
                                      np.zeros((480, 640), np.uint16), kp)
    assert used == 0 and np.array_equal(x, x0) and cost == np.inf
    assert len(KEYPOINTS_TOOL) == len(kp)


def test_a_blade_seen_past_means_the_pose_is_too_near(rendered):
    from deburr_env.lfd.depth_fit import blade_seen_beyond

    flagged = {"true": 0, "nearer": 0, "farther": 0}
    for T, kp, depth, K in zip(rendered["T_cam_tool"], rendered["keypoints"], rendered["depth"], rendered["K"]):
        for name, dz in (("true", 0.0), ("nearer", -0.05), ("farther", 0.05)):
            T_moved = T.copy()
            T_moved[:3, 3] *= 1 + dz / np.linalg.norm(T[:3, 3])
            flagged[name] += blade_seen_beyond(T_moved, K, depth, kp)
    n = len(rendered["image"])
    assert flagged["true"] == 0 and flagged["nearer"] >= n - 1, flagged
    assert flagged["farther"] == 0  # read nearer than the model: perhaps a finger in front, not a contradiction
    assert not blade_seen_beyond(rendered["T_cam_tool"][0], rendered["K"][0], np.zeros((480, 640), np.uint16),
                                 rendered["keypoints"][0])  # no depth read: nothing to say
