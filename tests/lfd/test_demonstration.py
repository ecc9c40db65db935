from deburr_env.lfd.demonstration import DemonstrationConfig, record_demonstration, tool_pixels
from deburr_env.lfd.expert_motion import ExpertMotionConfig
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL, pose_hand_tool
from deburr_env.sim.camera import CameraIntrinsics, project_points

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

STILL = DemonstrationConfig(frames=12, motion=ExpertMotionConfig(drift_deg=0.0, tremor_deg=0.0, tremor_mm=0.0))


def test_one_seed_gives_one_demonstration(demo):
    a = record_demonstration(5, DemonstrationConfig(frames=20), demo, render=False)
    b = record_demonstration(5, DemonstrationConfig(frames=20), demo, render=False)
    c = record_demonstration(6, DemonstrationConfig(frames=20), demo, render=False)
    assert np.array_equal(a.T_world_tool, b.T_world_tool) and np.array_equal(a.T_world_burr, b.T_world_burr)
    assert not np.allclose(a.T_world_tool, c.T_world_tool)


def test_without_human_variation_every_frame_holds_the_experts_orientation(demo):
    d = record_demonstration(5, STILL, demo, render=False)
    assert np.allclose(d.T_prime, d.T_prime_expert, atol=1e-9)


def test_the_variation_is_a_few_degrees(demo):
    d = record_demonstration(5, DemonstrationConfig(frames=116), demo, render=False)
    angles = np.degrees(Rotation.from_matrix(d.T_prime_expert[:3, :3].T @ d.T_prime[:, :3, :3]).magnitude())
    assert 0.5 < np.median(angles) < 8.0 and angles.max() < 15.0


def test_the_keypoints_land_on_the_rendered_tool(demo):
    d = record_demonstration(9, DemonstrationConfig(frames=2), demo, render=True)
    assert d.images.shape == (2, 480, 640, 3) and np.all((0.0 < d.visible_fraction) & (d.visible_fraction <= 1.0))
    m, data = demo.model, demo.data
    pose_hand_tool(m, data, d.T_world_tool[0], None)  # the tool alone: every keypoint is in view
    mujoco.mj_forward(m, data)
    r = demo.renderer
    r.update_scene(data, "demo_cam")
    r.enable_segmentation_rendering()
    seg = r.render()
    r.disable_segmentation_rendering()
    pose_hand_tool(m, data, None)
    mujoco.mj_forward(m, data)
    ids = [g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("demo/hand_tool")]
    mask = np.isin(seg[..., 0], ids)
    kp_world = KEYPOINTS_TOOL @ d.T_world_tool[0, :3, :3].T + d.T_world_tool[0, :3, 3]
    uv = project_points(CameraIntrinsics(), d.T_world_cam, kp_world)
    for u, v in uv:
        window = mask[int(round(v)) - 2:int(round(v)) + 3, int(round(u)) - 2:int(round(u)) + 3]
        assert window.any(), f"keypoint at ({u:.1f}, {v:.1f}) px is not on the tool"
    assert tool_pixels(demo) == 0  # parked out of view
    # The aligned depth image sees the handle's front surface at its bottom keypoint (the fist is on its top).
    assert d.depths.shape == (2, 480, 640) and d.depths.dtype == np.uint16
    u, v = np.floor(uv[4]).astype(int)
    z_axis_mm = 1e3 * (np.linalg.inv(d.T_world_cam) @ np.r_[kp_world[4], 1.0])[2]
    window = d.depths[0, v - 1:v + 2, u - 1:u + 2].astype(float)
    assert np.median(window[window > 0]) == pytest.approx(z_axis_mm - 6.0, abs=2.5)


def test_a_bad_expert_orientation_is_refused():
    with pytest.raises(ValueError, match="rotation"):
        DemonstrationConfig(R_expert=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)))
