"""Paired comparison of planners on the same episodes: the difference, seed by seed, with two tests.

Two planners run on the same seeds see the same soles, placements and cell errors, so the
per-episode difference removes most of the spread between soles (``deburr-bench --baseline
NAME``). Each difference is reported with its Student-t 95 % interval (about the mean) and the
Wilcoxon signed-rank test (about the median: a few large swings cannot carry it), with the
median and the wins and losses; it counts as significant only where both tests agree (the
interval excludes 0 and the signed-rank p < 0.05, on the same side).
"""

from __future__ import annotations

import math

from deburr_env.text import markdown_code

import numpy as np

__all__ = ["PAIRED_KEYS", "paired_difference", "paired_differences", "paired_table"]

#: Scores compared, with their scale and unit in the table.
PAIRED_KEYS = (("net_removed_mm2", 1.0, "net removed [mm²]"), ("removed_burr_fraction", 100.0, "removed burr [points]"),
               ("removed_clamp_free_fraction", 100.0, "clamp-free removed [points]"), ("gouge_mm2", 1.0, "gouge [mm²]"))


def _ci95(x: np.ndarray) -> float:
    from scipy import stats

    if len(x) < 2:
        return float("nan")
    return float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / math.sqrt(len(x)))


def paired_difference(a, b) -> dict:
    """Statistics of the paired differences ``a - b``: mean and t-interval half-width, median, wins (> 0),
    losses (< 0), the signed-rank test's two-sided p, and ``significant`` (-1, 0 or +1: both tests agree)."""
    from scipy import stats

    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    out = {"mean": float(d.mean()) if len(d) else float("nan"), "ci95": _ci95(d),
           "median": float(np.median(d)) if len(d) else float("nan"),
           "wins": int((d > 0).sum()), "losses": int((d < 0).sum()), "p_signed_rank": float("nan")}
    if np.count_nonzero(d) >= 2:
        out["p_signed_rank"] = float(stats.wilcoxon(d, zero_method="wilcox").pvalue)
    t_side = int(np.sign(out["mean"])) if math.isfinite(out["ci95"]) and abs(out["mean"]) > out["ci95"] else 0
    w_side = int(np.sign(out["median"] or out["mean"])) if out["p_signed_rank"] < 0.05 else 0
    out["significant"] = t_side if t_side == w_side else 0
    return out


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
        keys = [k for k, _, _ in PAIRED_KEYS] + (["return"] if all("return" in a and "return" in b
                                                                    for a, b in pairs) and pairs else [])
        for key in keys:
            entry[key] = paired_difference([a[key] for a, _ in pairs], [b[key] for _, b in pairs])
        out[spec] = entry
    return out


def paired_table(paired: dict[str, dict]) -> str:
    """Markdown table of :func:`paired_differences`; a difference whose CI excludes 0 is marked."""
    if not paired:
        return ""
    baseline = next(iter(paired.values()))["baseline"]
    lines = [f"Paired differences to {markdown_code(baseline)} on the same episodes: mean ± 95 % t-interval; "
             "median; episodes above/below 0; signed-rank p (* : both tests agree that it differs from 0).", "",
             "| planner | episodes | " + " | ".join(label for _, _, label in PAIRED_KEYS) + " |",
             "|---|---|" + "---|" * len(PAIRED_KEYS)]
    for spec, e in paired.items():
        cells = []
        for key, scale, _ in PAIRED_KEYS:
            d = e[key]
            m, c = d["mean"] * scale, d["ci95"] * scale
            star = "*" if d.get("significant") else ""
            interval = f"{m:+.1f} ± {c:.1f}{star}" if math.isfinite(c) else f"{m:+.1f}"
            if "median" in d:
                interval += f"; {d['median'] * scale:+.1f}; {d['wins']}/{d['losses']}; p {d['p_signed_rank']:.2g}"
            cells.append(interval)
        lines.append(f"| {markdown_code(spec)} | {e['episodes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
