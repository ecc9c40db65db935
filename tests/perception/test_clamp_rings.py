"""The ring clamps fitted by their known shape: centres to a fraction of a millimetre from their edges."""

from __future__ import annotations

from deburr_env.perception.clamp_rings import RingView, clamp_rings_mask, fit_clamp_rings
from deburr_env.perception.metrics import iou
from deburr_env.sim.camera import CameraIntrinsics, project_points
from deburr_env.sim.cell import CellLayout

import cv2
import numpy as np
import pytest


@pytest.fixture(scope="module")
def view():
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking straight down, image x along world x
    T[:3, 3] = [0.0, 0.0, 0.40]
    return RingView(CameraIntrinsics(), T, 0.012, CellLayout())


def _image(view, centres, sole_edge_y_px: float):
    """A dark plate, a light sole below image row ``sole_edge_y_px``, and light rings a shade lighter."""
    rings = clamp_rings_mask(centres, view)
    gray = np.full((480, 640), 40, np.uint8)
    gray[int(sole_edge_y_px):] = 205
    gray[rings] = 225  # a light ring on a light sole: hardly an edge between them
    return cv2.GaussianBlur(gray, (0, 0), 0.7), rings


def test_a_ring_is_found_to_a_tenth_of_a_millimetre_from_the_edges_the_sole_leaves(view):
    centres = np.array([[-0.04, 0.01], [0.05, 0.012]])
    uv = project_points(view.intrinsics, view.T_world_cam, np.c_[centres, np.full(2, view.z_top_m)])
    gray, rings = _image(view, centres, uv[0, 1])  # the sole's edge through the rings' centres
    guess = cv2.dilate(np.roll(rings, (2, -2), axis=(0, 1)).view(np.uint8), np.ones((3, 3), np.uint8)) > 0
    found, fitted = fit_clamp_rings(guess, gray, view)
    assert len(found) == 2 and fitted[guess].all()
    order = np.argsort(found[:, 0])
    assert np.abs(found[order] - centres).max() < 1e-4
    assert iou(clamp_rings_mask(found, view), rings) > 0.97


def test_a_clamp_without_a_ring_s_edges_keeps_the_segmenter_s_pixels(view):
    gray = np.full((480, 640), 120, np.uint8)  # no edges at all
    blob = np.zeros((480, 640), bool)
    cv2.circle(blob.view(np.uint8), (320, 240), 20, 1, -1)
    found, fitted = fit_clamp_rings(blob, gray, view)
    assert found.shape == (0, 2) and not fitted.any()
    assert not clamp_rings_mask(found, view).any()
