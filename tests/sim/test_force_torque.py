"""The flange F/T sensor reads a known force on the blade, with the tool's weight removed."""

from __future__ import annotations

from deburr_env.control.arm_driver import ArmDriver
from deburr_env.sim.cutting_force import CuttingForceConfig
from deburr_env.sim.force_torque import ForceTorqueSensor

import numpy as np
import pytest

QUIET = CuttingForceConfig(sensor_noise_n=0.0, sensor_noise_nm=0.0)


def settled_reading(scene, force_world, point_world=None, steps=50):
    """Hold the arm at home under ``force_world`` on the blade for ``steps`` control steps; the last reading."""
    scene.reset_robot()
    driver = ArmDriver(scene.model, scene.data, 0.02, max_tracking_error_mm=100.0)
    sensor = ForceTorqueSensor(scene.model, scene.data, QUIET)
    sensor.reset(np.random.default_rng(0))
    target = driver.tcp_pose()
    d = scene.data
    point = d.site_xpos[scene.model.site("blade_tip").id].copy() if point_world is None else point_world
    for _ in range(steps):
        sensor.apply(np.asarray(force_world, float), point)
        driver.step(target)
    wrench = sensor.read(driver.sensor_mean).copy()
    site = scene.model.site("ft_sensor").id
    R, origin = d.site_xmat[site].reshape(3, 3).copy(), d.site_xpos[site].copy()
    sensor.reset(np.random.default_rng(0))  # takes the force off again
    scene.reset_robot()
    return wrench, R, origin, point


def test_with_no_load_the_sensor_reads_zero_once_the_weight_is_removed(scene):
    wrench, *_ = settled_reading(scene, np.zeros(3))
    assert np.abs(wrench[:3]).max() < 0.02 and np.abs(wrench[3:]).max() < 0.002


@pytest.mark.parametrize("force", [(2.0, 0.0, 0.0), (0.0, -3.0, 1.0), (1.5, 1.5, -4.0)])
def test_a_known_force_on_the_blade_is_read_in_the_sensor_frame(scene, force):
    force = np.asarray(force)
    wrench, R, origin, point = settled_reading(scene, force)
    assert wrench[:3] == pytest.approx(R.T @ force, abs=0.02)
    assert wrench[3:] == pytest.approx(R.T @ np.cross(point - origin, force), abs=0.003)


def test_the_sensor_noise_is_drawn_from_the_episode_generator(scene):
    sensor = ForceTorqueSensor(scene.model, scene.data, CuttingForceConfig(sensor_noise_n=0.05))
    raw = scene.data.sensordata.copy()
    reads = []
    for _ in range(2):
        sensor.reset(np.random.default_rng(7))
        reads.append(np.array([sensor.read(raw).copy() for _ in range(200)]))
    assert np.array_equal(reads[0], reads[1])
    assert reads[0][:, :3].std(axis=0) == pytest.approx(np.full(3, 0.05), rel=0.2)
