"""The edge refiner's band: where it may decide, and its input."""

from __future__ import annotations

from deburr_env.exceptions import ConfigError
from deburr_env.perception.edge_refine import (
    FIXED_BOX_STEP_PX,
    REFINE_REACH_PX,
    REFINER_WIDTHS,
    _band_box,
    _fixed_box,
    refine_edge,
    refiner_input,
)
from deburr_env.perception.models.unet import UNet

import cv2
import numpy as np
import pytest
import torch


def _constant_refiner(logit: float) -> UNet:
    """A refiner whose head says ``logit`` everywhere (zero weights, that bias)."""
    net = UNet(5, 1, REFINER_WIDTHS).eval()
    with torch.no_grad():
        net.head.weight.zero_()
        net.head.bias.fill_(logit)
    return net


@pytest.fixture()
def image():
    rgb = np.full((480, 640, 3), 200, np.uint8)
    coarse = np.zeros((480, 640), bool)
    cv2.ellipse(coarse.view(np.uint8), (320, 240), (150, 80), 20.0, 0, 360, 1, -1)
    prob = np.stack([coarse.astype(np.float32), np.zeros((480, 640), np.float32)])
    return rgb, coarse, prob


def test_the_refiner_decides_only_within_reach_of_the_coarse_sole(image):
    rgb, coarse, prob = image
    mean, std = np.full(3, 0.78, np.float32), np.full(3, 0.1, np.float32)
    everywhere = refine_edge(_constant_refiner(10.0), rgb, mean, std, prob, coarse)
    dist = cv2.distanceTransform((~coarse).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    assert everywhere[coarse].all()
    assert dist[everywhere].max() <= REFINE_REACH_PX + 1.0  # never farther than its reach (a discrete disc)
    assert dist[everywhere].max() >= REFINE_REACH_PX - 1.5  # and up to it
    assert not refine_edge(_constant_refiner(-10.0), rgb, mean, std, prob, coarse).any()
    assert not refine_edge(_constant_refiner(10.0), rgb, mean, std, prob, np.zeros_like(coarse)).any()


def test_the_band_box_is_aligned_and_covers_the_band(image):
    _, coarse, _ = image
    x0, y0, x1, y1 = _band_box(coarse)
    assert all(v % 4 == 0 for v in (x0, y0, x1, y1))
    ys, xs = np.nonzero(coarse)
    assert x0 <= xs.min() and xs.max() < x1 and y0 <= ys.min() and ys.max() < y1
    edge = np.zeros((480, 640), bool)
    edge[470:, 630:] = True  # at the image corner: the box stays inside the image
    assert _band_box(edge) == (628, 468, 640, 480)
    assert _band_box(np.zeros((480, 640), bool)) is None


def test_a_fixed_box_holds_the_tight_one_inside_the_image_on_at_most_20_sizes():
    rng = np.random.default_rng(0)
    sizes = set()
    for _ in range(2000):
        x0, y0 = 4 * rng.integers(0, 159), 4 * rng.integers(0, 119)
        x1, y1 = 4 * rng.integers(x0 // 4 + 1, 161), 4 * rng.integers(y0 // 4 + 1, 121)
        fx0, fy0, fx1, fy1 = _fixed_box((x0, y0, x1, y1), 640, 480)
        assert 0 <= fx0 <= x0 and x1 <= fx1 <= 640 and 0 <= fy0 <= y0 and y1 <= fy1 <= 480
        assert all(v % 4 == 0 for v in (fx0, fy0, fx1, fy1))
        w, h = fx1 - fx0, fy1 - fy0
        assert w in (640,) or w % FIXED_BOX_STEP_PX == 0
        assert h in (480,) or h % FIXED_BOX_STEP_PX == 0
        assert w - (x1 - x0) < FIXED_BOX_STEP_PX and h - (y1 - y0) < FIXED_BOX_STEP_PX  # the smallest that holds it
        sizes.add((w, h))
    assert len(sizes) <= 20


def test_on_a_fixed_box_the_refiner_still_decides_only_within_reach(image):
    rgb, coarse, prob = image
    mean, std = np.full(3, 0.78, np.float32), np.full(3, 0.1, np.float32)
    tight = refine_edge(_constant_refiner(10.0), rgb, mean, std, prob, coarse)
    assert np.array_equal(refine_edge(_constant_refiner(10.0), rgb, mean, std, prob, coarse, "fixed"), tight)
    with pytest.raises(ConfigError, match="'tight', 'fixed'"):
        refine_edge(_constant_refiner(10.0), rgb, mean, std, prob, coarse, "loose")


def test_the_refiner_input_stacks_the_standardised_colour_and_the_probabilities(image):
    rgb, _, prob = image
    x = refiner_input(rgb, np.full(3, 0.5, np.float32), np.full(3, 0.25, np.float32), prob, (100, 80, 196, 176))
    assert x.shape == (5, 96, 96) and x.dtype == np.float32
    assert np.allclose(x[:3], (200 / 255 - 0.5) / 0.25)
    assert np.array_equal(x[3], prob[0, 80:176, 100:196])


def test_a_few_refiner_training_steps_run():
    from deburr_env.perception.offline.train_segmenter import train_refiner

    rng = np.random.default_rng(0)
    imgs = rng.integers(0, 255, (2, 480, 640, 3), dtype=np.uint8)
    masks = np.zeros((2, 480, 640), np.uint8)
    masks[:, 200:300, 250:400] = 1
    probs = np.zeros((2, 2, 120, 160), np.float16)
    probs[:, 0, 50:75, 62:100] = 1.0
    stats = np.stack([np.full((2, 3), 0.5, np.float32), np.full((2, 3), 0.3, np.float32)], axis=1)
    net = train_refiner(imgs, masks, probs, stats, steps=2, seed=0, max_minutes=1.0, batch=2, log=lambda *_: None)
    assert net(torch.zeros(1, 5, 96, 96)).shape == (1, 1, 96, 96)
