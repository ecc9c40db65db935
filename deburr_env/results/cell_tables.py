"""Markdown tables of learning in a cell: the benchmark's cells (``deburr-figures cells``) and RL trained in them
(``deburr-figures in-cell``); the results pages' ``{{ cells PATH }}`` and ``{{ in-cell PATH }}``.

As in :mod:`~deburr_env.results.tables`: each takes the data as its command wrote it and returns Markdown.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cells_table", "in_cell_table"]


def cells_table(result: dict) -> str:
    """``deburr-figures cells``' result: one row per cell (errors, reach, removal per planner, the ceiling's lead
    over force-control)."""
    planners = result["planners"]
    head = ("| cell | hand–eye [mm / deg] | focal [%] | plate [mm] | TCP [mm / deg] | ceiling clipped [%] | "
            + " | ".join(f"{p} removed [%] / gouge [mm²]" for p in planners)
            + " | ceiling − FC [points] |")
    lines = [f"Level `{result['level']}`, the cells' `{result['split']}` soles.", "", head,
             "|" + "---|" * (7 + len(planners))]
    for cell, e in result["cells"].items():
        x = e["errors"]
        gap = e.get("ceiling_minus_fc")
        gap_text = (f"{100 * gap['mean']:+.1f} ± {100 * gap['ci95']:.1f}, p {gap['p_signed_rank']:.2g}"
                    if gap else "")
        flag = " (beyond reach)" if e["beyond_reach"] else ""
        means = " | ".join(f"{100 * e['means'][p]['removed_burr_fraction']:.1f} / {e['means'][p]['gouge_mm2']:.1f}"
                           for p in planners)
        lines.append(f"| {cell}{flag} | {x['hand_eye_mm']:.2f} / {x['hand_eye_deg']:.2f} | {x['focal_pct']:+.2f} | "
                     f"{x['plate_mm']:+.2f} | {x['tcp_mm']:.2f} / {x['tcp_tilt_deg']:.2f} | "
                     f"{100 * e['ceiling_clipped_fraction']:.1f} | {means} | {gap_text} |")
    return "\n".join(lines)


def _paired_text(d: dict, scale: float = 100.0, unit: str = "") -> str:
    return (f"{scale * d['mean']:+.1f} ± {scale * d['ci95']:.1f}{unit}, median {scale * d['median']:+.1f}, "
            f"{d['wins']}/{d['losses']}, p {d['p_signed_rank']:.2g}")


def in_cell_table(result: dict) -> str:
    """``deburr-figures in-cell``'s result: per run and pooled, RL against force-control, the ceiling, run-to-run."""
    head = ("| cell | run: seed, steps, wall (chosen at step) | soles | FC / ceiling / RL removed [%] | "
            "RL − FC [points] | share of the gap | start − FC [points] | RL − run-to-run [points] | "
            "RL − FC gouge [mm²] | beyond reach |")
    lines = [f"Level `{result['level']}`, each cell's test soles; paired differences: mean ± 95 % t-interval, "
             "median, wins/losses, signed-rank p.", "", head, "|" + "---|" * 10]

    def row(name: str, run: str, f: dict, start: dict | None) -> str:
        m = f["means"]
        r2r = _paired_text(f["rl_minus_run_to_run"]) if "rl_minus_run_to_run" in f else ""
        start_text = _paired_text(start["rl_minus_fc"]) if start else ""
        share = f"{100 * f['share_of_gap']:.0f} %" if np.isfinite(f["share_of_gap"]) else "no gap"
        return (f"| {name} | {run} | {f['episodes']} | {100 * m['force-control']:.1f} / "
                f"{100 * m['oracle-correction']:.1f} / {100 * m['rl']:.1f} | {_paired_text(f['rl_minus_fc'])} | "
                f"{share} | {start_text} | {r2r} | "
                f"{_paired_text(f['gouge_rl_minus_fc'], 1.0)} | {f['beyond_reach']} |")

    for e in result["runs"]:
        wall = f"{e['wall_s'] / 60:.0f} min" if e.get("wall_s") else "?"
        lines.append(row(str(e["cell"]), f"seed {e.get('seed')}, {e.get('timesteps')}, {wall} "
                                         f"({e.get('chosen_at', e.get('timesteps'))})", e["figures"],
                         e.get("start_figures")))
    p = result["pooled"]
    lines.append(row("pooled: " + ", ".join(map(str, p["cells"])), "the first run of each cell", p, None))
    return "\n".join(lines)
