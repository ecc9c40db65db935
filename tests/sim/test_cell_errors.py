"""The errors of a real cell: each source moves what the cell believes the way it should, and no more."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.benchmark.suites import suite
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.sim.camera import CameraIntrinsics
from deburr_env.sim.cell_errors import (
    UNCERTAINTY_LEVELS,
    CellErrorConfig,
    CellErrors,
    believed_camera,
    believed_points,
    draw_cell_errors,
)

import gymnasium as gym
import mujoco
import numpy as np
import pytest

# A camera 0.40 m above the plate, looking straight down (OpenCV frame: z down, x along world x).
T_CAM = np.eye(4)
T_CAM[:3, :3] = np.diag([1.0, -1.0, -1.0])
T_CAM[:3, 3] = (0.0, 0.0, 0.40)
INTR = CameraIntrinsics()


def _errors(**kw) -> CellErrors:
    zero = dict(cam_offset_m=np.zeros(3), cam_rotvec=np.zeros(3), focal_scale=1.0, plate_dz_m=0.0, sole_dz_m=0.0,
                tcp_offset_m=np.zeros(3), tcp_tilt=np.zeros(3), outline_scale=1.0)
    return CellErrors(**{**zero, **kw})


def _seen(e: CellErrors, pts: np.ndarray) -> np.ndarray:
    T_bel, intr_bel = believed_camera(e, T_CAM, INTR)
    return believed_points(pts, T_CAM, INTR, T_bel, intr_bel, float(pts[0, 2]))


PTS = np.array([[0.0, 0.0, 0.0], [0.10, 0.05, 0.0], [-0.08, 0.06, 0.0]])


def test_no_error_means_the_cell_sees_the_truth():
    assert np.allclose(_seen(_errors(), PTS), PTS, atol=1e-12)
    e = draw_cell_errors(UNCERTAINTY_LEVELS["none"], np.random.default_rng(0))
    assert not np.any(e.cam_offset_m) and e.focal_scale == 1.0 and not np.any(e.tcp_offset_m)


def test_a_camera_shifted_1_mm_sideways_makes_everything_seem_1_mm_the_other_way():
    moved = _seen(_errors(cam_offset_m=np.array([0.001, 0.0, 0.0])), PTS)
    assert np.allclose(moved - PTS, [[-0.001, 0.0, 0.0]] * 3, atol=1e-9)


def test_a_camera_turned_0_3_deg_shifts_the_plate_by_its_distance_times_the_angle():
    moved = _seen(_errors(cam_rotvec=np.radians([0.3, 0.0, 0.0])), PTS[:1])
    assert np.linalg.norm(moved - PTS[:1]) == pytest.approx(0.40 * np.tan(np.radians(0.3)), rel=0.01)


def test_a_longer_believed_focal_length_shrinks_the_picture_about_the_principal_point():
    moved = _seen(_errors(focal_scale=1.01), PTS)
    assert np.allclose(moved[:, :2], PTS[:, :2] / 1.01, atol=1e-9)  # principal point over the origin here


def test_levels_grow_and_bad_configs_are_refused():
    t, s = UNCERTAINTY_LEVELS["typical"], UNCERTAINTY_LEVELS["severe"]
    assert all(getattr(s, f) >= getattr(t, f) > 0 for f in t.__dataclass_fields__)
    with pytest.raises(ConfigError, match="hand_eye_mm"):
        CellErrorConfig(hand_eye_mm=-1.0)
    with pytest.raises(ConfigError, match="uncertainty"):
        SoleDeburrEnv(uncertainty="huge")
    draws = np.array([draw_cell_errors(t, np.random.default_rng(k)).cam_offset_m for k in range(400)])
    assert np.abs(draws).max() <= 3 * t.hand_eye_mm * 1e-3 + 1e-12  # cut at 3 sigma
    assert draws.std() == pytest.approx(t.hand_eye_mm * 1e-3, rel=0.15)


@pytest.fixture(scope="module")
def cell():
    env = SoleDeburrEnv(uncertainty="typical", action_mode="orientation+offset+height", max_offset_mm=8.0)
    yield env
    env.close()


def test_the_sole_and_its_placement_do_not_depend_on_the_level(cell):
    exact = SoleDeburrEnv()
    ep = suite("dev")[1]
    exact.reset(seed=ep.seed, options=ep.options)
    cell.reset(seed=ep.seed, options=ep.options)
    assert np.array_equal(exact.workpiece.nominal_mm, cell.workpiece.nominal_mm)
    assert np.array_equal(exact.scene.T_world_sole, cell.scene.T_world_sole)
    assert not np.array_equal(exact.path.T_base_tcp[-1], cell.path.T_base_tcp[-1])  # the belief moved the path
    exact.close()


def test_heights_cad_and_blade_follow_the_drawn_errors(cell):
    ep = suite("dev")[1]
    cell.reset(seed=ep.seed, options=ep.options)
    e, wp = cell.cell_errors, cell.workpiece
    belief = cell._belief(wp)
    frac = wp.parting_z_mm / wp.thickness_mm
    assert belief["z_cut"] == pytest.approx(cell._z_cut - e.plate_dz_m - e.sole_dz_m * frac, abs=1e-12)
    assert belief["z_top"] == pytest.approx(cell._z_top - e.plate_dz_m - e.sole_dz_m, abs=1e-12)
    assert np.allclose(belief["cad_mm"] * e.outline_scale, wp.nominal_mm)
    m, d = cell.model, cell.data
    mujoco.mj_kinematics(m, d)
    R = d.site_xmat[m.site("tcp").id].reshape(3, 3)
    tip = d.site_xpos[m.site("blade_tip").id] - d.site_xpos[m.site("tcp").id]
    assert np.allclose(tip, R @ e.tcp_offset_m, atol=1e-12)
    R_blade = d.site_xmat[m.site("blade_tip").id].reshape(3, 3)
    from scipy.spatial.transform import Rotation

    assert np.allclose(Rotation.from_matrix(R.T @ R_blade).as_rotvec(), e.tcp_tilt, atol=1e-9)


def test_the_cell_task_is_registered_passes_the_checkers_and_hides_the_errors():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("SoleDeburrCell-v0")
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)
    obs, info = env.reset(seed=0)
    assert env.action_space.shape == (5,) and obs.shape == (44,)
    assert env.unwrapped.uncertainty == UNCERTAINTY_LEVELS["typical"]
    assert not any("error" in k and k != "path_check" for k in info)
    env.close()


def test_the_zero_residual_loses_and_the_oracle_correction_wins_it_back(cell):
    from deburr_env.residual.oracle_correction import OracleCorrection

    policy = OracleCorrection()
    ep = suite("dev")[3]
    scores = {}
    for name in ("zero", "corrected"):
        obs, _ = cell.reset(seed=ep.seed, options=ep.options)
        policy.on_reset(cell)
        while True:
            a = policy(obs) if name == "corrected" else np.zeros(5, np.float32)
            obs, _, term, trunc, info = cell.step(a)
            if term or trunc:
                break
        scores[name] = info
    assert scores["zero"]["removed_clamp_free_fraction"] < 0.8
    assert scores["corrected"]["removed_clamp_free_fraction"] > 0.97
    assert scores["corrected"]["gouge_mm2"] < 0.25 * scores["zero"]["gouge_mm2"] + 5.0


def test_rotation_bounds_per_axis():
    env = SoleDeburrEnv(max_residual_deg=(2.0, 2.0, 15.0))
    assert np.allclose(np.degrees(env.max_residual), (2.0, 2.0, 15.0))
    assert np.allclose(np.degrees(SoleDeburrEnv(max_residual_deg=5).max_residual), 5.0)
    for bad in ((1.0, 2.0), (1.0, -2.0, 3.0), "big"):
        with pytest.raises(ConfigError, match="max_residual_deg"):
            SoleDeburrEnv(max_residual_deg=bad)
    env.close()
