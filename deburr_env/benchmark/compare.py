"""Paired comparison of planners on the same episodes: the difference, seed by seed, with its 95 % CI.

Two planners run on the same seeds see the same soles, placements and cell errors, so the
per-episode difference removes most of the spread between soles; its Student-t interval is
what says whether one beats the other (``deburr-bench --baseline NAME``).
"""

from __future__ import annotations

import math

from deburr_env.text import markdown_code

import numpy as np

__all__ = ["PAIRED_KEYS", "paired_differences", "paired_table"]

#: Scores compared, with their scale and unit in the table.
PAIRED_KEYS = (("net_removed_mm2", 1.0, "net removed [mm²]"), ("removed_burr_fraction", 100.0, "removed burr [points]"),
               ("removed_clamp_free_fraction", 100.0, "clamp-free removed [points]"), ("gouge_mm2", 1.0, "gouge [mm²]"))


def _ci95(x: np.ndarray) -> float:
    from scipy import stats

    if len(x) < 2:
        return float("nan")
    return float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / math.sqrt(len(x)))


def paired_differences(rows: list[dict], baseline: str) -> dict[str, dict]:
    """Per planner other than ``baseline``: episodes paired, and mean, CI half-width of (planner - baseline).

    Episodes that raised (``failure`` starting ``"error"``) are left out of both sides.
    """
    def ok(r: dict) -> bool:
        return not str(r["failure"]).startswith("error")

    base = {r["seed"]: r for r in rows if r["planner"] == baseline and ok(r)}
    out: dict[str, dict] = {}
    for spec in dict.fromkeys(r["planner"] for r in rows):
        if spec == baseline:
            continue
        pairs = [(r, base[r["seed"]]) for r in rows if r["planner"] == spec and ok(r) and r["seed"] in base]
        entry: dict = {"baseline": baseline, "episodes": len(pairs)}
        for key, _, _ in PAIRED_KEYS:
            d = np.array([a[key] - b[key] for a, b in pairs], dtype=np.float64)
            entry[key] = {"mean": float(d.mean()) if len(d) else float("nan"), "ci95": _ci95(d)}
        out[spec] = entry
    return out


def paired_table(paired: dict[str, dict]) -> str:
    """Markdown table of :func:`paired_differences`; a difference whose CI excludes 0 is marked."""
    if not paired:
        return ""
    baseline = next(iter(paired.values()))["baseline"]
    lines = [f"Paired differences to {markdown_code(baseline)} on the same episodes, mean ± 95 % CI "
             "(* : the interval excludes 0).", "",
             "| planner | episodes | " + " | ".join(label for _, _, label in PAIRED_KEYS) + " |",
             "|---|---|" + "---|" * len(PAIRED_KEYS)]
    for spec, e in paired.items():
        cells = []
        for key, scale, _ in PAIRED_KEYS:
            m, c = e[key]["mean"] * scale, e[key]["ci95"] * scale
            star = "*" if math.isfinite(c) and abs(m) > c else ""
            cells.append(f"{m:+.1f} ± {c:.1f}{star}" if math.isfinite(c) else f"{m:+.1f}")
        lines.append(f"| {markdown_code(spec)} | {e['episodes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
