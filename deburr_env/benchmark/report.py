"""The benchmark's tables: per-planner means with 95 % confidence intervals, and the Markdown leaderboard."""

from __future__ import annotations

import math

from deburr_env.text import markdown_code

import numpy as np

__all__ = ["SCORE_KEYS", "leaderboard", "results_markdown", "summarise"]

#: The end-of-episode scores each row holds and the summary averages.
SCORE_KEYS = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "net_removed_mm2",
              "removed_clamp_free_fraction", "path_error_mm", "path_error_max_mm", "tracking_error_mm",
              "tracking_error_max_mm", "poa", "passes", "removed_pass2_mm2", "gouge_pass2_mm2")


def _ci95(x: np.ndarray) -> float:
    """Half-width of the 95 % confidence interval of the mean (Student t)."""
    if len(x) < 2:
        return float("nan")
    from scipy import stats

    return float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / math.sqrt(len(x)))


def summarise(rows: list[dict]) -> dict[str, dict]:
    """Per planner: episodes, failures, and mean and 95 % CI half-width of every score."""
    out: dict[str, dict] = {}
    for spec in dict.fromkeys(r["planner"] for r in rows):
        mine = [r for r in rows if r["planner"] == spec]
        scored = [r for r in mine if not str(r["failure"]).startswith("error")]
        s = {"episodes": len(mine), "failures": sum(bool(r["failure"]) for r in mine),
             "errors": len(mine) - len(scored), "path_check_fails": sum(bool(r.get("path_check")) for r in mine)}
        for k in SCORE_KEYS:
            x = np.array([r[k] for r in scored], dtype=np.float64)
            s[k] = {"mean": float(x.mean()) if len(x) else float("nan"), "ci95": _ci95(x)}
        out[spec] = s
    return out


def leaderboard(summary: dict[str, dict], suite_name: str) -> str:
    """Markdown leaderboard, ranked by net removed area: removed burr minus gouge [mm²] (the question:
    which planner removes the most burr without gouging the sole)."""
    def cell(s, k, scale=1.0, digits=1):
        if k not in s:  # a summary written before this score existed
            return "–"
        m, c = s[k]["mean"] * scale, s[k]["ci95"] * scale
        return f"{m:.{digits}f} ± {c:.{digits}f}" if math.isfinite(c) else f"{m:.{digits}f}"

    lines = [f"Suite `{suite_name}` ({next(iter(summary.values()))['episodes']} episodes a planner); "
             "mean ± 95 % confidence interval.", "",
             "| rank | planner | net removed [mm²] | removed burr [%] | clamp-free burr removed [%] | gouge [mm²] "
             "| second pass: removed / gouge [mm²] | path error [mm] | POA [%] | failures | paths failing the check |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    ranked = sorted(summary.items(), key=lambda kv: -kv[1]["net_removed_mm2"]["mean"])
    for i, (spec, s) in enumerate(ranked, 1):
        lines.append(f"| {i} | {markdown_code(spec)} | {cell(s, 'net_removed_mm2', 1, 0)} | "
                     f"{cell(s, 'removed_burr_fraction', 100)} | "
                     f"{cell(s, 'removed_clamp_free_fraction', 100)} | {cell(s, 'gouge_mm2', 1, 2)} | "
                     f"{cell(s, 'removed_pass2_mm2', 1, 1)} / {cell(s, 'gouge_pass2_mm2', 1, 2)} | "
                     f"{cell(s, 'path_error_mm', 1, 3)} | {cell(s, 'poa', 100, 2)} | {s['failures']} | "
                     f"{s.get('path_check_fails', '–')} |")
    return "\n".join(lines) + "\n"


def results_markdown(results: dict) -> str:
    """``results.md`` from ``results.json`` (what ``deburr-bench`` writes): the leaderboard under its suite's
    label, and the paired differences to the baseline when there is one."""
    from deburr_env.benchmark.compare import paired_table
    from deburr_env.benchmark.suites import SUITES

    suite = results["suite"]
    label = suite if suite in SUITES else f"seeds {suite}"
    if results["uncertainty"] != "none":
        label += f", uncertainty {results['uncertainty']}"
    if results.get("env_version", 0) >= 1:
        label += f", SoleDeburr-v{results['env_version']}"
    elif results.get("look", "plain") == "workshop":
        label += ", workshop look"
    board = leaderboard(results["summary"], label + ("" if results.get("reclamp", True) else ", one pass"))
    if results.get("paired"):
        board += "\n" + paired_table(results["paired"])
    return board
