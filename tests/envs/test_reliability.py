"""What a hostile or careless user does to SoleDeburr-v0: every failure is reported as one, every episode end
carries its scores, every observation is finite, every bad argument is a ConfigError naming it."""

from __future__ import annotations

import pickle

import deburr_env  # noqa: F401
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ActionError, ConfigError, OutlineError
from deburr_env.geometry.workpiece import WorkpieceConfig, make_workpiece
from deburr_env.planning import OraclePlanner, PlannerConfig, PlanResult, ToolPath

import gymnasium as gym
import numpy as np
import pytest

END_KEYS = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "path_error_mm",
            "tracking_error_mm", "poa", "failure")


@pytest.fixture(scope="module")
def env():
    e = SoleDeburrEnv()
    yield e
    e.close()


def _run(env, action, max_steps=10_000):
    for _ in range(max_steps):
        obs, _, term, trunc, info = env.step(action)
        assert np.all(np.isfinite(obs))
        if term or trunc:
            return term, trunc, info
    raise AssertionError("episode did not end")


def test_a_blown_up_state_mid_episode_is_a_physics_failure_with_scores(env):
    env.reset(seed=1)
    zero = np.zeros(3, np.float32)
    for _ in range(100):
        env.step(zero)
    env.data.qvel[1] = 1e11
    term, trunc, info = _run(env, zero)
    assert trunc and not term and info["failure"] == "physics"
    assert all(k in info for k in END_KEYS)


def test_full_residuals_into_the_plate_end_as_a_collision_or_tracking_failure():
    e = SoleDeburrEnv(max_residual_deg=90.0)
    e.reset(seed=2)
    term, trunc, info = _run(e, np.array([1.0, 1.0, 1.0], np.float32))
    assert trunc and info["failure"] in ("collision", "tracking")
    assert all(k in info for k in END_KEYS)
    # The burr left is forfeit on the failing step: failing never pays more than carrying on.
    left = info["burr_mm2"] - info["removed_burr_mm2"]
    assert info["reward_failure"] == pytest.approx(-e.reward_scale * left, rel=1e-6) and left > 0
    e.close()


def test_a_time_limit_carries_the_scores():
    e = gym.make("SoleDeburr-v0", max_steps=50)
    e.reset(seed=0)
    term, trunc, info = _run(e, np.zeros(3, np.float32))
    assert trunc and not term and info["failure"] == "" and info["reward_failure"] == 0.0
    assert all(k in info for k in END_KEYS)
    e.close()


def test_no_time_limit_is_registered_so_slow_paths_run_to_their_end():
    assert gym.spec("SoleDeburr-v0").max_episode_steps is None
    e = gym.make("SoleDeburr-v0", planner_config={"cutting_speed_mm_s": 2.0})
    _, info = e.reset(seed=0)
    assert info["path_steps"] > 8000
    e.close()


class _NaNPlanner:
    def plan(self, context):
        result = OraclePlanner().plan(context)
        burr = result.path.T_base_burr.copy()
        burr[5, 0, 0] = np.nan
        return PlanResult(ToolPath(result.path.T_base_tcp, burr, result.path.segment, result.path.stroke,
                                   result.path.dt, result.path.speed_mm_s))


class _RaisingPlanner:
    def plan(self, context):
        raise RuntimeError("planner broke")


class _NonePlanner:
    def plan(self, context):
        return None


def test_a_path_with_nan_is_refused_where_it_is_made():
    e = SoleDeburrEnv(planner=_NaNPlanner())
    with pytest.raises(ConfigError, match="NaN"):
        e.reset(seed=0)
    e.close()


def test_after_a_failed_reset_step_refuses_until_a_reset_succeeds(env):
    env.reset(seed=0)
    good = env.planner
    env.planner = _RaisingPlanner()
    with pytest.raises(RuntimeError, match="planner broke"):
        env.reset(seed=3)
    with pytest.raises(ConfigError, match="reset"):
        env.step(np.zeros(3, np.float32))
    env.planner = _NonePlanner()
    with pytest.raises(ConfigError, match="PlanResult"):
        env.reset(seed=3)
    env.planner = good
    env.reset(seed=3)
    env.step(np.zeros(3, np.float32))


@pytest.mark.parametrize("kwargs", [
    {"lighting": 123}, {"ik_config": {}}, {"cutting_config": {"res_mm": 0.25}}, {"image_size": 160},
    {"outline": object()}, {"planner": OraclePlanner}, {"workpiece_config": {}}, {"max_residual_deg": True},
    {"planner_config": {"safe_height_mm": 1e4}}, {"planner_config": {"lead_mm": float("nan")}},
    {"planner_config": {"no_such_field": 1}}, {"max_tracking_error_mm": 0.0}, {"max_steps": 0},
])
def test_bad_arguments_are_config_errors_naming_them(kwargs):
    name = next(iter(kwargs))
    with pytest.raises(ConfigError) as exc:
        SoleDeburrEnv(**kwargs)
    key = next(iter(kwargs[name])) if isinstance(kwargs[name], dict) and kwargs[name] else name
    assert key.split("_")[0] in str(exc.value) or name in str(exc.value)


def test_bad_reset_options_and_actions(env):
    with pytest.raises(ConfigError, match="options"):
        env.reset(seed=0, options="abc")
    with pytest.raises(ConfigError, match="lighting"):
        env.reset(seed=0, options={"lighting": 5})
    env.reset(seed=0)
    for bad in (np.array(["1", "0", "0"]), np.array([1j, 0, 0]), "abc"):
        with pytest.raises(ActionError):
            env.step(bad)


def test_render_before_reset_and_after_close_say_so():
    e = SoleDeburrEnv(render_mode="rgb_array")
    with pytest.raises(ConfigError, match="before reset"):
        e.render()
    e.reset(seed=0)
    assert e.render().shape[2] == 3
    assert e.metadata["render_fps"] == 50
    e.close()
    with pytest.raises(ConfigError, match="close"):
        e.render()


def test_a_strip_is_not_a_sole():
    strip = np.array([[x, y] for x in np.linspace(0, 300, 20) for y in (0.0,)] +
                     [[x, 2.0] for x in np.linspace(300, 0, 20)])
    with pytest.raises(OutlineError, match="nothing like a sole"):
        make_workpiece(0, WorkpieceConfig(), outline=strip)


def test_the_env_pickles_and_comes_back_with_its_arguments():
    e = SoleDeburrEnv(perception="oracle", max_residual_deg=5.0)
    clone = pickle.loads(pickle.dumps(e))
    assert np.array_equal(clone.max_residual, e.max_residual) and clone is not e
    o1, _ = e.reset(seed=4)
    o2, _ = clone.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    e.close()
    clone.close()


def test_planner_config_fields_are_validated():
    for bad in ({"dwell_s": -1.0}, {"alpha": 0}, {"alpha": 2.5}, {"transit_speed_mm_s": float("inf")},
                {"yaw_window_rad": (0.1, 1.0)}):
        with pytest.raises(ConfigError):
            PlannerConfig(**bad)


_OURS = "from deburr_env.sim.scene import Scene\ns = Scene(); s.render(); s.close()"
_FOREIGN = ("import mujoco\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/></worldbody></mujoco>')\n"
            "r = mujoco.Renderer(m, 32, 32); r.update_scene(mujoco.MjData(m)); r.render(); r.close()")


@pytest.mark.parametrize("parent_render", [_OURS, _FOREIGN], ids=["our-scene", "a-plain-mujoco-renderer"])
def test_fork_after_a_render_fails_at_once_instead_of_hanging(tmp_path, parent_render):
    import subprocess
    import sys

    code = '''
import deburr_env, gymnasium as gym, numpy as np
''' + parent_render + '''
envs = gym.vector.AsyncVectorEnv([lambda: gym.make("SoleDeburr-v0", perception="pipeline")] * 2, context="fork")
try:
    envs.reset(seed=0)
    print("no error")
except Exception as exc:
    print("error:", exc)
envs.close(terminate=True)
'''
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert "forkserver" in out.stdout, (out.stdout[-2000:], out.stderr[-2000:])


def test_workers_run_torch_on_one_thread(tmp_path):
    import subprocess
    import sys

    code = '''
import multiprocessing as mp
import deburr_env  # noqa: F401

def work(q):
    import cv2, torch
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    SoleDeburrEnv().close()
    q.put(torch.get_num_threads())

if __name__ == "__main__":
    q = mp.get_context("forkserver").Queue()
    p = mp.get_context("forkserver").Process(target=work, args=(q,))
    p.start(); print(q.get(timeout=60)); p.join()
'''
    (tmp_path / "w.py").write_text(code)
    out = subprocess.run([sys.executable, "w.py"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.stdout.strip() == "1", out.stderr[-2000:]


def test_a_pipeline_reset_is_the_same_in_every_process(tmp_path):
    import subprocess
    import sys

    code = ("import hashlib, deburr_env\n"
            "from deburr_env.envs.sole_deburr import SoleDeburrEnv\n"
            "e = SoleDeburrEnv(perception='pipeline'); e.reset(seed=710000)\n"
            "blob = e.path.T_base_tcp.tobytes() + e.perception.match.contour_px.tobytes()\n"
            "print(hashlib.sha256(blob).hexdigest())\n")
    runs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                           check=True).stdout.strip() for _ in range(3)}
    assert len(runs) == 1


@pytest.mark.parametrize("shift", [(0.02, 0.0, 0.0), (0.0, -0.03, 0.0), "turn"])
def test_a_workpiece_that_moves_mid_episode_ends_it_as_a_workpiece_failure(shift):
    import mujoco

    env = gym.make("SoleDeburr-v0")
    env.reset(seed=0)
    u = env.unwrapped
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(300):
        _, _, term, trunc, info = env.step(zero)
        assert not (term or trunc) and info["failure"] == ""
    b = u.scene.workpiece_body
    if shift == "turn":
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.array([0.0, 0.0, 1.0]), np.radians(2.0))
        mujoco.mju_mulQuat(u.model.body_quat[b], q, u.model.body_quat[b].copy())
    else:
        u.model.body_pos[b] += shift
    _, _, term, trunc, info = env.step(zero)
    assert trunc and not term and info["failure"] == "workpiece" and "moved" in info["failure_message"]
    env.close()
