"""Score the edge refiner's two boxes on a dataset's test split: does ``refiner_box="fixed"`` (SoleDeburr-v2)
segment as well as ``"tight"`` (v0, v1)?

    deburr-make-seg-data --train 0 --val 0 --test 200 [--look workshop --out data/seg_workshop]
    python scripts/compare_refiner_boxes.py data/seg data/seg_workshop --out docs/results/refiner_boxes.json

For each image: the shipped segmenter's IoU against the true sole with each box, the pixels on which the two
masks differ, and each box's time. Prints a Markdown table; ``--out`` stores it with the command and machine.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from deburr_env.perception.edge_refine import REFINER_BOXES
from deburr_env.perception.metrics import iou
from deburr_env.perception.offline.dataset import load_split
from deburr_env.perception.segment import LearnedSegmenter
from deburr_env.results.perception_light import refiner_boxes_table
from deburr_env.results.record import provenance_fields

import numpy as np


def compare(data: Path) -> dict:
    """Per lighting level: each box's mean and lowest IoU [%], and over the split the images whose masks differ,
    the most pixels they differ by, and each box's median time [ms]."""
    segmenters = {box: LearnedSegmenter(refiner_box=box) for box in REFINER_BOXES}
    meta, imgs, masks = load_split(data, "test")
    ious: dict[str, dict[str, list[float]]] = {box: {} for box in REFINER_BOXES}
    times: dict[str, list[float]] = {box: [] for box in REFINER_BOXES}
    differ = []
    for m, im, pk in zip(meta, imgs, masks):
        truth = (pk & 1).astype(bool)
        out = {}
        for box, seg in segmenters.items():
            t0 = time.perf_counter()
            out[box] = seg.segment(im).mask
            times[box].append(time.perf_counter() - t0)
            ious[box].setdefault(m["lighting"], []).append(iou(out[box], truth))
        differ.append(int((out["tight"] != out["fixed"]).sum()))
    return {"data": str(data), "images": len(meta),
            "mean_iou_pct": {box: {lv: 100 * float(np.mean(v)) for lv, v in sorted(per.items())}
                             for box, per in ious.items()},
            "min_iou_pct": {box: {lv: 100 * float(np.min(v)) for lv, v in sorted(per.items())}
                            for box, per in ious.items()},
            "images_differing": int(np.count_nonzero(differ)), "pixels_differing_max": int(max(differ, default=0)),
            "ms_median": {box: 1e3 * float(np.median(t)) for box, t in times.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, nargs="+", help="dataset folders holding a test split")
    parser.add_argument("--out", type=Path, default=None, help="write the rows here (JSON)")
    args = parser.parse_args()
    for d in args.data:
        if not (d / "test").is_dir():
            parser.error(f"{d} has no test split: render one with deburr-make-seg-data --out {d} --train 0 --val 0")
    rows = [compare(d) for d in args.data]
    print(refiner_boxes_table({"rows": rows}))
    if args.out:
        command = "python scripts/compare_refiner_boxes.py " + " ".join(str(d) for d in args.data)
        args.out.write_text(json.dumps({"rows": rows, **provenance_fields(command + f" --out {args.out}")},
                                       indent=1))


if __name__ == "__main__":
    main()
