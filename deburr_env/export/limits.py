"""Joint limit profiles a path is exported for, and the check (or the retiming) of a path against one.

| profile | positions [rad] | speeds [rad/s] J1-3 / J4-6 | accelerations [rad/s²] J1-3 / J4-6 |
|---|---|---|---|
| ``drcf`` | ±2π, J3 ±2.618 (150°) | π / 2π | 2π / 4π |
| ``moveit`` | J1, J4, J6 ±3.14; J2 ±1.6581 (95°); J3, J5 ±2.3562 (135°) | 3.14 / 6.2832 | 3.14 / 6.2832 |

Sources: ``drcf``, the A0509's controller (DRCF ``a0509.xml`` in doosan-robot); ``moveit``,
``dsr_moveit_config_a0509/config/joint_limits.yaml`` in doosan-robot2 (``docs/a0509_kinematics.md``).

The env plans within ``drcf`` (the path check, :mod:`~deburr_env.control.path_check`, at 0.8 of
its speeds). MoveIt's file allows half the DRCF accelerations and narrower ranges, so a path
exported for MoveIt is retimed for its speeds and accelerations (:func:`fit_to_profile`); no
retiming brings a joint back into a narrower range, so a path outside one is reported, with the
joint, the sample and the segment where it leaves it.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.control.retime import DRCF_ACCEL_RAD_S2, DRCF_SPEED_RAD_S, joint_rates, retime_path
from deburr_env.exceptions import ConfigError
from deburr_env.export.joints import A0509_JOINT_NAMES, JointTrajectory
from deburr_env.export.robot_cell import RobotCell
from deburr_env.planning.toolpath import SEGMENT_NAMES, ToolPath

import numpy as np
from numpy.typing import NDArray

__all__ = ["DRCF", "MOVEIT", "PROFILES", "JointLimitProfile", "LimitViolation", "ProfileFit", "check_joint_limits",
           "fit_to_profile"]

_TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class JointLimitProfile:
    """Joint limits of one controller or planner.

    Attributes:
        name: Its name (a key of :data:`PROFILES`).
        position_rad: ``(lo, hi)`` per joint [rad].
        speed_rad_s: Speed limit per joint [rad/s].
        accel_rad_s2: Acceleration limit per joint [rad/s²].
        source: Where the numbers come from.
    """

    name: str
    position_rad: tuple[tuple[float, float], ...]
    speed_rad_s: tuple[float, ...]
    accel_rad_s2: tuple[float, ...]
    source: str

    def __post_init__(self) -> None:
        pos = np.asarray(self.position_rad, np.float64)
        if pos.shape != (6, 2) or not np.all(pos[:, 0] < pos[:, 1]):
            raise ConfigError(f"JointLimitProfile.position_rad must be 6 (lo, hi) pairs with lo < hi, "
                              f"got {self.position_rad!r}")
        for field in ("speed_rad_s", "accel_rad_s2"):
            v = np.asarray(getattr(self, field), np.float64)
            if v.shape != (6,) or not np.all(np.isfinite(v)) or not (v > 0).all():
                raise ConfigError(f"JointLimitProfile.{field} must be 6 positive limits, got {getattr(self, field)!r}")


DRCF = JointLimitProfile("drcf", ((-_TWO_PI, _TWO_PI),) * 2 + ((-np.radians(150), np.radians(150)),)
                         + ((-_TWO_PI, _TWO_PI),) * 3, tuple(DRCF_SPEED_RAD_S.tolist()),
                         tuple(DRCF_ACCEL_RAD_S2.tolist()), "DRCF a0509.xml (doosan-robot, common/bin/DRCF/config/MF)")
MOVEIT = JointLimitProfile("moveit", ((-3.14, 3.14), (-1.6581, 1.6581), (-2.3562, 2.3562), (-3.14, 3.14),
                                      (-2.3562, 2.3562), (-3.14, 3.14)),
                           (3.14, 3.14, 3.14, 6.2832, 6.2832, 6.2832), (3.14, 3.14, 3.14, 6.2832, 6.2832, 6.2832),
                           "dsr_moveit_config_a0509/config/joint_limits.yaml (doosan-robot2)")
#: The profiles by name.
PROFILES = {p.name: p for p in (DRCF, MOVEIT)}


@dataclass(frozen=True)
class LimitViolation:
    """Where a joint trajectory first leaves one limit of one joint.

    Attributes:
        limit: ``"position"``, ``"speed"`` or ``"acceleration"``.
        joint: The joint's name.
        sample: The first sample over it.
        segment: That sample's segment (``ToolPath`` segment names), or ``""`` when not known.
        value: The joint's value there [rad, rad/s or rad/s²] (signed).
        bound: The limit it passes [same unit].
        samples: Samples over this limit on this joint.
    """

    limit: str
    joint: str
    sample: int
    segment: str
    value: float
    bound: float
    samples: int

    def __str__(self) -> str:
        where = f" ({self.segment})" if self.segment else ""
        return (f"{self.joint} {self.limit} {self.value:+.4f} beyond {self.bound:+.4f} at sample {self.sample}{where}, "
                f"{self.samples} samples over")


def check_joint_limits(q: NDArray[np.float64], q_start: NDArray[np.float64], dt: float, profile: JointLimitProfile,
                       segment: NDArray[np.int8] | None = None) -> list[LimitViolation]:
    """Every (limit, joint) that joint samples ``q`` ``(K, 6)`` [rad], ``dt`` [s] apart, break in ``profile``.

    Speeds and accelerations are the samples' finite differences, the arm at rest at ``q_start`` before
    and after (:func:`~deburr_env.control.retime.joint_rates`); a speed is reported at the sample it
    leads into. An empty list: the trajectory fits.
    """
    q = np.asarray(q, np.float64)
    if q.ndim != 2 or q.shape[1] != 6 or not np.all(np.isfinite(q)):
        raise ConfigError(f"q must be finite (K, 6) joint angles [rad], got shape {q.shape}")
    qd, qdd = joint_rates(q, q_start, dt)
    lo, hi = np.asarray(profile.position_rad).T
    checks = (("position", q, lo, hi, 0),
              ("speed", qd[:-1], -np.asarray(profile.speed_rad_s), np.asarray(profile.speed_rad_s), 0),
              ("acceleration", qdd, -np.asarray(profile.accel_rad_s2), np.asarray(profile.accel_rad_s2), -1))
    out = []
    for limit, x, low, high, shift in checks:
        tol = 0.0 if limit == "position" else 1e-9
        over = (x < low - tol * np.abs(low)) | (x > high + tol * np.abs(high))
        for j in np.flatnonzero(over.any(axis=0)):
            i = int(np.argmax(over[:, j]))
            k = min(max(i + shift, 0), len(q) - 1)
            bound = float(high[j] if x[i, j] > high[j] else low[j])
            seg = SEGMENT_NAMES[int(segment[k])] if segment is not None and len(segment) == len(q) else ""
            out.append(LimitViolation(limit, A0509_JOINT_NAMES[j], k, seg, float(x[i, j]), bound,
                                      int(over[:, j].sum())))
    return out


@dataclass(frozen=True)
class ProfileFit:
    """A path fitted to a profile.

    Attributes:
        profile: The profile.
        path: The path, retimed within the profile's speeds and accelerations where it was not.
        joints: Its joint trajectory from the cell's home (closed-form kinematics).
        violations: What still breaks the profile (positions; empty: it fits).
        retimed: Whether the path had to be slowed down.
    """

    profile: JointLimitProfile
    path: ToolPath
    joints: JointTrajectory
    violations: tuple[LimitViolation, ...]
    retimed: bool

    @property
    def fits(self) -> bool:
        """Whether the path is within every limit of the profile."""
        return not self.violations


def fit_to_profile(path: ToolPath, cell: RobotCell, profile: JointLimitProfile | str) -> ProfileFit:
    """Retime ``path`` within ``profile``'s speeds and accelerations (TOPP-RA) and check its joint ranges.

    Args:
        path: The path (TCP poses in the base frame).
        cell: The robot cell (kinematics and home).
        profile: A :class:`JointLimitProfile` or the name of one in :data:`PROFILES`.
    """
    if isinstance(profile, str):
        if profile not in PROFILES:
            raise ConfigError(f"unknown joint limit profile {profile!r}: use one of {sorted(PROFILES)}")
        profile = PROFILES[profile]
    if len(path) == 0:
        joints = JointTrajectory(cell.q_home_rad[None], path.dt, np.zeros(1, np.int64))
        return ProfileFit(profile, path, joints, (), False)
    q = cell.joint_path(path.T_base_tcp)
    fitted = retime_path(path, q, cell.q_home_rad, cell.kinematics, np.asarray(profile.speed_rad_s),
                         np.asarray(profile.accel_rad_s2))
    if fitted is not path:
        q = cell.joint_path(fitted.T_base_tcp)
    violations = check_joint_limits(q, cell.q_home_rad, fitted.dt, profile, fitted.segment)
    joints = JointTrajectory(q, fitted.dt, np.zeros(len(q), np.int64), start_rad=cell.q_home_rad)
    return ProfileFit(profile, fitted, joints, tuple(violations), fitted is not path)
