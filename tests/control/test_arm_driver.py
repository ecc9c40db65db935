"""The arm driver: tracks a TCP target through IK, servos and physics; reports failures; validates its rate."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.control.arm_driver import ArmDriver
from deburr_env.exceptions import ConfigError

import numpy as np
import pytest


def test_the_driver_reaches_a_nearby_target_and_holds_it(scene):
    scene.reset_robot()
    driver = ArmDriver(scene.model, scene.data, 0.02, max_tracking_error_mm=100.0)
    target = driver.tcp_pose()
    target[:3, 3] += (0.02, -0.01, -0.03)
    for _ in range(100):
        assert driver.step(target) == ""
    assert np.linalg.norm(driver.tcp_pose()[:3, 3] - target[:3, 3]) < 1e-4
    assert driver.failure == ""
    scene.reset_robot()


def test_a_target_the_tcp_cannot_follow_is_a_tracking_failure(scene):
    scene.reset_robot()
    driver = ArmDriver(scene.model, scene.data, 0.02)  # 10 mm bound
    target = driver.tcp_pose()
    target[:3, 3] += (0.0, 0.0, -0.05)  # 5 cm in one control step
    driver.step(target)
    assert driver.failure == "tracking"
    scene.reset_robot()


def test_the_tool_on_the_plate_is_a_collision(scene):
    scene.reset_robot()
    driver = ArmDriver(scene.model, scene.data, 0.02, max_tracking_error_mm=1e3)
    target = driver.tcp_pose()
    target[2, 3] = scene.plate_z - 0.01  # 1 cm into the plate
    for _ in range(150):
        driver.step(target)
        if driver.failure:
            break
    assert driver.failure == "collision"
    scene.reset_robot()


def test_a_blown_up_state_is_a_physics_failure(scene):
    scene.reset_robot()
    driver = ArmDriver(scene.model, scene.data, 0.02)
    target = driver.tcp_pose()
    scene.data.qvel[1] = 1e11
    for _ in range(3):
        driver.step(target)
    assert driver.failure in ("physics", "ik")
    scene.reset_robot()


@pytest.mark.parametrize("dt", [0.0, -0.02, 0.003, float("nan")])
def test_a_control_period_that_is_not_a_multiple_of_the_physics_step_is_refused(scene, dt):
    with pytest.raises(ConfigError, match="multiple"):
        ArmDriver(scene.model, scene.data, dt)
