"""Every export of one path into a folder, under one file stem."""

from __future__ import annotations

from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.export.drl import DrlSettings, drl_program
from deburr_env.export.joints import JointTrajectory
from deburr_env.export.limits import JointLimitProfile, fit_to_profile
from deburr_env.export.robot_cell import RobotCell
from deburr_env.export.ros import write_ros_csv, write_ros_json
from deburr_env.planning.toolpath import ToolPath

import numpy as np

__all__ = ["write_path_exports"]


def write_path_exports(path: ToolPath, cell: RobotCell, out: str | Path, stem: str = "path",
                       joints: JointTrajectory | None = None, title: str = "",
                       drl: DrlSettings | None = None, profile: JointLimitProfile | str | None = None) -> list[Path]:
    """Write ``path`` in every format; returns the files written.

    With a ``profile`` (:mod:`~deburr_env.export.limits`: ``"drcf"``, ``"moveit"``) the path is first
    retimed within its speeds and accelerations, and refused (``ConfigError`` naming the joint, the
    limit and the sample, nothing written) when it leaves the profile's joint ranges.

    * ``STEM.csv`` / ``STEM.json``: TCP poses in the base frame, mm and quaternions (w, x, y, z);
    * ``STEM.drl``: the Doosan DRL program (:mod:`deburr_env.export.drl`);
    * ``STEM_ros.json`` / ``STEM_ros.csv``: the ROS 2 layout (:mod:`deburr_env.export.ros`);
    * ``STEM_joints.csv`` / ``STEM_joints.json``: ``joints``, or when None the joint path the arm
      follows from the cell's home (closed-form kinematics, one sample per control step), from rest at
      home to rest (:mod:`~deburr_env.export.joints`).
    """
    if profile is not None:
        if joints is not None:
            raise ConfigError("give either joints or a profile to write_path_exports, not both: a profile "
                              "retimes the path, and the joints would no longer be its joints")
        fit = fit_to_profile(path, cell, profile)
        if not fit.fits:
            raise ConfigError(f"the path does not fit the {fit.profile.name!r} joint limits "
                              f"({fit.profile.source}): " + "; ".join(map(str, fit.violations))
                              + ". No retiming brings a joint back into its range: plan the path with the sole "
                              "placed or the home configuration chosen so that it stays within them")
        path, joints = fit.path, fit.joints
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if joints is None:
        q = cell.joint_path(path.T_base_tcp) if len(path) else cell.q_home_rad[None]
        joints = JointTrajectory(q, path.dt, np.zeros(len(q), np.int64), start_rad=cell.q_home_rad)
    files = [out / f"{stem}{suffix}" for suffix in (".csv", ".json", ".drl", "_ros.json", "_ros.csv",
                                                    "_joints.csv", "_joints.json")]
    path.to_csv(files[0])
    path.to_json(files[1])
    drl_program(path, cell, drl, title).write(files[2])
    write_ros_json(path, cell, files[3], joints)
    write_ros_csv(path, files[4])
    joints.to_csv(files[5])
    joints.to_json(files[6])
    return files
