"""Scores of the perception stages against the simulator's truth (thesis Tables 3.1-3.4)."""

from __future__ import annotations

from pathlib import Path

from deburr_env.perception.metrics import iou
from deburr_env.perception.offline.dataset import load_split
from deburr_env.results.record import provenance_fields
from deburr_env.results.tables import perception_tables

import numpy as np

__all__ = ["coco_ap", "eval_perception_command", "segmentation_ious", "tune_global_threshold"]


def segmentation_ious(data: Path, split: str, net, side_net, refiner=None) -> dict[str, float]:
    """Mean IoU of the learned segmenter per lighting level on a split, and side accuracy."""
    from deburr_env.perception.segment import LearnedSegmenter

    seg = LearnedSegmenter.from_modules(net, side_net, refiner)
    meta, imgs, masks = load_split(data, split)
    per: dict[str, list[float]] = {}
    side_ok = []
    for m, im, pk in zip(meta, imgs, masks):
        r = seg.segment(im)
        per.setdefault(m["lighting"], []).append(iou(r.mask, (pk & 1).astype(bool)))
        side_ok.append(r.side == m["side"])
    out = {f"iou_{k}": float(np.mean(v)) for k, v in sorted(per.items())}
    out["side_accuracy"] = float(np.mean(side_ok))
    return out


# -- the evaluation command ---------------------------------------------------


def tune_global_threshold(imgs: np.ndarray, masks: np.ndarray) -> float:
    """Grey level maximising the mean IoU on the given (standard-lighting) images."""
    import cv2

    grays = [cv2.cvtColor(im, cv2.COLOR_RGB2GRAY) for im in imgs]
    best = max(range(10, 250, 5), key=lambda t: np.mean([iou(g < t, (m & 1) > 0) for g, m in zip(grays, masks)]))
    return float(best)


def coco_ap(gt_json: Path, results: list[dict]) -> dict[str, float]:
    """COCO mask AP at IoU 0.95 / 0.975 / 0.99 (pycocotools), in %."""
    import contextlib
    import io

    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO(str(gt_json))
        dt = gt.loadRes(results) if results else None
        if dt is None:
            return {"0.95": 0.0, "0.975": 0.0, "0.99": 0.0}
        ev = COCOeval(gt, dt, "segm")
        ev.params.iouThrs = np.array([0.95, 0.975, 0.99])
        ev.evaluate()
        ev.accumulate()
    prec = ev.eval["precision"]  # (T, R, K, A, M)
    out = {}
    for t, name in enumerate(["0.95", "0.975", "0.99"]):
        p = prec[t, :, :, 0, -1]
        out[name] = float(np.mean(p[p > -1]) * 100) if (p > -1).any() else 0.0
    return out


def eval_perception_command(args) -> None:
    """``deburr-figures perception``: print the thesis' tables beside ours on a split."""
    import json
    import time

    from deburr_env.perception.reconstruct import Reconstructor
    from deburr_env.perception.segment import (
        AdaptiveThresholdSegmenter,
        GlobalThresholdSegmenter,
        LearnedSegmenter,
        OtsuSegmenter,
    )
    from deburr_env.perception.weights import weights_from

    from pycocotools import mask as mask_utils

    weights = {name: weights_from(args.weights, name) for name in (
        "segmenter.safetensors", "side_classifier.safetensors", "edge_refiner.safetensors",
        "reconstruct_thesis.safetensors",
        "reconstruct_aware.safetensors")}
    print("weights: " + ", ".join(str(p) for p in weights.values()))

    meta_tr, imgs_tr, masks_tr = load_split(args.data, "train")
    std = [i for i, m in enumerate(meta_tr) if m["lighting"] == "standard"][:150]
    t_global = tune_global_threshold(imgs_tr[std], masks_tr[std])
    meta, imgs, masks = load_split(args.data, args.split)
    learned = LearnedSegmenter(weights["segmenter.safetensors"], weights["side_classifier.safetensors"],
                               weights["edge_refiner.safetensors"])
    methods = {"learned": learned, "global_threshold": GlobalThresholdSegmenter(t_global),
               "otsu": OtsuSegmenter(), "adaptive_mean": AdaptiveThresholdSegmenter()}
    ious: dict[str, dict[str, list[float]]] = {k: {} for k in methods}
    results, learned_out, times = [], [], []
    for i, (m, im, pk) in enumerate(zip(meta, imgs, masks)):
        truth = (pk & 1) > 0
        for name, seg in methods.items():
            t0 = time.perf_counter()
            r = seg.segment(im)
            if name == "learned":
                times.append(time.perf_counter() - t0)
                learned_out.append(r)
                rle = mask_utils.encode(np.asfortranarray(r.mask.astype(np.uint8)))
                rle["counts"] = rle["counts"].decode("ascii")
                results.append({"image_id": m["id"], "category_id": 1 if r.side == "left" else 2,
                                "segmentation": rle, "score": max(r.score, 1e-3)})
            ious[name].setdefault(m["lighting"], []).append(iou(r.mask, truth))
    ap = coco_ap(args.data / args.split / "annotations.json", results)
    side_acc = float(np.mean([r.side == m["side"] for r, m in zip(learned_out, meta)]))

    # Reconstruction (a): synthetic occluded masks; (b): the learned segmenter on clamped soles.
    from deburr_env.perception.offline.dataset import SPLIT_SEEDS, occluded_set
    from deburr_env.sim.scene import Scene

    T_world_cam = Scene().T_world_cam_home
    sfull, socc = occluded_set(range(SPLIT_SEEDS["test"], SPLIT_SEEDS["test"] + args.n_synthetic), T_world_cam)
    recs = {v: Reconstructor(v, weights[f"reconstruct_{v}.safetensors"]) for v in ("thesis", "aware")}
    rec_a = {"no reconstruction": float(np.mean([iou(f & ~o, f) for f, o in zip(sfull, socc)]))}
    for v, rec in recs.items():
        rec_a[v] = float(np.mean([iou(rec.reconstruct(f & ~o, o), f) for f, o in zip(sfull, socc)]))
    clamped = [i for i, m in enumerate(meta) if m["clamps"]]
    rec_b = {"no reconstruction": float(np.mean([iou(learned_out[i].mask, (masks[i] & 2) > 0) for i in clamped]))}
    for v, rec in recs.items():
        rec_b[v] = float(np.mean([iou(rec.reconstruct(learned_out[i].mask, learned_out[i].clamps),
                                      (masks[i] & 2) > 0) for i in clamped]))

    mean_iou = {k: {lv: 100 * float(np.mean(x)) for lv, x in sorted(v.items())} for k, v in ious.items()}
    scores = {"ap": ap, "mean_iou": mean_iou, "side_accuracy": side_acc,
              "reconstruction_synthetic": rec_a, "reconstruction_segmenter": rec_b, "global_threshold": t_global,
              "learned_ms_median": 1e3 * float(np.median(times))}
    print(f"{len(meta)} images ({len(clamped)} clamped)\n")
    print(perception_tables(scores))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        origin = provenance_fields(getattr(args, "command_line", "deburr-figures perception"))
        args.out.write_text(json.dumps({**scores, **origin}, indent=2))
