"""Synthetic data, classical baselines, weight files: no trained model needed."""

from __future__ import annotations

import json

from deburr_env.exceptions import WeightsError
from deburr_env.perception.metrics import iou
from deburr_env.perception.models.unet import PatchDiscriminator, UNet
from deburr_env.perception.offline.dataset import SPLIT_SEEDS, load_split, render_sample, write_split
from deburr_env.perception.segment import (
    AdaptiveThresholdSegmenter,
    GlobalThresholdSegmenter,
    OtsuSegmenter,
    canonical_mask,
    check_image,
)
from deburr_env.perception.weights import load_weights, save_weights

import numpy as np
import pytest
import torch


def test_a_sample_is_deterministic_and_its_masks_are_consistent(scene):
    a = render_sample(scene, 7)
    b = render_sample(scene, 7)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    assert not (a.visible & ~a.full).any()  # visible part of the sole lies in the sole
    assert not (a.visible & a.clamps).any()
    assert a.rgb.shape == (480, 640, 3) and a.rgb.dtype == np.uint8
    if a.has_clamps:
        assert (a.full & a.clamps).any()


def test_split_files_and_coco_annotations(tmp_path, scene):
    out = write_split(tmp_path, "val", 3, scene, progress=False)
    ann = json.loads((out / "annotations.json").read_text())
    assert len(ann["images"]) == len(ann["annotations"]) == 3
    assert {c["name"] for c in ann["categories"]} == {"left_sole", "right_sole"}
    meta, imgs, masks = load_split(tmp_path, "val")
    assert meta[0]["seed"] == SPLIT_SEEDS["val"]
    assert imgs.shape == (3, 480, 640, 3) and masks.dtype == np.uint8
    from pycocotools import mask as mask_utils

    rle = ann["annotations"][0]["segmentation"]
    decoded = mask_utils.decode({"size": rle["size"], "counts": rle["counts"].encode()})
    np.testing.assert_array_equal(decoded > 0, (masks[0] & 1) > 0)


def test_classical_baselines_find_the_sole_under_standard_light(scene):
    from deburr_env.sim.lighting import Lighting

    s = next(s for s in (render_sample(scene, seed) for seed in range(3, 40)) if s.lighting == "standard")
    for seg in (GlobalThresholdSegmenter(110), OtsuSegmenter(), AdaptiveThresholdSegmenter()):
        r = seg.segment(s.rgb)
        assert r.mask.shape == (480, 640)
        assert iou(r.mask, s.visible) > 0.5
    scene.set_lighting(Lighting())


@pytest.mark.parametrize("bad, match", [
    (np.zeros((240, 320, 3), np.uint8), "shape"),
    (np.zeros((480, 640), np.uint8), "shape"),
    (np.zeros((480, 640, 3), np.float32), "uint8"),
])
def test_bad_images_are_rejected(bad, match):
    with pytest.raises(ValueError, match=match):
        check_image(bad)


def test_canonical_mask_keeps_left_and_right_apart():
    from deburr_env.geometry.outline import make_outline

    import cv2

    def mask_of(side, angle):
        pts = make_outline("sneaker", 40, side, np.random.default_rng(0)) * 1.2
        c, s = np.cos(angle), np.sin(angle)
        pts = pts @ np.array([[c, -s], [s, c]]).T + [320, 240]
        m = np.zeros((480, 640), np.uint8)
        cv2.fillPoly(m, [np.round(pts).astype(np.int32)], 1)
        return m > 0

    right = [canonical_mask(mask_of("right", a)) for a in (0.3, 2.0, 4.0)]
    left = canonical_mask(mask_of("left", 1.0))
    for r in right[1:]:
        assert np.abs(r - right[0]).mean() < np.abs(left - right[0]).mean()


def test_weights_round_trip_and_reject_missing_or_corrupt_files(tmp_path):
    net = UNet(1, 1, (4, 8))
    path = save_weights(tmp_path / "w.safetensors", net, {"command": "test"})
    other = UNet(1, 1, (4, 8))
    manifest = load_weights(other, path)
    assert manifest["command"] == "test" and len(manifest["sha256"]) == 64
    for a, b in zip(net.state_dict().values(), other.state_dict().values()):
        assert torch.equal(a, b)
    with pytest.raises(WeightsError, match="not found"):
        load_weights(other, tmp_path / "missing.safetensors")
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(WeightsError, match="sha256"):
        load_weights(other, path)
    (tmp_path / "w.json").unlink()
    with pytest.raises(WeightsError, match="manifest"):
        load_weights(other, path)
    save_weights(tmp_path / "x.safetensors", UNet(1, 1, (4, 8)), {})
    with pytest.raises(WeightsError, match="does not fit"):
        load_weights(UNet(2, 1, (4, 8)), tmp_path / "x.safetensors")


def test_invalid_manifests_and_weights_in_the_working_directory(tmp_path, monkeypatch):
    from deburr_env.perception.segment import LearnedSegmenter

    net = UNet(1, 1, (4, 8))
    path = save_weights(tmp_path / "w.safetensors", net, {})
    for text in ("{broken", "[1, 2, 3]"):
        (tmp_path / "w.json").write_text(text)
        with pytest.raises(WeightsError, match="manifest"):
            load_weights(net, path)
    # Files named like the shipped weights in the working directory are ignored.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "segmenter.safetensors").write_bytes(b"junk")
    (tmp_path / "segmenter.json").write_text('{"sha256": "0"}')
    assert LearnedSegmenter().manifest["file"] == "segmenter.safetensors"


def test_networks_keep_the_spatial_size():
    x = torch.zeros(2, 3, 120, 160)
    assert UNet(3, 3, (8, 16, 32, 64))(x).shape == (2, 3, 120, 160)
    d = PatchDiscriminator(3, 8)(torch.zeros(1, 3, 96, 96))
    assert d.shape == (1, 1, 12, 12)
