"""Solve the A0509 ``home`` keyframe so that the wrist camera sits at T_cam (thesis Table 6.1).

Writes ``qpos`` (the elbow-up solution) and ``ctrl`` (qpos plus the gravity
torque divided by each position actuator's kp, so that the arm holds home
without sag) into ``assets/doosan_a0509/a0509.xml``.

    python scripts/solve_home_keyframe.py [--check]
"""

from __future__ import annotations

import argparse
import re

import deburr_env  # noqa: F401  (sets MUJOCO_GL)
from deburr_env.paths import A0509_XML
from deburr_env.sim.camera import T_world_cam_from_data
from deburr_env.sim.cell import CellLayout, build_cell_spec

import mujoco
import numpy as np
from scipy.optimize import least_squares

#: Elbow-up seed: shoulder turned to +y, elbow bent, wrist pointing down.
SEED = np.array([1.61, 0.12, 1.38, 0.0, 1.64, -1.53])


def solve() -> tuple[np.ndarray, np.ndarray]:
    model = build_cell_spec().compile()
    data = mujoco.MjData(model)
    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])  # OpenCV camera: x = x_w, y = -y_w, z = -z_w
    target[:3, 3] = CellLayout().T_cam_pos

    def residual(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        T = T_world_cam_from_data(model, data, "wrist_cam")
        return np.r_[T[:3, 3] - target[:3, 3], 0.5 * (T[:3, :3] - target[:3, :3]).ravel()]

    sol = least_squares(residual, SEED, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    q = sol.x
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    kp = model.actuator_gainprm[:, 0]
    ctrl = q + data.qfrc_bias / kp
    return q, ctrl


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="print only, do not write the XML")
    args = parser.parse_args()
    q, ctrl = solve()
    fmt = lambda a: " ".join(f"{x:.12f}" for x in a)  # noqa: E731
    line = f'<key name="home" qpos="{fmt(q)}" ctrl="{fmt(ctrl)}"/>'
    print(line)
    if not args.check:
        text = A0509_XML.read_text()
        text = re.sub(r'<key name="home"[^>]*/>', line, text)
        A0509_XML.write_text(text)
        print(f"wrote {A0509_XML}")


if __name__ == "__main__":
    main()
