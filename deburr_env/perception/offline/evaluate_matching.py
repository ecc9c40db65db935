"""Score template matching and burr identification against the simulator's truth (thesis ch. 4).

``deburr-figures matching`` renders ``--n`` soles of the test seed range (all
outline families, placements over the full circle, every burr layout), and
runs each variant twice: on oracle masks (the true un-occluded sole with
burrs) and on the masks of Perception I (learned segmenter, then the
occlusion-aware reconstruction). Definitions:

* POA = |nominal ∩ burred| / |nominal| of the fitted template, at the box
  initialisation and after the optimiser; in brackets, how often the true
  pose itself reaches 99.5 % on that mask (a mask missing sole pixels caps POA).
* Contour error [mm]: the fitted contour is cast back onto the sole's top
  plane (the face the silhouette shows) and expressed in the true sole frame;
  each of its points' distance to the true nominal outline, pooled over soles.
* A true burr is found when detections cover at least half of its visible
  pixels, or when a detection lies on it for at least half of its own pixels
  (an eroded burr); a detection is correct when at least half of it lies on
  true burr pixels (grown by 1 px). Recall is reported for burrs wider than 3 mm and
  for all; precision over all detections.
* Burr area error: detected minus visible true area of each found burr [mm²],
  at the parting line's scale.
* Time: matching plus burr identification per sole (segmentation excluded).

Variants: ``ours`` (signed-distance fit with the scale a CAD template at a
known depth implies, then burrs by reach), ``ours_free_scale`` (the same,
scale fitted), ``ours_either_wall`` (``ours`` with ``side_wall="either"``: the
mask's edge may lie on either face where the side wall shows), ``thesis`` (box
initialisation, adaptive direct search, XOR and 5 px erosion). Templates:
``cad`` (the nominal outline) or ``image`` (the thesis' §4.1: a render of the
same sole without burrs, thresholded).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass

from deburr_env.geometry.polygon import resample_closed
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.perception.burr_regions import BurrConfig, BurrDetection, identify_burrs
from deburr_env.perception.match import MatchConfig, fit_nominal_template, overlap_poa
from deburr_env.perception.offline.dataset import render_sample
from deburr_env.perception.template import Template
from deburr_env.results.record import provenance_fields
from deburr_env.results.tables import matching_table
from deburr_env.sim.camera import backproject_to_plane, depth_ratio, project_points
from deburr_env.sim.scene import Scene
from deburr_env.sim.truth import ImageTruth, image_truth

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["SoleCase", "contour_error_mm", "eval_matching_command", "make_case", "score_burrs"]

#: The thesis' single example (§4.4).
THESIS_POA = (94.57, 99.63)
WIDE_BURR_MM = 3.0


@dataclass(frozen=True)
class SoleCase:
    """One rendered sole and what is known about it.

    Attributes:
        seed: Sample seed.
        workpiece: The sole.
        T_world_sole: Its pose [m].
        truth: Image truth at home.
        z_top: Height of the sole's top face [m].
        z_parting: Height of the parting line [m].
        depth_ratio: Camera depth of the top face over that of the bottom face.
        perception_mask: The burred mask from Perception I (segment, reconstruct).
        perception_clamps: The clamps Perception I segmented.
        nominal_rgb: Render of the same sole without burrs (for image templates).
    """

    seed: int
    workpiece: Workpiece
    T_world_sole: NDArray[np.float64]
    truth: ImageTruth
    z_top: float
    z_parting: float
    depth_ratio: float
    perception_mask: NDArray[np.bool_]
    perception_clamps: NDArray[np.bool_]
    nominal_rgb: NDArray[np.uint8]


def make_case(scene: Scene, seed: int, segmenter, reconstructor, look=None) -> SoleCase:
    """Render sample ``seed`` (``look``: a workshop :class:`~deburr_env.sim.look.LookConfig`, None: plain),
    run Perception I on it and gather its truth."""
    s = render_sample(scene, seed, look=look)
    wp, T = scene.workpiece, scene.T_world_sole
    seg = segmenter.segment(s.rgb)
    full = reconstructor.reconstruct(seg.mask, seg.clamps)
    centres = scene.clamp_centres_mm if s.has_clamps else None
    truth = image_truth(wp, T, scene.T_world_cam_home, scene.config.intrinsics,
                        clamp_centres_mm=centres, layout=scene.config.layout)
    # The thesis' template image: the same sole, no burrs, no clamps.
    scene.hide_burr_chunks(np.ones(scene.burr_chunk_geoms.shape, bool))
    scene.set_clamps_visible(False)
    nominal_rgb = scene.render().copy()
    z_top = scene.plate_z + wp.thickness_mm * 1e-3
    ratio = depth_ratio(scene.T_world_cam_home, z_top, scene.plate_z)
    return SoleCase(seed, wp, T, truth, z_top, scene.plate_z + wp.parting_z_mm * 1e-3, ratio, full, seg.clamps,
                    nominal_rgb)


def contour_error_mm(contour_px: NDArray[np.float64], case: SoleCase, scene: Scene) -> NDArray[np.float64]:
    """Distance of each fitted contour point, cast onto the top face, to the true nominal outline [mm]."""
    world = backproject_to_plane(scene.config.intrinsics, scene.T_world_cam_home, contour_px, case.z_top)
    R, t = case.T_world_sole[:3, :3], case.T_world_sole[:3, 3]
    sole_mm = ((world - t) @ R)[:, :2] * 1e3
    dense = resample_closed(case.workpiece.nominal_mm, 20_000)
    d, _ = cKDTree(dense).query(sole_mm)
    return d


def score_burrs(det: BurrDetection, case: SoleCase, mm2_per_px: float) -> dict:
    """Per-burr detection counts and area errors of one sole (see the module docstring)."""
    ids = case.truth.burr_ids.astype(np.int64)
    k_true, k_det = len(case.workpiece.burrs), len(det.burrs)
    joint = np.bincount((det.labels.astype(np.int64) * (k_true + 1) + ids).ravel(),
                        minlength=(k_det + 1) * (k_true + 1)).reshape(k_det + 1, k_true + 1)
    true_px = joint[:, 1:].sum(axis=0)
    covered = joint[1:, 1:].sum(axis=0)
    grown = cv2.dilate((ids > 0).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    on_truth = np.bincount(det.labels[grown].ravel(), minlength=k_det + 1)[1:]
    det_px = np.array([b.area_px for b in det.burrs], np.int64)
    correct = on_truth >= 0.5 * det_px if k_det else np.zeros(0, bool)
    # Found: mostly covered, or holding a detection that lies mostly on it (an eroded one).
    holds = (joint[1:, 1:] >= 0.5 * det_px[:, None]).any(axis=0) if k_det else np.zeros(k_true, bool)
    found = (true_px > 0) & ((covered >= 0.5 * true_px) | holds)
    # Each detection's area goes to the true burr it overlaps most.
    assigned = np.zeros(k_true)
    if k_det:
        best = np.argmax(joint[1:, 1:], axis=1) if k_true else np.zeros(k_det, int)
        for j in range(k_det):
            if k_true and joint[j + 1, 1 + best[j]] > 0:
                assigned[best[j]] += det_px[j]
    widths = np.array([b.width_max_mm for b in case.workpiece.burrs])
    area_err = (assigned - true_px)[found] * mm2_per_px
    return {
        "n_true": k_true, "n_wide": int((widths > WIDE_BURR_MM).sum()),
        "found": int(found.sum()), "found_wide": int((found & (widths > WIDE_BURR_MM)).sum()),
        "n_det": k_det, "correct": int(correct.sum()),
        "invisible": int((true_px == 0).sum()),
        "area_err_mm2": area_err.tolist(), "true_area_mm2": (true_px[found] * mm2_per_px).tolist(),
    }


VARIANTS = {
    "ours": (MatchConfig(method="sdf"), BurrConfig()),
    "ours_free_scale": (MatchConfig(method="sdf"), BurrConfig()),
    "ours_either_wall": (MatchConfig(method="sdf", side_wall="either"), BurrConfig()),
    "thesis": (MatchConfig(method="thesis"), BurrConfig.thesis()),
}


def run_variant(case: SoleCase, scene: Scene, variant: str, mask: NDArray[np.bool_], template: Template,
                occluder: NDArray[np.bool_] | None = None) -> dict:
    """Match and identify burrs on one sole; return its scores."""
    mcfg, bcfg = VARIANTS[variant]
    if mcfg.method == "sdf":
        intr = scene.config.intrinsics
        known = variant != "ours_free_scale" and np.isfinite(template.length_mm)
        scale = template.scale_px_at(intr.fx, scene.T_world_cam_home[2, 3] - case.z_top) if known else None
        mcfg = MatchConfig(method="sdf", depth_ratio=case.depth_ratio, principal_point=(intr.cx, intr.cy),
                           scale_px=scale, side_wall=mcfg.side_wall)
    t0 = time.perf_counter()
    match = fit_nominal_template(mask, template, mcfg)
    det = identify_burrs(mask, match.contour_px, bcfg, bottom_px=match.bottom_px if mcfg.method == "sdf" else None,
                         occluder=occluder)
    seconds = time.perf_counter() - t0
    err = contour_error_mm(match.contour_px, case, scene)
    z_cam = scene.T_world_cam_home[2, 3]
    mm_per_px = (z_cam - case.z_parting) / scene.config.intrinsics.fx * 1e3
    wp, T = case.workpiece, case.T_world_sole
    top_sole = np.c_[wp.nominal_mm, np.full(len(wp.nominal_mm), wp.thickness_mm)] * 1e-3
    true_px = project_points(scene.config.intrinsics, scene.T_world_cam_home, top_sole @ T[:3, :3].T + T[:3, 3])
    row = {"seed": case.seed, "family": case.workpiece.family, "poa_init": match.poa_init, "poa": match.poa,
           "poa_true_pose": overlap_poa(mask, true_px),
           "err_mm": err.tolist(), "seconds": seconds, "evals": match.evals}
    row.update(score_burrs(det, case, mm_per_px**2))
    return row


def summarise(rows: list[dict]) -> dict:
    """Pooled figures of one variant on one mask source."""
    err = np.concatenate([r["err_mm"] for r in rows])
    poa = np.array([r["poa"] for r in rows])
    area = np.concatenate([r["area_err_mm2"] for r in rows] + [np.zeros(0)])
    true_area = np.concatenate([r["true_area_mm2"] for r in rows] + [np.zeros(0)])
    t = np.array([r["seconds"] for r in rows])

    def total(key):
        return int(sum(r[key] for r in rows))

    return {
        "soles": len(rows),
        "poa_init_mean": float(np.mean([r["poa_init"] for r in rows])),
        "poa_mean": float(poa.mean()),
        "poa_ge_995": float(np.mean(poa >= 0.995)),
        "poa_true_pose_ge_995": float(np.mean([r["poa_true_pose"] >= 0.995 for r in rows])),
        "contour_err_mean_mm": float(err.mean()),
        "contour_err_p95_mm": float(np.percentile(err, 95)),
        "contour_err_max_mm": float(err.max()),
        "soles_err_over_2mm": int(sum(np.mean(r["err_mm"]) > 2.0 for r in rows)),
        "recall_wide": total("found_wide") / max(total("n_wide"), 1),
        "recall_all": total("found") / max(total("n_true"), 1),
        "precision": total("correct") / max(total("n_det"), 1),
        "burrs_true": total("n_true"), "burrs_wide": total("n_wide"), "burrs_invisible": total("invisible"),
        "detections": total("n_det"),
        "area_err_mean_abs_mm2": float(np.mean(np.abs(area))) if len(area) else float("nan"),
        "area_err_rel": float(np.sum(np.abs(area)) / np.sum(true_area)) if len(area) else float("nan"),
        "time_median_ms": float(np.median(t) * 1e3),
        "time_p95_ms": float(np.percentile(t, 95) * 1e3),
    }


def eval_matching_command(args) -> None:
    """``deburr-figures matching``: score matching and burr identification on ``args.n`` soles."""
    from deburr_env.exceptions import ConfigError
    from deburr_env.perception.reconstruct import Reconstructor
    from deburr_env.perception.segment import LearnedSegmenter
    from deburr_env.perception.weights import weights_from

    from tqdm import tqdm

    if args.n < 1:
        raise ConfigError(f"--n must be >= 1, got {args.n}")
    scene = Scene()
    segmenter = LearnedSegmenter(weights_from(args.weights, "segmenter.safetensors"),
                                 weights_from(args.weights, "side_classifier.safetensors"),
                                 weights_from(args.weights, "edge_refiner.safetensors"))
    reconstructor = Reconstructor("aware", weights_from(args.weights, "reconstruct_aware.safetensors"))
    runs: dict[str, list[dict]] = {}
    look = None
    if args.look == "workshop":
        from deburr_env.sim.look import LookConfig

        look = LookConfig()
    for seed in tqdm(range(args.first_seed, args.first_seed + args.n), desc="soles"):
        case = make_case(scene, seed, segmenter, reconstructor, look)
        cad = Template.from_outline(case.workpiece.nominal_mm)
        for masks, mask, occ in (("oracle", case.truth.sole, None),
                                 ("perception", case.perception_mask, case.perception_clamps)):
            for variant in VARIANTS:
                runs.setdefault(f"{masks}/{variant}/cad", []).append(
                    run_variant(case, scene, variant, mask, cad, occ if variant != "thesis" else None))
        if look is not None:
            continue  # the thesis' image template thresholds a dark sole on a light plate: plain renders only
        image_tpl = Template.from_image(case.nominal_rgb)
        runs.setdefault("oracle/ours/image", []).append(run_variant(case, scene, "ours", case.truth.sole, image_tpl))
    scene.close()
    summary = {k: summarise(v) for k, v in runs.items()}
    print(f"\nthesis (one example): POA {THESIS_POA[0]} → {THESIS_POA[1]} %\n")
    print(matching_table(summary))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        # Per-sole rows keep the contour error's mean and max, not every point.
        slim = {k: [{**{f: v for f, v in r.items() if f != "err_mm"}, "err_mean_mm": float(np.mean(r["err_mm"])),
                     "err_max_mm": float(np.max(r["err_mm"]))} for r in rows] for k, rows in runs.items()}
        origin = provenance_fields(getattr(args, "command_line", "deburr-figures matching"))
        args.out.write_text(json.dumps({**origin, "summary": summary, "rows": slim}, indent=1))
