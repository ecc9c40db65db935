"""The work of ``deburr-lfd``: make the pose dataset, train the networks, evaluate them, learn T' from videos.

    deburr-lfd data  [--out data/lfd_pose] [--train 6000] [--val 500] [--test 500] [--workers 2]
                     [--depth-scale-bias 0]
    deburr-lfd train locator|pose|refine_blade|refine_handle [--data data/lfd_pose]
                     [--out runs/lfd | --install] [--epochs N]
    deburr-lfd eval  [--data data/lfd_pose] [--weights DIR] [--videos 3]
    deburr-lfd learn [--videos 3] [--weights DIR] [--out runs/lfd/lfd_orientation.json | --install]

``eval`` prints ADD-S (10 % of the tool's diameter) with the rotation and translation errors on
the held-out test split (with and without the hand; from colour alone, and with the aligned depth
image, ``_rgbd``) and on the frames of evaluation videos
(seeds :data:`EVAL_VIDEO_SEEDS` on: the hand hides part of the tool), the thesis' figure
beside ours. ``learn`` records the learning videos (seeds :data:`LEARN_VIDEO_SEEDS` on; the
thesis' protocol: three videos of 116 frames), estimates every frame's tool pose, averages T'
and compares it with the expert's own T'.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from deburr_env.cli import check_counts
from deburr_env.results.tables import lfd_table

import numpy as np

__all__ = ["EVAL_VIDEO_SEEDS", "LEARN_VIDEO_SEEDS", "THESIS_ADD_S"]


def _estimator(weights: Path | None):
    from deburr_env.lfd.pose_estimate import PoseEstimator  # torch: imported when a command runs

    return PoseEstimator(weights)

#: First seed of the learning videos and of the evaluation videos (disjoint from the pose dataset's).
LEARN_VIDEO_SEEDS, EVAL_VIDEO_SEEDS = 43_000_000, 44_000_000
#: The thesis' ADD-S of EfficientPose on its test frames (10 % of the diameter).
THESIS_ADD_S = 0.6485


def data_command(args: argparse.Namespace) -> None:
    check_counts(args, workers=1, train=0, val=0, test=0)
    from deburr_env.lfd.pose_dataset import PoseDatasetConfig, generate_pose_dataset
    from deburr_env.sim.depth_camera import DepthCameraConfig

    config = PoseDatasetConfig(depth=DepthCameraConfig(scale_bias=args.depth_scale_bias))
    for split in ("val", "test", "train"):
        n = getattr(args, split)
        if n:
            t0 = time.perf_counter()
            first = args.test_first_seed if split == "test" else None
            path = generate_pose_dataset(split, n, args.out, config, workers=args.workers, first_seed=first)
            print(f"{split}: {n} samples -> {path} ({time.perf_counter() - t0:.0f} s)", flush=True)


def train_command(args: argparse.Namespace) -> None:
    import sys

    from deburr_env.lfd.pose_training import TrainConfig, train_network
    from deburr_env.perception.weights import training_out_dir

    out = training_out_dir(args.out, args.install, "lfd")
    cfg = TrainConfig(epochs=args.epochs if args.epochs else (15 if args.network == "pose" else 10),
                      threads=args.threads, seed=args.seed)
    path = train_network(args.network, args.data, out, cfg, command="deburr-lfd " + " ".join(sys.argv[1:]))
    print(f"wrote {path}")


def _pose_row(T, T_est, hand: bool = True) -> dict:
    from deburr_env.lfd.metrics import add, add_s, rotation_error_deg, translation_error_m

    return {"add_s_m": add_s(T, T_est), "add_m": add(T, T_est),
            "rotation_deg": rotation_error_deg(T[:3, :3], T_est[:3, :3]),
            "translation_mm": 1e3 * translation_error_m(T, T_est), "hand": hand}


def _pose_rows(estimator, images, T_true, hand=None, depths=None) -> list[dict]:
    rows = []
    for i in range(0, len(images), 32):
        batch_depths = None if depths is None else depths[i:i + 32]
        for j, est in enumerate(estimator.estimate(images[i:i + 32], batch_depths)):
            rows.append(dict(_pose_row(T_true[i + j], est.T_cam_tool, bool(hand[i + j]) if hand is not None else True),
                             flags=list(est.flags)))
    return rows


def _summary(rows: list[dict], extra: dict | None = None) -> dict:
    from deburr_env.lfd.metrics import ADD_S_THRESHOLD_M

    a = np.array([r["add_s_m"] for r in rows])
    flagged = np.array([bool(r.get("flags")) for r in rows])
    return {"n": len(rows), "add_s_accuracy": float(np.mean(a <= ADD_S_THRESHOLD_M)),
            "flagged": int(flagged.sum()),
            "failures_unflagged": int(((a > ADD_S_THRESHOLD_M) & ~flagged).sum()),
            "add_s_accuracy_unflagged": float(np.mean(a[~flagged] <= ADD_S_THRESHOLD_M)) if (~flagged).any()
            else float("nan"),
            "add_accuracy": float(np.mean(np.array([r["add_m"] for r in rows]) <= ADD_S_THRESHOLD_M)),
            "add_s_median_mm": float(1e3 * np.median(a)),
            "rotation_median_deg": float(np.median([r["rotation_deg"] for r in rows])),
            "translation_median_mm": float(np.median([r["translation_mm"] for r in rows])), **(extra or {})}


def _record_videos(first_seed: int, n: int, render: bool = True):
    from deburr_env.lfd.demonstration import demo_scene, record_demonstration

    scene = demo_scene()
    try:
        return [record_demonstration(first_seed + i, scene=scene, render=render) for i in range(n)]
    finally:
        scene.close()


def eval_command(args: argparse.Namespace) -> None:
    from deburr_env.lfd.metrics import ADD_S_THRESHOLD_M
    from deburr_env.lfd.pose_dataset import load_pose_dataset
    from deburr_env.sim.camera import CameraIntrinsics

    estimator = _estimator(args.weights)
    test = load_pose_dataset(Path(args.data) / "test.npz")
    if "image" not in test:
        from deburr_env.exceptions import ConfigError

        raise ConfigError(f"{args.data}/test.npz has no full frames: make it again with 'deburr-lfd data'")
    images = test["image"]
    depths = test.get("depth")
    results, ms = {}, {}
    for mode in ("rgb", "rgbd") if depths is not None else ("rgb",):
        suffix = "" if mode == "rgb" else "_rgbd"
        t0 = time.perf_counter()
        rows = _pose_rows(estimator, images, test["T_cam_tool"], test["hand"], depths if mode == "rgbd" else None)
        ms[mode] = 1e3 * (time.perf_counter() - t0) / len(rows)
        results[f"test{suffix}"] = _summary(rows, {"ms_per_frame": ms[mode]})
        results[f"test{suffix}_with_hand"] = _summary([r for r in rows if r["hand"]])
        results[f"test{suffix}_without_hand"] = _summary([r for r in rows if not r["hand"]])
    if depths is None:
        print(f"{args.data}/test.npz has no depth images (made before they were added): RGB-D rows skipped; "
              "make it again with 'deburr-lfd data' for them")
    if args.videos:
        videos = _record_videos(EVAL_VIDEO_SEEDS, args.videos)
        T_cam_world = [np.linalg.inv(v.T_world_cam) for v in videos]
        video_rows, rgbd_rows, tip_rows = [], [], []
        for v, Tcw in zip(videos, T_cam_world):
            video_rows += _pose_rows(estimator, v.images, Tcw @ v.T_world_tool)
            rgbd_rows += _pose_rows(estimator, v.images, Tcw @ v.T_world_tool, depths=v.depths)
            T_tip, _ = _tip_poses(estimator, v, estimator.estimate(v.images))
            tip_rows += [_pose_row(T, Te) for T, Te in zip(Tcw @ v.T_world_tool, T_tip)]
        visible = np.concatenate([v.visible_fraction for v in videos])
        results["demonstration_frames"] = _summary(video_rows, {"visible_fraction_mean": float(visible.mean())})
        results["demonstration_frames_rgbd"] = _summary(rgbd_rows)
        results["demonstration_frames_tip_on_root"] = _summary(tip_rows)
    K = CameraIntrinsics()
    print(f"ADD-S threshold: {1e3 * ADD_S_THRESHOLD_M:.1f} mm (10 % of the tool's diameter); camera "
          f"{K.width}x{K.height}")
    print(lfd_table(results, THESIS_ADD_S))
    print(f"inference: {ms['rgb']:.1f} ms a frame (locator, pose and refinement networks, PnP; 2-core CPU)"
          + (f", {ms['rgbd']:.1f} ms with the depth fit" if "rgbd" in ms else ""))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


def _tip_poses(estimator, video, poses):
    from deburr_env.lfd.orientation import pose_with_tip_on_root

    fits = [pose_with_tip_on_root(video.draw, video.T_world_cam, estimator.K, p.keypoints_px, p.T_cam_tool)
            for p in poses]
    return np.stack([f[0] for f in fits]), np.array([f[1] for f in fits])


def _compared(inputs, max_reprojection_px):
    """T' from another kind of per-frame pose, for comparison: None when a video keeps no frame."""
    from deburr_env.lfd.orientation import TooFewFramesError, learn_orientation

    try:
        return learn_orientation(inputs, max_reprojection_px, min_frames=1)
    except TooFewFramesError:
        return None


def learn_command(args: argparse.Namespace) -> None:
    check_counts(args, videos=1, min_frames=1)
    first = LEARN_VIDEO_SEEDS if args.first_seed is None else args.first_seed
    if args.install and first != LEARN_VIDEO_SEEDS:
        from deburr_env.exceptions import ConfigError

        raise ConfigError("--install writes the shipped T', which is learned from the shipped videos: "
                          "drop --first-seed, or write elsewhere with --out")
    import sys

    from deburr_env.lfd.metrics import rotation_error_deg
    from deburr_env.lfd.orientation import LEARNED_ORIENTATION, learn_orientation, save_learned_orientation
    from deburr_env.lfd.rotation_average import geodesic_median
    from deburr_env.planning.orientation import R_FINAL

    estimator = _estimator(args.weights)
    t0 = time.perf_counter()
    videos = _record_videos(first, args.videos)
    record_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    tip_inputs, free_inputs, rgbd_inputs = [], [], []
    for v in videos:
        poses = estimator.estimate(v.images)
        valid = np.array([p.valid for p in poses])
        T_tip, rms_tip = _tip_poses(estimator, v, poses)
        tip_inputs.append((v.draw, v.T_world_cam, T_tip, rms_tip, valid))
        free_inputs.append((v.draw, v.T_world_cam, np.stack([p.T_cam_tool for p in poses]),
                            np.array([p.reprojection_px for p in poses]), valid))
    learned = learn_orientation(tip_inputs, args.max_reprojection_px, args.min_frames)
    learn_s = time.perf_counter() - t0
    free = _compared(free_inputs, args.max_reprojection_px)
    for v in videos:  # free 6-D poses from colour and the aligned depth
        poses = estimator.estimate(v.images, v.depths)
        rgbd_inputs.append((v.draw, v.T_world_cam, np.stack([p.T_cam_tool for p in poses]),
                            np.array([p.reprojection_px for p in poses]), np.array([p.valid for p in poses])))
    rgbd = _compared(rgbd_inputs, args.max_reprojection_px)
    R_expert = videos[0].T_prime_expert[:3, :3]
    demonstrated = geodesic_median(np.concatenate([v.T_prime[:, :3, :3] for v in videos]))
    figures = {
        "error_to_expert_deg": rotation_error_deg(R_expert, learned.R),
        "error_to_expert_chordal_deg": rotation_error_deg(R_expert, learned.R_chordal),
        "per_video_error_to_expert_deg": [rotation_error_deg(R_expert, R) for R in learned.per_video],
        "error_to_demonstrated_deg": rotation_error_deg(demonstrated, learned.R),
        "demonstrated_to_expert_deg": rotation_error_deg(R_expert, demonstrated),
        "free_pose_error_to_expert_deg": rotation_error_deg(R_expert, free.R) if free else None,
        "rgbd_pose_error_to_expert_deg": rotation_error_deg(R_expert, rgbd.R) if rgbd else None,
        "rgbd_per_video_error_to_expert_deg": [rotation_error_deg(R_expert, R) for R in rgbd.per_video] if rgbd
        else None,
        "spread_deg": learned.spread_deg, "spread_p90_deg": learned.spread_p90_deg,
        "frames_flagged": list(learned.frames_flagged),
        "frames_tool_in_view": [int(v.in_view.sum()) for v in videos],
        "error_to_R_final_deg": rotation_error_deg(R_FINAL, learned.R),
        "frames_used": list(learned.frames_used), "frames_total": list(learned.frames_total),
        "record_s": round(record_s, 1), "estimate_and_average_s": round(learn_s, 1),
    }
    manifest = {"command": "deburr-lfd " + " ".join(sys.argv[1:]),
                "videos": {"seeds": [first, first + args.videos - 1],
                           "frames": list(learned.frames_total)},
                "estimator": {k: m.get("sha256") for k, m in estimator.manifests.items()},
                "per_frame": "tool pose with the tip on the burr root (orientation.pose_with_tip_on_root)",
                "average": "L1 geodesic median (Weiszfeld on SO(3))", "figures": figures}
    out = LEARNED_ORIENTATION if args.install else Path(args.out)
    save_learned_orientation(out, learned, manifest)
    print(json.dumps(figures, indent=2))
    print(f"learned T' (Euler XYZ): {np.round(learned.euler_xyz_deg, 2)} deg, spread {learned.spread_deg:.2f} deg "
          f"median / {learned.spread_p90_deg:.2f} deg p90 over {sum(learned.frames_used)} frames; wrote {out}")
