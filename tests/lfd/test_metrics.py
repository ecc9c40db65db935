from deburr_env.lfd.hand_tool import DIAMETER_M, MODEL_POINTS_TOOL
from deburr_env.lfd.metrics import ADD_S_THRESHOLD_M, add, add_s, rotation_error_deg, translation_error_m

import numpy as np
from scipy.spatial.transform import Rotation


def _pose(rotvec=(0.0, 0.0, 0.0), t=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = t
    return T


def test_a_shift_costs_its_length_in_add_and_at_most_that_in_add_s():
    T, shifted = _pose(t=(0.1, 0.0, 0.4)), _pose(t=(0.103, 0.004, 0.4))
    assert np.isclose(add(T, shifted), 0.005)
    assert 0.0 < add_s(T, shifted) <= 0.005 + 1e-12
    assert np.isclose(translation_error_m(T, shifted), 0.005)


def test_add_s_forgives_a_turn_about_the_handle_that_add_charges():
    handle = MODEL_POINTS_TOOL[np.isclose(np.linalg.norm(MODEL_POINTS_TOOL[:, :2], axis=1), 0.006)]
    turned = _pose(rotvec=(0.0, 0.0, np.radians(18.0)))  # one step of the 20-point ring
    assert add(np.eye(4), turned, handle) > 1.5e-3
    assert add_s(np.eye(4), turned, handle) < 1e-9
    assert np.isclose(rotation_error_deg(np.eye(3), turned[:3, :3]), 18.0)


def test_the_threshold_is_a_tenth_of_the_diameter():
    assert 0.14 < DIAMETER_M < 0.16  # handle end to blade tip, about 150 mm
    assert np.isclose(ADD_S_THRESHOLD_M, 0.1 * DIAMETER_M)
