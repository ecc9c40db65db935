"""Export the planned path of many episodes as Doosan DRL programs and read each back against the DRL API.

    deburr-figures export [--suite test] [--perception oracle] [--out runs/export] [--keep-files]

For each episode of the suite: reset, export the path (:func:`~deburr_env.export.drl.drl_program`
on the simulated cell), read the program with :func:`~deburr_env.export.drl_check.read_drl`
(signatures and limits of the DSR API) and replay it on the A0509's kinematics. Figures:

| figure | meaning |
|---|---|
| refused programs | programs the reader refuses (a spline over 100 points, a bad argument, ...) |
| A/C jumps > 180° | consecutive posx targets whose A or C differ by more than 180° |
| repeated targets | targets equal to the pose the arm is at |
| manual edits | comments asking for an edit on the cell |
| unwinds as movej | transits exported as joint moves (the wrist turns a full turn) |
| replay joint error | joints after each replayed motion vs the planned joint path [rad] |
| target error | each target (through the fixture frame and TCP as written) vs its path sample [mm] |
| chord / spline error | planned cut samples off the polyline / a cubic spline through the waypoints [mm] |
| movej contacts | joint moves whose swept configurations touch the cell (MuJoCo collision check) |
| movej lowest TCP | lowest TCP height above the fixture while a movej sweeps [mm] |
| DRCF speed / accel over | joint samples (followed and exported) past the DRCF limits: differences from and to rest |
| exported speed / accel | largest exported ``velocities`` / ``accelerations`` (JSON read back), of the limits |
| exported rest | largest velocity or acceleration at a first or last point, fraction of the limits (0: at rest) |
| exported fields vs positions | the fields against the positions' own differences, fraction of the limits |
| cycle time planned / run | the path's duration as planned, and as retimed within the DRCF limits [s] |
| MoveIt profile | fits ``joint_limits.yaml`` of ``dsr_moveit_config_a0509`` once retimed for it; else which limit |

Writes ``summary.json`` and ``rows.json`` (one row per episode) to ``--out`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from deburr_env.cli import check_counts, make_parser, run

import numpy as np

__all__ = ["episode_row", "main", "spline_errors_mm"]

_EDIT_WORDS = ("unwind", "manual", "edit on the cell", "todo")


def build_parser() -> argparse.ArgumentParser:
    parser = make_parser("deburr-figures export", __doc__)
    parser.add_argument("--suite", default="test", help="benchmark suite (deburr_env.benchmark.suites.SUITES)")
    parser.add_argument("--episodes", type=int, default=0, help="first N episodes of the suite only (0: all)")
    parser.add_argument("--perception", default="oracle", choices=["oracle", "pipeline"], help="the env's planner")
    parser.add_argument("--out", type=Path, default=Path("runs/export"), help="output folder")
    parser.add_argument("--keep-files", action="store_true", help="keep every program as OUT/<seed>.drl")
    return parser


def spline_errors_mm(P_plan: np.ndarray, P_way: np.ndarray) -> tuple[float, float]:
    """Largest distance [mm] of planned positions ``P_plan`` ``(N, 3)`` from the polyline, and from a cubic
    spline (chord-length parameter), through the waypoints ``P_way`` ``(M, 3)`` (the first: where the spline starts).
    """
    from scipy.interpolate import make_interp_spline
    from scipy.spatial import cKDTree

    d = np.linalg.norm(np.diff(P_way, axis=0), axis=1)
    u = np.r_[0.0, np.cumsum(d)]
    fine = np.linspace(0.0, u[-1], max(int(u[-1] / 2e-5), 2))  # every 0.02 mm
    chords = np.stack([np.interp(fine, u, P_way[:, i]) for i in range(3)], axis=1)
    curve = make_interp_spline(u, P_way, k=min(3, len(u) - 1))(fine)
    return (float(cKDTree(chords).query(P_plan)[0].max() * 1e3), float(cKDTree(curve).query(P_plan)[0].max() * 1e3))


def _movej_sweeps(u, cell, reading, q_after) -> tuple[int, float]:
    """Joint moves inside the path whose sweep touches the cell, and the lowest TCP height during them [mm]."""
    from deburr_env.planning.toolpath import ToolPath
    from deburr_env.sim.robot import urdf_flange_pose

    touching, lowest = 0, np.inf
    for i, m in enumerate(reading.motions[1:], 1):
        if m.kind != "movej":
            continue
        f = np.linspace(0.0, 1.0, 101)[:, None]
        q = q_after[i - 1] + f * (m.q_rad - q_after[i - 1])
        T = np.stack([urdf_flange_pose(qi) for qi in q]) @ cell.T_flange_tcp
        z = (np.linalg.inv(cell.T_base_fixture) @ T)[:, 2, 3]
        lowest = min(lowest, float(z.min() * 1e3))
        sweep = ToolPath(T, T, np.zeros(len(T), np.int8), np.zeros(len(T), np.int16), 1.0, 1.0)
        check = u.path_checker.check(sweep, q_start=q_after[i - 1])
        touching += check.reason == "collision"
    return touching, lowest


def _limit_figures(u, path, cell, q_plan) -> dict:
    """The joint samples against the DRCF limits, the exported trajectory read back, the cycle time planned and
    run, and the MoveIt profile."""
    import json
    import tempfile

    from deburr_env.control.retime import joint_rates
    from deburr_env.export.joints import JointTrajectory, read_points
    from deburr_env.export.limits import DRCF, fit_to_profile

    v_max, a_max = np.asarray(DRCF.speed_rad_s), np.asarray(DRCF.accel_rad_s2)
    qd, qdd = joint_rates(q_plan, cell.q_home_rad, path.dt)
    with tempfile.TemporaryDirectory() as tmp:  # what a controller gets: the file, rounded as written
        file = Path(tmp) / "joints.json"
        JointTrajectory(q_plan, path.dt, np.zeros(len(q_plan), np.int64), start_rad=cell.q_home_rad).to_json(file)
        exported = read_points(json.loads(file.read_text())["points"], path.dt, v_max, a_max)
    tol = 1 + 1e-9
    moveit = fit_to_profile(path, cell, "moveit")
    return {"drcf_speed_over": int((np.abs(qd) > v_max * tol).any(axis=1).sum()),
            "drcf_accel_over": int((np.abs(qdd) > a_max * tol).any(axis=1).sum()),
            **{f"exported_{k}": v for k, v in exported.items()},
            "peak_speed_fraction": float((np.abs(qd) / v_max).max()),
            "peak_accel_fraction": float((np.abs(qdd) / a_max).max()),
            "planned_cycle_s": u.path_planned_steps * path.dt, "cycle_s": len(path) * path.dt,
            "retimes": u.path_retimes, "moveit_fits": moveit.fits, "moveit_cycle_s": len(moveit.path) * path.dt,
            "moveit_violations": [str(v) for v in moveit.violations],
            "moveit_limits": sorted({f"{v.joint} {v.limit} ({v.segment})" for v in moveit.violations})}


def episode_row(env, episode, cell, keep: Path | None = None) -> dict:
    """Reset ``env`` on ``episode``, export its path, read and replay the program; the figures of one episode."""
    from deburr_env.export.drl import drl_program
    from deburr_env.export.drl_check import DrlError, read_drl

    env.reset(seed=episode.seed, options=episode.options)
    u = env.unwrapped
    path = u.path
    t0 = time.perf_counter()
    prog = drl_program(path, cell, title=f"SoleDeburr episode seed {episode.seed}")
    seconds = time.perf_counter() - t0
    if keep is not None:
        prog.write(keep / f"{episode.seed}.drl")
    row = {"seed": episode.seed, "export_seconds": seconds, "motions": len(prog.moves),
           "splines": len(prog.spline_points), "max_spline_points": max(prog.spline_points, default=0),
           "split_cuts": prog.split_cuts, "unwinds": prog.unwinds}
    try:
        reading = read_drl(prog.text)
        q_after = reading.replay()
    except DrlError as exc:
        return {**row, "refused": str(exc)}
    q_plan = cell.joint_path(path.T_base_tcp)
    joint_err = max(float(np.abs(qr - (q_plan[mv.samples[-1]] if mv.samples[-1] >= 0 else cell.q_home_rad)).max())
                    for qr, mv in zip(q_after, prog.moves))
    target_err, chord, spline = 0.0, 0.0, 0.0
    prev = -1
    for m, mv in zip(reading.motions, prog.moves):
        if m.T_base_tcp is not None:
            target_err = max(target_err, float(np.abs(m.T_base_tcp[:, :3, 3] - path.T_base_tcp[list(mv.samples), :3, 3])
                                               .max() * 1e3))
        if mv.kind.endswith("movesx"):
            plan = path.T_base_tcp[prev:mv.samples[-1] + 1, :3, 3]
            way = np.vstack([path.T_base_tcp[prev, :3, 3], m.T_base_tcp[:, :3, 3]])
            c, s = spline_errors_mm(plan, way)
            chord, spline = max(chord, c), max(spline, s)
        prev = mv.samples[-1]
    touching, lowest = _movej_sweeps(u, cell, reading, q_after)
    row.update(_limit_figures(u, path, cell, q_plan))
    edits = sum(any(w in c.lower() for w in _EDIT_WORDS) for c in reading.comments)
    return {**row, "refused": "", "angle_jumps": reading.angle_jumps(), "repeated_targets": reading.repeated_targets(),
            "manual_edits": edits, "replay_joint_error_rad": joint_err, "target_error_mm": target_err,
            "chord_error_mm": chord, "spline_error_mm": spline, "movej_contacts": touching,
            "movej_lowest_tcp_mm": lowest if np.isfinite(lowest) else None}


def _summary(rows: list[dict]) -> dict:
    ok = [r for r in rows if not r["refused"]]
    low = [r["movej_lowest_tcp_mm"] for r in ok if r["movej_lowest_tcp_mm"] is not None]
    pick = lambda k: np.array([r[k] for r in ok], dtype=np.float64)  # noqa: E731
    return {"programs": len(rows), "refused": len(rows) - len(ok),
            "splines": int(sum(r["splines"] for r in rows)),
            "max_spline_points": int(max(r["max_spline_points"] for r in rows)),
            "split_cuts": int(sum(r["split_cuts"] for r in rows)),
            "angle_jumps": int(pick("angle_jumps").sum()), "repeated_targets": int(pick("repeated_targets").sum()),
            "manual_edits": int(pick("manual_edits").sum()), "unwinds_as_movej": int(sum(r["unwinds"] for r in rows)),
            "replay_joint_error_rad_max": float(pick("replay_joint_error_rad").max()),
            "target_error_mm_max": float(pick("target_error_mm").max()),
            "chord_error_mm_max": float(pick("chord_error_mm").max()),
            "chord_error_mm_p95": float(np.percentile(pick("chord_error_mm"), 95)),
            "spline_error_mm_max": float(pick("spline_error_mm").max()),
            "spline_error_mm_p95": float(np.percentile(pick("spline_error_mm"), 95)),
            "movej_contacts": int(pick("movej_contacts").sum()),
            "movej_lowest_tcp_mm": min(low) if low else None,
            "export_ms_median": float(np.median([r["export_seconds"] for r in rows]) * 1e3),
            **_limit_summary(ok)}


def _limit_summary(ok: list[dict]) -> dict:
    from collections import Counter

    pick = lambda k: np.array([r[k] for r in ok], dtype=np.float64)  # noqa: E731
    planned, run = pick("planned_cycle_s"), pick("cycle_s")
    limits = Counter(lim for r in ok for lim in r["moveit_limits"])
    return {"drcf_speed_over_samples": int(pick("drcf_speed_over").sum()),
            "drcf_accel_over_samples": int(pick("drcf_accel_over").sum()),
            "exported_speed_fraction_max": float(pick("exported_speed").max()),
            "exported_accel_fraction_max": float(pick("exported_acceleration").max()),
            "exported_rest_fraction_max": float(pick("exported_rest").max()),
            "exported_velocity_vs_positions_max": float(pick("exported_velocity_vs_positions").max()),
            "exported_acceleration_vs_positions_max": float(pick("exported_acceleration_vs_positions").max()),
            "peak_speed_fraction_max": float(pick("peak_speed_fraction").max()),
            "peak_accel_fraction_max": float(pick("peak_accel_fraction").max()),
            "paths_retimed": int((pick("retimes") > 0).sum()),
            "planned_cycle_s_mean": float(planned.mean()), "cycle_s_mean": float(run.mean()),
            "cycle_increase_pct_mean": float(((run / planned) - 1).mean() * 100),
            "cycle_increase_pct_max": float(((run / planned) - 1).max() * 100),
            "moveit_fit_share": float(np.mean([r["moveit_fits"] for r in ok])),
            "moveit_cycle_s_mean": float(pick("moveit_cycle_s").mean()),
            "moveit_limits": dict(limits.most_common())}


def _bench(args: argparse.Namespace) -> None:
    check_counts(args, episodes=0)
    from deburr_env.benchmark.suites import suite
    from deburr_env.export.robot_cell import RobotCell
    from deburr_env.results.record import command_line
    from deburr_env.tools.bench_output import machine, write_summary

    import gymnasium as gym
    from tqdm import tqdm

    episodes = suite(args.suite)
    if args.episodes:
        episodes = episodes[:args.episodes]
    args.out.mkdir(parents=True, exist_ok=True)
    env = gym.make("SoleDeburr-v0", perception=args.perception)
    cell = RobotCell.from_model(env.unwrapped.model)
    rows = [episode_row(env, e, cell, args.out if args.keep_files else None) for e in tqdm(episodes, desc="export")]
    env.close()
    summary = {"suite": args.suite, "perception": args.perception, "machine": machine(), **_summary(rows)}
    write_summary(args.out, rows, summary, command_line("deburr-figures export", args.argv))


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    parser.set_defaults(argv=argv)  # the command line, for the summary it writes
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
