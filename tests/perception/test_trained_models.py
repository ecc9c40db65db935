"""The shipped weights on freshly rendered images (seeds no split uses), and training smoke tests."""

from __future__ import annotations

from deburr_env.perception.metrics import iou
from deburr_env.perception.offline.dataset import SPLIT_SEEDS, occluded_set, render_sample
from deburr_env.perception.reconstruct import Reconstructor
from deburr_env.perception.segment import LearnedSegmenter

import numpy as np
import pytest

FRESH = range(SPLIT_SEEDS["test"] + 50_000, SPLIT_SEEDS["test"] + 50_008)
FRESH_WORKSHOP = range(SPLIT_SEEDS["test"] + 70_000, SPLIT_SEEDS["test"] + 70_008)

# Thresholds sit just under the figures measured by deburr-figures perception (docs/results/perception.md).
MIN_MEAN_IOU = 0.99
MIN_MEAN_IOU_WORKSHOP = 0.985  # 99.2 % measured on these 8 and on the test split
MIN_IOU_WORKSHOP = 0.97  # the worst of these 8: 98.7 %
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


@pytest.fixture(scope="module")
def workshop_scene():
    """A scene of its own: a workshop look stays in the scene it was put in, and the shared one is plain."""
    from deburr_env.sim.scene import Scene

    s = Scene()
    yield s
    s.close()


def test_learned_segmenter_on_fresh_workshop_images(workshop_scene, segmenter):
    from deburr_env.sim.look import LookConfig

    fresh = [render_sample(workshop_scene, s, look=LookConfig()) for s in FRESH_WORKSHOP]
    results = [segmenter.segment(s.rgb) for s in fresh]
    ious = [iou(r.mask, s.visible) for r, s in zip(results, fresh)]
    assert np.mean(ious) >= MIN_MEAN_IOU_WORKSHOP, ious
    assert min(ious) >= MIN_IOU_WORKSHOP, ious
    assert np.mean([r.side == s.side for r, s in zip(results, fresh)]) >= MIN_SIDE_ACCURACY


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


def test_the_training_command_pools_folders_and_writes_three_weight_files(tmp_path, workshop_scene):
    import json

    from deburr_env.perception.offline.cli import train_segmenter
    from deburr_env.perception.offline.dataset import write_split
    from deburr_env.perception.weights import shipped_weights
    from deburr_env.sim.look import LookConfig

    write_split(tmp_path / "plain", "train", 3, workshop_scene, progress=False)
    write_split(tmp_path / "workshop", "train", 3, workshop_scene, progress=False, look=LookConfig())
    out = tmp_path / "out"
    train_segmenter(["--data", str(tmp_path / "plain"), str(tmp_path / "workshop"), "--epochs", "1",
                     "--refiner-steps", "2", "--side-weights", str(shipped_weights("side_classifier.safetensors")),
                     "--out", str(out)])
    for name in ("segmenter", "edge_refiner", "side_classifier"):
        manifest = json.loads((out / f"{name}.json").read_text())
        assert manifest["sha256"]
    assert json.loads((out / "edge_refiner.json").read_text())["data"]["folders"] == [
        str(tmp_path / "plain"), str(tmp_path / "workshop")]
    LearnedSegmenter(out / "segmenter.safetensors", out / "side_classifier.safetensors",
                     out / "edge_refiner.safetensors")  # the three load together


def test_refiner_only_keeps_the_coarse_net_and_trains_the_refiner_on_from_the_kept_one(tmp_path, workshop_scene):
    import json

    from deburr_env.perception.offline.cli import train_segmenter
    from deburr_env.perception.offline.dataset import write_split
    from deburr_env.perception.weights import shipped_weights
    from deburr_env.sim.look import LookConfig

    from safetensors.numpy import load_file

    write_split(tmp_path / "workshop", "train", 3, workshop_scene, progress=False, look=LookConfig())
    out = tmp_path / "out"
    train_segmenter(["--data", str(tmp_path / "workshop"), "--refiner-only", "--refiner-steps", "1",
                     "--refiner-lr", "1e-9", "--side-weights", "shipped", "--out", str(out)])
    coarse_new = load_file(out / "segmenter.safetensors")
    coarse_old = load_file(shipped_weights("segmenter.safetensors"))
    assert all(np.array_equal(coarse_new[k], coarse_old[k]) for k in coarse_old)
    ref_new = load_file(out / "edge_refiner.safetensors")
    ref_old = load_file(shipped_weights("edge_refiner.safetensors"))
    # one step at a vanishing learning rate: the kept refiner's weights, moved by at most AdamW's first step
    # (the batch norms' running statistics move with the batch, as in any training step)
    learned = [k for k in ref_old if "running" not in k and "num_batches" not in k]
    assert len(learned) > 10 and max(float(np.abs(ref_new[k] - ref_old[k]).max()) for k in learned) < 1e-6
    manifest = json.loads((out / "edge_refiner.json").read_text())
    assert manifest["started_from"]["sha256"] == json.loads(shipped_weights("edge_refiner.json").read_text())["sha256"]
    assert manifest["hard_fraction"] == 0.5


def test_hard_pixels_are_where_the_segmenter_is_wrong():
    from deburr_env.perception.offline.train_segmenter import hard_pixels

    class Half:  # says "sole" on the left half of every image
        def segment(self, im):
            m = np.zeros(im.shape[:2], bool)
            m[:, :320] = True
            return type("R", (), {"mask": m})()

    imgs = np.zeros((2, 480, 640, 3), np.uint8)
    masks = np.zeros((2, 480, 640), np.uint8)
    masks[0, :, :320] = 1  # right on the first image
    masks[1, :, :300] = 1  # 20 columns wrong on the second
    hard = hard_pixels(Half(), imgs, masks, 0.5)
    assert list(hard.image_p) == [0.0, 1.0]
    assert len(hard.pixels[1]) == 480 * 20 and set(hard.pixels[1][:, 0]) == set(range(300, 320))
