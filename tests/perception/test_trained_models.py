"""The shipped weights on freshly rendered images (seeds no split uses), and training smoke tests."""

from __future__ import annotations

from deburr_env.perception.metrics import iou
from deburr_env.perception.offline.dataset import SPLIT_SEEDS, occluded_set, render_sample
from deburr_env.perception.reconstruct import Reconstructor
from deburr_env.perception.segment import LearnedSegmenter

import numpy as np
import pytest

FRESH = range(SPLIT_SEEDS["test"] + 50_000, SPLIT_SEEDS["test"] + 50_008)

# Thresholds sit just under the figures measured by deburr-eval-perception (README).
MIN_MEAN_IOU = 0.99
MIN_SIDE_ACCURACY = 7 / 8
MIN_RECON_IOU_AWARE = 0.985  # 6 masks: a little more room than the 99.25 % over 100


@pytest.fixture(scope="module")
def fresh(scene):
    return [render_sample(scene, s) for s in FRESH]


@pytest.fixture(scope="module")
def segmenter():
    return LearnedSegmenter()


def test_learned_segmenter_on_fresh_images(fresh, segmenter):
    results = [segmenter.segment(s.rgb) for s in fresh]
    ious = [iou(r.mask, s.visible) for r, s in zip(results, fresh)]
    assert np.mean(ious) >= MIN_MEAN_IOU, ious
    assert np.mean([r.side == s.side for r, s in zip(results, fresh)]) >= MIN_SIDE_ACCURACY
    for r in results:
        x, y, w, h = r.box
        assert w > 100 and h > 100 and 0 <= r.score <= 1


def test_occlusion_aware_reconstruction_on_synthetic_masks(scene):
    full, occ = occluded_set(range(SPLIT_SEEDS["test"] + 60_000, SPLIT_SEEDS["test"] + 60_006), scene.T_world_cam_home)
    rec = Reconstructor("aware")
    ious = [iou(rec.reconstruct(f & ~o, o), f) for f, o in zip(full, occ)]
    assert np.mean(ious) >= MIN_RECON_IOU_AWARE, ious
    # it only changes occluded pixels
    out = rec.reconstruct(full[0] & ~occ[0], occ[0])
    assert not (out & ~full[0] & ~occ[0]).any()


def test_aware_reconstruction_needs_the_occluders():
    with pytest.raises(ValueError, match="occluder"):
        Reconstructor("aware").reconstruct(np.zeros((480, 640), bool))
    with pytest.raises(ValueError, match="variant"):
        Reconstructor("magic")  # type: ignore[arg-type]


def test_a_few_training_steps_run(scene):
    from deburr_env.perception.offline.train_reconstructor import train as train_pix2pix
    from deburr_env.perception.offline.train_segmenter import train_side, train_unet

    x = np.random.default_rng(0).normal(size=(4, 3, 120, 160)).astype(np.float32)
    y = np.zeros((4, 120, 160), np.int64)
    y[:, 40:80, 50:110] = 1
    net = train_unet(x, y, epochs=1, batch=2, seed=0, max_minutes=1.0, log=lambda *_: None)
    assert net(__import__("torch").from_numpy(x[:1])).shape == (1, 3, 120, 160)
    full, occ = occluded_set(range(3), scene.T_world_cam_home)
    g = train_pix2pix("aware", full, occ, steps=2, batch=2, seed=0, max_minutes=1.0, log=lambda *_: None)
    assert g is not None
    side = train_side(full, np.array([0, 1, 0]), seed=0, epochs=1)
    assert side is not None
