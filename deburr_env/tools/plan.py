"""Plan the deburring of the sole in a photo of the home view, on a calibrated cell, and export the path.

    deburr-plan PHOTO --outline CAD.csv --calibration CELL.yaml --out DIR [--thickness-mm 13 --parting-mm 6.5]
    deburr-plan --example DIR   # writes an example PHOTO, CAD.csv and CELL.yaml, prints the command above for them

PHOTO is the wrist camera's 640x480 colour image at the home view (PNG or JPEG); CAD.csv the
sole's nominal outline (x,y rows in mm, a closed simple polygon); CELL.yaml the cell's
calibration (camera intrinsics and home pose, plate height, fixture frame, tool, home joints:
``deburr_env.photo.calibration``). Writes to DIR:

* ``stages.png``: the photo, the segmented and reconstructed sole, the fitted outline, the burrs
  and the planned strokes;
* ``burr_mask.png`` (255 on burr pixels) and ``burrs.json`` (each region's outline in the
  fixture frame at the parting line [mm] and its area [mm²]);
* the path in every export: ``path.csv``, ``path.json``, ``path.drl`` (Doosan DRL),
  ``path_ros.json``, ``path_ros.csv``, ``path_joints.csv``, ``path_joints.json``;
* ``report.json`` and ``report.md``: what was found, the path, its check.

A photo with no sole of this outline in view, or a sole partly out of view, is refused with
exit status 2 and a message that says what to check.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deburr_env.cli import make_parser, run

import numpy as np

__all__ = ["main"]


def build_parser() -> argparse.ArgumentParser:
    parser = make_parser("deburr-plan", __doc__)
    parser.add_argument("photo", type=Path, nargs="?", help="the home view photo (640x480 RGB, PNG or JPEG)")
    parser.add_argument("--outline", type=Path, help="the sole's CAD outline: CSV of x,y rows [mm] (required)")
    parser.add_argument("--calibration", type=Path, help="the cell's calibration (YAML) (required)")
    parser.add_argument("--example", type=Path, default=None, metavar="DIR",
                        help="instead of planning: write an example photo, its calibration and outline (rendered "
                             "by the simulator) into DIR, and print the command that plans them")
    parser.add_argument("--out", type=Path, default=Path("runs/plan"), help="output folder")
    parser.add_argument("--profile", choices=("drcf", "moveit"), default=None,
                        help="retime the exports within these joint limits and refuse a path that leaves their "
                        "ranges (deburr_env.export.limits; default: the path as checked, within the DRCF limits)")
    parser.add_argument("--thickness-mm", type=float, default=13.0, help="the sole's thickness (CAD) [mm]")
    parser.add_argument("--parting-mm", type=float, default=6.5,
                        help="the parting line's height above the sole's bottom (CAD) [mm]")
    return parser


def _report(plan, cad, args) -> dict:
    from deburr_env.planning.toolpath import CUT

    per, path = plan.perception, plan.path
    cut = path.T_base_tcp[path.segment == CUT, :3, 3]
    return {"photo": str(args.photo), "outline": str(args.outline), "calibration": str(args.calibration),
            "side": per.side, "poa": float(per.poa),
            "sole_area_px": int(per.reconstructed_mask.sum()), "expected_area_px": round(plan.expected_area_px, 1),
            "keep_out_zones": len(plan.targets.keep_out),
            "burrs": len(plan.burrs), "burr_area_mm2": round(sum(b.area_mm2 for b in plan.burrs), 2),
            "strokes": path.n_strokes, "cut_length_mm": round(float(np.linalg.norm(np.diff(cut, axis=0), axis=1)
                                                                   .sum() * 1e3) if len(cut) > 1 else 0.0, 1),
            "duration_s": round(path.duration_s, 2), "path_check": plan.check,
            "stage_seconds": {k: round(v, 4) for k, v in (per.seconds or {}).items()},
            "sole": {"thickness_mm": cad.thickness_mm, "parting_z_mm": cad.parting_z_mm}}


def _markdown(report: dict) -> str:
    rows = [("side", report["side"]), ("POA of the fitted outline", f"{100 * report['poa']:.2f} %"),
            ("sole area / expected", f"{report['sole_area_px']} / {report['expected_area_px']:.0f} px"),
            ("keep-out zones around the clamps", report["keep_out_zones"]),
            ("burr regions", f"{report['burrs']} ({report['burr_area_mm2']:.1f} mm²)"),
            ("strokes", report["strokes"]), ("cut length", f"{report['cut_length_mm']:.1f} mm"),
            ("path duration", f"{report['duration_s']:.1f} s"),
            ("path check", f"joint margin {report['path_check']['min_limit_margin_rad']:.3f} rad, peak joint speed "
                           f"{100 * report['path_check']['peak_speed_fraction']:.0f} % of the limit, "
                           f"{report['path_check']['retimes']} retimes (contacts not checked)")]
    from deburr_env.text import markdown_text

    lines = [f"# Deburring plan for {markdown_text(report['photo'], 500)}", "", "| | |", "|---|---|"]
    lines += [f"| {a} | {b} |" for a, b in rows]
    return "\n".join(lines) + "\n"


def _plan(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError

    if args.example is not None:
        from deburr_env.photo.example import write_example

        print(write_example(args.example))
        return
    missing = [name for name in ("photo", "outline", "calibration") if getattr(args, name) is None]
    if missing:
        raise ConfigError(f"deburr-plan needs {', '.join(missing)}: PHOTO --outline CAD.csv --calibration CELL.yaml "
                          "(or --example DIR to write an example of all three)")
    from deburr_env.cli import check_out_dir
    from deburr_env.export.files import write_path_exports
    from deburr_env.geometry.polygon import load_outline
    from deburr_env.photo.calibration import load_calibration
    from deburr_env.photo.photo_file import read_photo
    from deburr_env.photo.plan import SoleCad, plan_from_photo
    from deburr_env.viz import draw_stages

    import cv2

    check_out_dir("--out", args.out)  # before the planning, not after it
    calibration = load_calibration(args.calibration)
    cad = SoleCad(load_outline(args.outline), args.thickness_mm, args.parting_mm)
    plan = plan_from_photo(read_photo(args.photo), cad, calibration)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    draw_stages(plan.image, plan.perception, plan.path, calibration.intrinsics, calibration.T_base_cam,
                out / "stages.png")
    cv2.imwrite(str(out / "burr_mask.png"), plan.perception.burr_mask.astype(np.uint8) * 255)
    (out / "burrs.json").write_text(json.dumps(
        {"frame": "fixture", "units": {"polygon": "mm", "area": "mm2"}, "z": "parting line",
         "regions": [{"area_mm2": round(b.area_mm2, 3), "pixels": b.pixels,
                      "polygon_mm": np.round(b.polygon_mm, 3).tolist()} for b in plan.burrs]}, indent=1))
    write_path_exports(plan.path, calibration.robot, out, "path", title=f"SoleDeburr plan for {args.photo.name}",
                       profile=args.profile)
    report = _report(plan, cad, args)
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report))
    print(_markdown(report))


def main(argv: list[str] | None = None) -> None:
    run(build_parser(), _plan, argv)


if __name__ == "__main__":
    main()
