"""The A0509 model against the facts table: kinematics, reach, stability, gains, home."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.paths import A0509_XML, ASSETS_DIR
from deburr_env.sim.cell import build_cell_spec
from deburr_env.sim.robot import urdf_flange_pose

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import qmc

HALF_PI = np.pi / 2


@pytest.fixture(scope="module")
def robot():
    model = mujoco.MjModel.from_xml_path(str(A0509_XML))
    return model, mujoco.MjData(model)


def test_flange_pose_matches_independent_urdf_fk_at_20_configurations(robot):
    model, data = robot
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        site = data.site("attachment_site")
        T = urdf_flange_pose(q)
        assert np.abs(site.xpos - T[:3, 3]).max() <= 1e-6
        R_err = site.xmat.reshape(3, 3).T @ T[:3, :3]
        assert Rotation.from_matrix(R_err).magnitude() <= 1e-6


def test_max_reach_is_900_mm_from_the_shoulder(robot):
    model, data = robot
    data.qpos[:] = [0, HALF_PI, 0, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    flange = data.site("attachment_site").xpos
    np.testing.assert_allclose(flange, [0.9, 0, 0.1555], atol=1e-9)
    rng = np.random.default_rng(1)
    qs = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1], size=(3000, 6))
    dists = []
    for q in qs:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        dists.append(np.linalg.norm(data.site("attachment_site").xpos - [0, 0, 0.1555]))
    assert max(dists) <= 0.900 + 1e-9


def test_masses_and_inertias_follow_the_facts_table(robot):
    model, _ = robot
    assert model.body_subtreemass[model.body("link_1").id] == pytest.approx(18.824, abs=1e-6)
    np.testing.assert_allclose(model.dof_armature, [1.468, 1.468, 1.468, 0.651, 0.651, 0.651])
    # link_2 principal moments (facts table, computed column).
    np.testing.assert_allclose(sorted(model.body_inertia[model.body("link_2").id]),
                               sorted([0.256270, 0.254420, 0.019399]), rtol=1e-4)


def _halton_run(model: mujoco.MjModel, seconds: float = 1.0) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    sampler = qmc.Halton(d=model.nu, seed=0)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    steps_per_sample = 25
    for k in range(int(seconds / model.opt.timestep)):
        if k % steps_per_sample == 0:
            data.ctrl[:] = lo + (hi - lo) * sampler.random(1)[0]
        mujoco.mj_step(model, data)
    return np.array([w.number for w in data.warning])


@pytest.mark.parametrize("which", ["robot_scene", "cell"])
def test_one_second_of_halton_control_noise_raises_no_mujoco_warning(which):
    if which == "robot_scene":
        model = mujoco.MjModel.from_xml_path(str(ASSETS_DIR / "doosan_a0509" / "scene.xml"))
    else:
        model = build_cell_spec().compile()
    warnings = _halton_run(model)
    names = [mujoco.mjtWarning(i).name for i in np.nonzero(warnings)[0]]
    assert warnings.sum() == 0, f"MuJoCo warnings: {names}"


def test_home_is_collision_free(scene):
    scene.reset_robot()
    assert scene.data.ncon == 0, [
        (mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_GEOM, c.geom1),
         mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_GEOM, c.geom2)) for c in scene.data.contact
    ]


def test_holding_home_for_10_s_drifts_less_than_0p1_mm():
    model = build_cell_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    start = data.site("tcp").xpos.copy()
    for _ in range(int(10.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.site("tcp").xpos - start) < 1e-4


def _horizontal_arm_with_payload(payload_kg: float):
    spec = mujoco.MjSpec.from_file(str(A0509_XML))
    if payload_kg > 0:
        body = spec.body("link_6").add_body(name="payload", pos=[0, 0, 0.0])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=payload_kg,
                      contype=0, conaffinity=0)
    model = spec.compile()
    data = mujoco.MjData(model)
    q = np.array([0, HALF_PI, 0, 0, 0, 0])
    data.qpos[:] = q
    data.ctrl[:] = q
    return model, data, q


def test_arm_held_horizontal_with_5_kg_at_the_flange_sags_less_than_0p5_mm():
    model, data, q = _horizontal_arm_with_payload(5.0)
    mujoco.mj_kinematics(model, data)
    target = data.site("attachment_site").xpos.copy()
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    sag = np.linalg.norm(data.site("attachment_site").xpos - target)
    assert sag < 5e-4, f"sag {sag * 1e3:.3f} mm"
    assert np.abs(data.qvel).max() < 1e-4  # settled, not oscillating


@pytest.mark.parametrize("joint", range(6))
def test_a_small_step_is_tracked_without_oscillation(joint):
    model, data, q = _horizontal_arm_with_payload(0.0)
    for _ in range(500):  # settle
        mujoco.mj_step(model, data)
    q0 = data.qpos[joint]
    step = 0.002
    data.ctrl[joint] += step
    trace = []
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        trace.append(data.qpos[joint] - q0)
    trace = np.array(trace)
    overshoot = (trace.max() - step) / step
    assert overshoot < 0.10, f"overshoot {overshoot:.1%}"
    assert abs(trace[-1] - step) < 0.05 * step  # settled within 1 s
