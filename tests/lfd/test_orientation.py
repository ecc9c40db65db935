import json

from deburr_env.exceptions import WeightsError
from deburr_env.lfd.demonstration import DemonstrationConfig, record_demonstration
from deburr_env.lfd.expert_motion import ExpertMotionConfig
from deburr_env.lfd.metrics import rotation_error_deg
from deburr_env.lfd.orientation import (
    LearnedOrientation,
    TooFewFramesError,
    learn_orientation,
    load_learned_orientation,
    nearest_burr_frame,
    save_learned_orientation,
)

import numpy as np
import pytest

STILL = DemonstrationConfig(frames=12, motion=ExpertMotionConfig(drift_deg=0.0, tremor_deg=0.0, tremor_mm=0.0))


def test_the_burr_frame_of_a_root_point_is_found(demo):
    d = record_demonstration(11, STILL, demo, render=False)
    for T in d.T_world_burr[::4]:
        found = nearest_burr_frame(d.draw, T[:3, 3] + 0.001 * T[:3, 2])  # 1 mm above the root
        assert np.linalg.norm(found[:3, 3] - T[:3, 3]) < 2e-4
        assert rotation_error_deg(found[:3, :3], T[:3, :3]) < 1.0


def test_true_tool_poses_give_back_the_experts_orientation(demo):
    videos = []
    for seed in (11, 12):
        d = record_demonstration(seed, STILL, demo, render=False)
        videos.append((d.draw, d.T_world_cam, d.T_cam_tool, np.zeros(len(d.T_cam_tool))))
    learned = learn_orientation(videos, min_frames=5)
    assert rotation_error_deg(learned.R, d.T_prime_expert[:3, :3]) < 0.5
    assert learned.frames_used == (12, 12) and learned.frames_flagged == (0, 0)
    assert learned.spread_deg < 0.5 and learned.spread_p90_deg >= learned.spread_deg
    with pytest.raises(TooFewFramesError, match="0 of 12 frames kept"):
        learn_orientation([(d.draw, d.T_world_cam, d.T_cam_tool, np.full(12, 9.0))], min_frames=5)
    with pytest.raises(TooFewFramesError, match="fewer than min_frames=20"):
        learn_orientation(videos)  # 12 frames a video: too few to rest T' on by default


def test_flagged_frames_are_refused_not_averaged(demo):
    d = record_demonstration(11, STILL, demo, render=False)
    wrong = d.T_cam_tool.copy()
    wrong[:4, :3, :3] = wrong[:4, :3, :3] @ np.diag([1.0, -1.0, -1.0])  # 4 frames turned half a turn
    valid = np.ones(12, bool)
    valid[:4] = False  # ... and flagged by the estimator
    kept = learn_orientation([(d.draw, d.T_world_cam, wrong, np.zeros(12), valid)], min_frames=5)
    assert kept.frames_used == (8,) and kept.frames_flagged == (4,)
    assert rotation_error_deg(kept.R, d.T_prime_expert[:3, :3]) < 0.5 and kept.spread_p90_deg < 0.5
    with pytest.raises(TooFewFramesError, match="4 flagged"):
        learn_orientation([(d.draw, d.T_world_cam, wrong, np.zeros(12), valid)], min_frames=10)


def test_the_recorder_reports_the_frames_whose_tool_leaves_the_view(demo):
    from deburr_env.lfd.demonstration import tool_in_view

    d = record_demonstration(11, STILL, demo, render=False)
    assert d.in_view.shape == (12,) and d.in_view.dtype == bool
    moved = d.T_cam_tool.copy()
    moved[5:, 0, 3] += 1.0  # a metre to the side from frame 5 on
    seen = tool_in_view(d.K, moved)
    assert seen[:5].tolist() == d.in_view[:5].tolist() and not seen[5:].any()
    assert set(d.frames_lost.tolist()) == set(np.flatnonzero(~d.in_view).tolist())


def test_the_learned_file_is_checked(tmp_path):
    R = np.eye(3)[[1, 0, 2]] * np.array([1, 1, -1])  # a proper rotation
    learned = LearnedOrientation(R, R, R[None], (1,), (1,))
    path = save_learned_orientation(tmp_path / "t.json", learned, {"command": "test"})
    assert np.allclose(load_learned_orientation(path)[0], R)
    doc = json.loads(path.read_text())
    doc["R"][0][0] = 0.5
    path.write_text(json.dumps(doc))
    with pytest.raises(WeightsError, match="sha256"):
        load_learned_orientation(path)
    path.write_text("{")
    with pytest.raises(WeightsError, match="not a learned-orientation"):
        load_learned_orientation(path)
    with pytest.raises(WeightsError, match="not found"):
        load_learned_orientation(tmp_path / "missing.json")


def test_the_tip_on_the_root_recovers_a_pose_from_its_keypoints(demo):
    from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
    from deburr_env.lfd.orientation import pose_with_tip_on_root
    from deburr_env.sim.camera import CameraIntrinsics

    from scipy.spatial.transform import Rotation

    d = record_demonstration(11, STILL, demo, render=False)
    K = CameraIntrinsics().K
    T_true = d.T_cam_tool[3]
    p = KEYPOINTS_TOOL @ T_true[:3, :3].T + T_true[:3, 3]
    kp = (p @ K.T)[:, :2] / p[:, 2:]
    start = T_true.copy()
    start[:3, :3] = Rotation.from_rotvec(np.radians([8.0, -6.0, 5.0])).as_matrix() @ T_true[:3, :3]
    start[:3, 3] += [0.01, -0.005, 0.02]  # 2 cm off: the nearest root point is found again
    T, rms = pose_with_tip_on_root(d.draw, d.T_world_cam, K, kp, start)
    assert rms < 0.05
    assert rotation_error_deg(T[:3, :3], T_true[:3, :3]) < 0.1
    assert np.linalg.norm(T[:3, 3] - T_true[:3, 3]) < 3e-4
