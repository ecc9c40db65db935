"""The path check: a clean path passes; a path into a clamp, into the plate or out of reach is caught."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.benchmark.suites import suite
from deburr_env.control.path_check import PathChecker, check_path
from deburr_env.control.retime import speed_fractions
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.planning import ToolPath

import numpy as np
import pytest


@pytest.fixture(scope="module")
def env():
    e = SoleDeburrEnv(check_paths=False)  # the planner's own paths, unchecked
    yield e
    e.close()


def _episode(env, seed):
    ep = next(e for e in suite("dev") if e.seed == seed)
    env.reset(seed=ep.seed, options=ep.options)
    return env


def test_a_clean_oracle_path_passes(env):
    _episode(env, 710000)
    r = check_path(env.model, env.path)
    assert r.ok and r.reason == "" and r.checked > 0 and 0 < r.peak_speed_fraction < 0.8
    assert r.q.shape == (len(env.path), 6) and r.min_limit_margin_rad > 0.02


def test_the_oracle_path_that_grazes_a_clamp_is_caught_where_the_physics_collides(env):
    _episode(env, 710041)  # its unchecked physics run ends as a collision with clamp 2
    r = check_path(env.model, env.path, accel_limit_scale=100.0)  # contacts only: it also speeds up too fast
    assert not r.ok and r.reason == "collision" and any("clamp" in n for pair in r.contacts for n in pair)
    zero = np.zeros(3, np.float32)
    for k in range(len(env.path)):
        *_, trunc, info = env.step(zero)
        if trunc:
            break
    assert info["failure"] == "collision" and abs(r.sample - k) <= 10


def _straight_path(env, offset):
    T0 = env.driver.tcp_pose()
    T = np.repeat(T0[None], 200, axis=0)
    T[:, :3, 3] += np.linspace(0.0, 1.0, 200)[:, None] * np.asarray(offset)
    seg = np.zeros(200, np.int8)
    return ToolPath(T, T.copy(), seg, np.zeros(200, np.int16), 0.02, 20.0)


def test_a_path_into_the_plate_and_one_out_of_reach_fail(env):
    _episode(env, 710000)
    env.scene.reset_robot()
    down = _straight_path(env, (0.0, 0.0, env.scene.plate_z - 0.01 - env.driver.tcp_pose()[2, 3]))
    assert check_path(env.model, down).reason == "collision"
    far = _straight_path(env, (0.0, 1.5, 0.0))
    assert check_path(env.model, far).reason == "reach"


def test_a_fast_wrist_turn_fails_for_speed_and_is_slowed_down_until_it_passes(env):
    from deburr_env.control.retime import retime_path

    _episode(env, 710000)
    env.scene.reset_robot()
    T0 = env.driver.tcp_pose()
    n = 60  # a half turn of the tool about its axis in 0.3 s, then held: J6 at 1.7 times its limit
    angle = np.r_[np.linspace(0.0, np.pi, 16), np.full(n - 16, np.pi)]
    c, s = np.cos(angle), np.sin(angle)
    Rz = np.zeros((n, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
    T = np.repeat(T0[None], n, axis=0)
    T[:, :3, :3] = T0[:3, :3] @ Rz
    seg = np.full(n, 2, np.int8)
    fast = ToolPath(T, T.copy(), seg, np.zeros(n, np.int16), 0.02, 20.0)
    r = check_path(env.model, fast)
    assert r.reason == "speed" and r.peak_speed_fraction > 1.0 and 0 < r.sample < 16
    checker = PathChecker(env.model)
    change = checker.max_speed_change(fast.dt)
    slow = retime_path(fast, r.q, env.model.key("home").qpos, 0.8, change)
    again = checker.check(slow)
    assert again.ok and again.peak_speed_fraction <= 0.8
    speed = speed_fractions(again.q, env.model.key("home").qpos, slow.dt)
    assert np.abs(np.diff(np.r_[0.0, speed, 0.0])).max() <= change + 1e-9  # sped up and slowed down gently
    assert len(slow) > len(fast) and (slow.segment == 2).all()
    # the same motion, slower: the tool turns monotonically from the first pose to the last about its axis
    turned = np.unwrap(np.arctan2(slow.T_base_tcp[:, :3, 0] @ T0[:3, 1],
                                  slow.T_base_tcp[:, :3, 0] @ T0[:3, 0]))
    assert np.all(np.diff(turned) >= -1e-9) and turned[-1] == pytest.approx(np.pi)
    assert np.allclose(slow.T_base_tcp[:, :3, 3], T0[:3, 3]) and np.allclose(slow.T_base_tcp[-1], T[-1])
    assert retime_path(slow, again.q, env.model.key("home").qpos, 0.8, change) is slow


def test_a_stop_at_full_wrist_speed_fails_for_acceleration_and_the_retimed_path_slows_down_first(env):
    from deburr_env.control.retime import retime_path

    _episode(env, 710000)
    env.scene.reset_robot()
    T0 = env.driver.tcp_pose()
    n = 60  # the tool turns at 0.5 of J6's limit for 0.6 s, then stops dead
    angle = np.r_[np.arange(30) * 0.5 * 2 * np.pi * 0.02, np.zeros(30)]
    angle[30:] = angle[29]
    c, s = np.cos(angle), np.sin(angle)
    Rz = np.zeros((n, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
    T = np.repeat(T0[None], n, axis=0)
    T[:, :3, :3] = T0[:3, :3] @ Rz
    path = ToolPath(T, T.copy(), np.full(n, 2, np.int8), np.zeros(n, np.int16), 0.02, 20.0)
    checker = PathChecker(env.model)
    r = checker.check(path)
    assert r.reason == "acceleration" and r.peak_speed_fraction == pytest.approx(0.5, rel=0.05)
    slow = retime_path(path, r.q, env.model.key("home").qpos, 0.8, checker.max_speed_change(path.dt))
    assert checker.check(slow).ok and len(slow) > len(path)


def test_bad_settings_are_refused(env):
    _episode(env, 710000)
    with pytest.raises(ConfigError):
        check_path(env.model, env.path, stride=0)
    with pytest.raises(ConfigError, match="max_speed_fraction"):
        check_path(env.model, env.path, max_speed_fraction=0.0)
    from deburr_env.control.retime import retime_path

    home = env.model.key("home").qpos
    with pytest.raises(ConfigError, match="PathCheck.q"):
        retime_path(env.path, np.zeros((3, 6)), home, 0.8)
    with pytest.raises(ConfigError, match="max_speed_change"):
        retime_path(env.path, np.zeros((len(env.path), 6)), home, 0.8, 0.0)


def test_the_env_re_plans_a_path_that_grazes_a_clamp_and_runs_it_clean():
    e = SoleDeburrEnv()
    ep = next(x for x in suite("dev") if x.seed == 710041)
    _, info = e.reset(seed=ep.seed, options=ep.options)
    assert info["path_check"] == "" and info["path_replans"] >= 1 and e.path_check.ok
    zero = np.zeros(3, np.float32)
    while True:
        *_, term, trunc, end = e.step(zero)
        if term or trunc:
            break
    assert term and end["failure"] == "" and end["removed_burr_fraction"] > 0.8
    e.close()
