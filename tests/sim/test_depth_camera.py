from deburr_env.exceptions import ConfigError
from deburr_env.sim.depth_camera import DepthCameraConfig, depth_sigma_m, measured_depth_mm

import numpy as np
import pytest


def test_the_docstring_table_is_the_formula():
    import deburr_env.sim.depth_camera as module

    rows = [line.split("|")[1:3] for line in module.__doc__.splitlines() if line.strip().startswith("| 0.")]
    assert len(rows) == 3
    for z, sigma in rows:
        assert 1e3 * depth_sigma_m(float(z)) == pytest.approx(float(sigma), abs=0.006)


def test_noise_has_the_stereo_rms_and_no_bias_on_a_flat_wall():
    z = np.full((240, 320), 0.4, np.float32)
    d = measured_depth_mm(z, np.random.default_rng(0)).astype(float)
    assert np.all(d > 0)
    assert d.mean() == pytest.approx(400.0, abs=0.05)
    # 1 mm quantisation adds 1/12 mm^2 of variance to the 0.60 mm rms
    assert d.std() == pytest.approx(np.hypot(0.598, np.sqrt(1 / 12)), rel=0.1)


def test_noise_is_spatially_correlated_like_a_matching_window():
    z = np.full((240, 320), 0.6, np.float32)
    d = measured_depth_mm(z, np.random.default_rng(1), DepthCameraConfig(correlation_px=2.0)).astype(float)
    e = d - d.mean()
    neighbour = np.mean(e[:, 1:] * e[:, :-1]) / np.mean(e * e)
    assert neighbour > 0.6  # white noise would give about 0


def test_depth_jumps_and_far_pixels_read_zero():
    z = np.full((100, 100), 0.5, np.float32)
    z[:, 50:] = 0.45  # a step of 50 mm
    z[:5] = 10.0  # beyond the range
    d = measured_depth_mm(z, np.random.default_rng(2))
    assert np.all(d[:5] == 0)
    assert np.all(d[10:, 49:51] == 0) and np.all(d[10:, 45] > 0) and np.all(d[10:, 55] > 0)


def test_same_generator_state_same_image_and_a_scale_bias_scales():
    z = np.random.default_rng(3).uniform(0.3, 0.6, (50, 60)).astype(np.float32)
    a = measured_depth_mm(z, np.random.default_rng(4), DepthCameraConfig(edge_m=1.0))
    b = measured_depth_mm(z, np.random.default_rng(4), DepthCameraConfig(edge_m=1.0))
    assert np.array_equal(a, b)
    flat = np.full((50, 60), 0.5, np.float32)
    biased = measured_depth_mm(flat, np.random.default_rng(4), DepthCameraConfig(scale_bias=0.02))
    assert biased.astype(float).mean() == pytest.approx(510.0, abs=0.2)


def test_bad_configs_and_images_are_refused():
    with pytest.raises(ConfigError, match="baseline_m"):
        DepthCameraConfig(baseline_m=0.0)
    with pytest.raises(ConfigError, match="subpixel"):
        DepthCameraConfig(subpixel=float("nan"))
    with pytest.raises(ValueError, match="2-D"):
        measured_depth_mm(np.zeros((4, 4, 3), np.float32), np.random.default_rng(0))
