"""The example of ``deburr-plan``: a home-view photo the simulator renders, its cell's calibration and CAD outline.

The photo is the image ``SoleDeburr-v0`` (``perception="pipeline"``) looks at on reset with the
seed, sensor noise included, saved losslessly; the calibration is the simulated cell's
(:meth:`~deburr_env.photo.calibration.CellCalibration.from_scene`); the outline is the sole's
nominal one [mm]. ``deburr-plan`` on them plans the path the env planned for that seed. It is
written on demand (``deburr-plan --example DIR``), so an installed wheel has it without
shipping the repository's ``docs/``.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

__all__ = ["write_example"]


def write_example(out: Path, seed: int = 0) -> str:
    """Write ``home.png``, ``outline.csv``, ``cell.yaml`` and ``sole.json`` into ``out``; return the command
    that plans them."""
    import deburr_env  # noqa: F401  (registers the env, sets MUJOCO_GL)
    from deburr_env.photo.calibration import CellCalibration

    import cv2
    import gymnasium as gym
    import numpy as np

    env = gym.make("SoleDeburr-v0", perception="pipeline")
    try:
        _, info = env.reset(seed=seed)
        u = env.unwrapped
        wp = u.workpiece
        out.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(out / "home.png"), cv2.cvtColor(u.home_image, cv2.COLOR_RGB2BGR))
        np.savetxt(out / "outline.csv", wp.nominal_mm, fmt="%.17g", delimiter=",", header="x_mm,y_mm",
                   comments="")
        CellCalibration.from_scene(u.scene).to_yaml(out / "cell.yaml")
        sole = {"seed": seed, "thickness_mm": wp.thickness_mm, "parting_z_mm": wp.parting_z_mm,
                "path_replans": info["path_replans"], "path_retimes": info["path_retimes"]}
        (out / "sole.json").write_text(json.dumps(sole, indent=1) + "\n")
    finally:
        env.close()
    return shlex.join(["deburr-plan", str(out / "home.png"), "--outline", str(out / "outline.csv"),
                       "--calibration", str(out / "cell.yaml"), "--thickness-mm", f"{sole['thickness_mm']:.3f}",
                       "--parting-mm", f"{sole['parting_z_mm']:.3f}", "--out", "runs/plan"])
