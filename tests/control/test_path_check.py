"""The path check: a clean path passes; a path into a clamp, into the plate or out of reach is caught."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.benchmark.suites import suite
from deburr_env.control.path_check import PathChecker, check_path
from deburr_env.control.retime import DRCF_ACCEL_RAD_S2, DRCF_SPEED_RAD_S, joint_rates, retime_path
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


def test_a_clean_oracle_path_passes_its_contacts_and_is_retimed_within_the_drcf_limits(env):
    _episode(env, 710000)
    r = check_path(env.model, env.path, accel_limit_scale=100.0)
    assert r.ok and r.reason == "" and r.checked > 0 and 0 < r.peak_speed_fraction < 0.8
    assert r.q.shape == (len(env.path), 6) and r.min_limit_margin_rad > 0.02
    checker = PathChecker(env.model)
    r = checker.check(env.path)  # the planner's own timing turns the wrist faster than the DRCF allows
    assert r.reason == "acceleration"
    home = env.model.key("home").qpos
    slow = retime_path(env.path, r.q, home, checker.kinematics, checker.speed_limits_rad_s,
                       checker.accel_limits_rad_s2)
    again = checker.check(slow)
    assert again.ok
    qd, qdd = joint_rates(again.q, home, slow.dt)
    assert (np.abs(qd) <= 0.8 * DRCF_SPEED_RAD_S).all() and (np.abs(qdd) <= DRCF_ACCEL_RAD_S2).all()
    assert len(env.path) < len(slow) < 1.1 * len(env.path)  # a few per cent slower
    # never faster than planned: the cuts run at the cutting speed wherever the joints allow
    def cut_steps_mm(p):
        inside = (p.segment[1:] == 2) & (p.segment[:-1] == 2)
        return np.linalg.norm(np.diff(p.T_base_tcp[:, :3, 3], axis=0), axis=1)[inside] * 1e3

    planned_mm = slow.speed_mm_s * slow.dt
    step_mm = cut_steps_mm(slow)
    assert np.percentile(step_mm, 99) <= cut_steps_mm(env.path).max() * 1.02
    assert np.mean(step_mm > 0.98 * planned_mm) > 0.8
    # a cut planned to start at full speed from a stop: the curve leaves the stop with zero slope, and
    # its first step from rest runs at up to 1.5 times the planned rate
    assert step_mm.max() <= 1.5 * cut_steps_mm(env.path).max()
    # every planned cut pose is still on the path: the tool passes through it, within half a step of a sample
    # (the samples after a slowed-down stretch fall between the planned ones)
    from scipy.spatial import cKDTree

    gap = cKDTree(slow.T_base_tcp[:, :3, 3]).query(env.path.T_base_tcp[env.path.segment == 2, :3, 3])[0]
    assert gap.max() * 1e3 < 0.5 * step_mm.max() + 1e-3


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
    f = np.linspace(0.0, 1.0, 200)
    T[:, :3, 3] += (f * f * (3 - 2 * f))[:, None] * np.asarray(offset)  # from rest to rest
    seg = np.zeros(200, np.int8)
    return ToolPath(T, T.copy(), seg, np.zeros(200, np.int16), 0.02, 20.0)


def test_a_path_into_the_plate_and_one_out_of_reach_fail(env):
    _episode(env, 710000)
    env.scene.reset_robot()
    down = _straight_path(env, (0.0, 0.0, env.scene.plate_z - 0.01 - env.driver.tcp_pose()[2, 3]))
    assert check_path(env.model, down).reason == "collision"
    far = _straight_path(env, (0.0, 1.5, 0.0))
    assert check_path(env.model, far).reason == "reach"


def _checked_retime(env, path):
    checker = PathChecker(env.model)
    r = checker.check(path)
    home = env.model.key("home").qpos
    slow = retime_path(path, r.q, home, checker.kinematics, checker.speed_limits_rad_s, checker.accel_limits_rad_s2)
    return r, slow, checker.check(slow), home


def test_a_fast_wrist_turn_fails_for_speed_and_is_slowed_down_until_it_passes(env):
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
    r, slow, again, home = _checked_retime(env, fast)
    assert r.reason == "speed" and r.peak_speed_fraction > 1.0 and 0 < r.sample < 16
    assert again.ok and again.peak_speed_fraction <= 0.8
    qd, qdd = joint_rates(again.q, home, slow.dt)
    assert (np.abs(qdd) <= DRCF_ACCEL_RAD_S2).all()  # sped up and slowed down within the DRCF limits
    assert len(slow) > len(fast) and (slow.segment == 2).all()
    # the same motion, slower: the tool turns monotonically from the first pose to the last about its axis
    turned = np.unwrap(np.arctan2(slow.T_base_tcp[:, :3, 0] @ T0[:3, 1],
                                  slow.T_base_tcp[:, :3, 0] @ T0[:3, 0]))
    assert np.all(np.diff(turned) >= -1e-9) and turned[-1] == pytest.approx(np.pi)
    # joints interpolated between poses 11° apart: the TCP stays within 0.1 mm of where it turns
    assert np.abs(slow.T_base_tcp[:, :3, 3] - T0[:3, 3]).max() < 1e-4 and np.allclose(slow.T_base_tcp[-1], T[-1])
    checker = PathChecker(env.model)
    assert retime_path(slow, again.q, home, checker.kinematics, checker.speed_limits_rad_s,
                       checker.accel_limits_rad_s2) is slow


def test_a_stop_at_full_wrist_speed_fails_for_acceleration_and_the_retimed_path_slows_down_first(env):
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
    r, slow, again, _ = _checked_retime(env, path)
    assert r.reason == "acceleration" and r.peak_speed_fraction == pytest.approx(0.5, rel=0.05)
    assert again.ok and len(slow) > len(path)
    # it stops before the planned stop, not after: the angle never overshoots the last one
    turned = np.unwrap(np.arctan2(slow.T_base_tcp[:, :3, 0] @ T0[:3, 1], slow.T_base_tcp[:, :3, 0] @ T0[:3, 0]))
    assert turned.max() <= angle[-1] + 1e-9


def test_bad_settings_are_refused(env):
    _episode(env, 710000)
    with pytest.raises(ConfigError):
        check_path(env.model, env.path, stride=0)
    with pytest.raises(ConfigError, match="max_speed_fraction"):
        check_path(env.model, env.path, max_speed_fraction=0.0)
    checker = PathChecker(env.model)
    home = env.model.key("home").qpos
    with pytest.raises(ConfigError, match="PathCheck.q"):
        retime_path(env.path, np.zeros((3, 6)), home, checker.kinematics, DRCF_SPEED_RAD_S, DRCF_ACCEL_RAD_S2)
    with pytest.raises(ConfigError, match="accel_limits_rad_s2"):
        retime_path(env.path, np.zeros((len(env.path), 6)), home, checker.kinematics, DRCF_SPEED_RAD_S,
                    np.r_[DRCF_ACCEL_RAD_S2[:5], np.nan])
    with pytest.raises(ConfigError, match="speed_limits_rad_s"):
        retime_path(env.path, np.zeros((len(env.path), 6)), home, checker.kinematics, np.zeros(6), DRCF_ACCEL_RAD_S2)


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
