"""Joint limit profiles: the documented table, the check of a trajectory, and a path fitted to MoveIt's limits."""

from __future__ import annotations

import re

import deburr_env.export.limits as limits
from deburr_env.control.retime import joint_rates
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.export.files import write_path_exports
from deburr_env.export.limits import DRCF, MOVEIT, JointLimitProfile, check_joint_limits, fit_to_profile
from deburr_env.export.robot_cell import RobotCell

import numpy as np
import pytest


def _numbers(text: str) -> list[float]:
    text = text.replace("2π", str(2 * np.pi)).replace("4π", str(4 * np.pi)).replace("π", str(np.pi))
    return [float(x) for x in re.findall(r"\d+\.\d+|\d+", re.sub(r"\(\d+°\)", "", text))]


def test_the_docstring_table_gives_the_profiles_numbers():
    rows = {line.split("|")[1].strip(" `"): line.split("|")[2:5] for line in limits.__doc__.splitlines()
            if line.startswith("| ``")}
    for profile in (DRCF, MOVEIT):
        positions, speeds, accels = rows[profile.name]
        hi = np.asarray(profile.position_rad)[:, 1]
        assert set(np.round(hi, 3)) <= set(np.round(_numbers(positions), 3))
        assert _numbers(speeds) == pytest.approx(sorted(set(profile.speed_rad_s)), abs=2e-3)
        assert _numbers(accels) == pytest.approx(sorted(set(profile.accel_rad_s2)), abs=2e-3)
    assert np.radians(150) == pytest.approx(DRCF.position_rad[2][1])


def test_check_names_the_joint_the_limit_and_the_sample():
    q = np.zeros((40, 6))
    assert check_joint_limits(q, np.zeros(6), 0.02, MOVEIT) == []
    q[20:, 5] = np.linspace(3.0, 3.2, 20)  # J6 jumps to 3.0 rad (speed, acceleration), then leaves ±3.14
    found = {(v.limit, v.joint): v for v in check_joint_limits(q, np.zeros(6), 0.02, MOVEIT,
                                                               np.full(40, 2, np.int8))}
    assert set(found) == {("position", "joint_6"), ("speed", "joint_6"), ("acceleration", "joint_6")}
    pos = found[("position", "joint_6")]
    assert pos.sample == 20 + int(np.argmax(np.linspace(3.0, 3.2, 20) > 3.14)) and pos.segment == "cut"
    assert pos.bound == 3.14 and pos.value > 3.14 and "joint_6 position" in str(pos)
    assert found[("speed", "joint_6")].sample == 20
    with pytest.raises(ConfigError, match="finite"):
        check_joint_limits(np.full((3, 6), np.nan), np.zeros(6), 0.02, MOVEIT)


def test_bad_profiles_are_refused():
    with pytest.raises(ConfigError, match="position_rad"):
        JointLimitProfile("x", ((1.0, -1.0),) * 6, (1.0,) * 6, (1.0,) * 6, "")
    with pytest.raises(ConfigError, match="accel_rad_s2"):
        JointLimitProfile("x", ((-1.0, 1.0),) * 6, (1.0,) * 6, (1.0,) * 5 + (0.0,), "")


@pytest.fixture(scope="module")
def episode():
    env = SoleDeburrEnv()
    env.reset(seed=720000)
    yield env, RobotCell.from_model(env.model)
    env.close()


def test_a_path_is_fitted_to_moveit_s_accelerations_and_its_ranges_are_reported(episode, tmp_path):
    env, cell = episode
    fit = fit_to_profile(env.path, cell, "moveit")
    assert fit.retimed and len(fit.path) > len(env.path)  # half the DRCF accelerations: slower
    qd, qdd = joint_rates(fit.joints.q_rad, cell.q_home_rad, fit.path.dt)
    assert (np.abs(qdd) <= np.asarray(MOVEIT.accel_rad_s2)).all()
    assert (np.abs(qd) <= np.asarray(MOVEIT.speed_rad_s)).all()
    assert all(v.limit == "position" for v in fit.violations)
    assert fit.fits == (check_joint_limits(fit.joints.q_rad, cell.q_home_rad, fit.path.dt, MOVEIT) == [])
    if fit.fits:
        files = write_path_exports(env.path, cell, tmp_path, profile="moveit")
        assert all(f.exists() for f in files)
    with pytest.raises(ConfigError, match="unknown joint limit profile 'ros'"):
        fit_to_profile(env.path, cell, "ros")


def test_an_export_that_leaves_moveit_s_range_is_refused_and_writes_nothing(episode, tmp_path):
    env, cell = episode
    narrow = JointLimitProfile("narrow", ((-3.14, 3.14),) * 5 + ((-0.5, 0.5),), MOVEIT.speed_rad_s,
                               MOVEIT.accel_rad_s2, "test")
    with pytest.raises(ConfigError, match=r"joint_6 position .* at sample \d+"):
        write_path_exports(env.path, cell, tmp_path / "out", profile=narrow)
    assert not (tmp_path / "out").exists()
    fit = fit_to_profile(env.path, cell, "drcf")  # the env plans within the DRCF limits: nothing to change
    assert fit.fits and not fit.retimed and fit.path is env.path
