from deburr_env.lfd.rotation_average import chordal_mean, geodesic_median

import numpy as np
import pytest
from scipy.spatial.transform import Rotation


def _angle(Ra, Rb):
    return np.degrees(Rotation.from_matrix(Ra.T @ Rb).magnitude())


@pytest.fixture
def noisy():
    rng = np.random.default_rng(0)
    R0 = Rotation.from_euler("xyz", [178.7, -9.61, 178.77], degrees=True).as_matrix()
    noise = Rotation.from_rotvec(np.radians(2.0) * rng.normal(size=(400, 3))).as_matrix()
    return R0, R0 @ noise, rng


def test_both_averages_recover_the_centre_of_small_noise(noisy):
    R0, R, _ = noisy
    assert _angle(R0, chordal_mean(R)) < 0.35
    assert _angle(R0, geodesic_median(R)) < 0.35


def test_the_geodesic_median_resists_outliers_that_pull_the_chordal_mean(noisy):
    R0, R, rng = noisy
    flipped = R0 @ Rotation.from_rotvec([0.0, 0.0, np.pi * 0.8]).as_matrix()  # a wrong pose, repeated
    R = np.concatenate([R, np.repeat(flipped[None], 80, axis=0)])  # 17 % outliers
    assert _angle(R0, chordal_mean(R)) > 5.0
    assert _angle(R0, geodesic_median(R)) < 1.5


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="N, 3, 3"):
        chordal_mean(np.eye(3))
    bad = np.eye(3)[None].repeat(2, 0)
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        geodesic_median(bad)
