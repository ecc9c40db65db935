"""Learning curves of a ``deburr-train`` run: training return, and held-out return, removal and gouge."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

__all__ = ["plot_learning_curves", "read_monitor"]


def read_monitor(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(cumulative steps at each episode's end, its return) from the Monitor CSVs in ``folder``."""
    lengths, returns, times = [], [], []
    for path in sorted(Path(folder).glob("*.monitor.csv")):
        for line in path.read_text().splitlines():
            if line.startswith("#") or line.startswith("r,") or not line.strip():
                continue  # the JSON header, the column names (a resumed run appends without them)
            r, n, t = line.split(",")[:3]
            returns.append(float(r))
            lengths.append(float(n))
            times.append(float(t))
    if not returns:
        return np.zeros(0), np.zeros(0)
    order = np.argsort(times, kind="stable")
    return np.cumsum(np.array(lengths)[order]), np.array(returns)[order]


def plot_learning_curves(run: Path, out_png: Path, title: str = "") -> Path:
    """Plot ``run``'s ``monitor/`` and ``eval.csv`` into ``out_png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run)
    steps, returns = read_monitor(run / "monitor")
    evals = []
    if (run / "eval.csv").is_file():
        with (run / "eval.csv").open() as f:
            evals = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
    if len(returns):
        window = max(1, min(20, len(returns) // 5))
        smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
        axes[0].plot(steps, returns, ".", alpha=0.3, ms=3, label="episode")
        axes[0].plot(steps[window - 1:], smooth, label=f"mean of {window}")
    if evals:
        x = [e["timesteps"] for e in evals]
        axes[0].plot(x, [e["return"] for e in evals], "o-", label="held-out")
        axes[1].plot(x, [100 * e["removed_burr_fraction"] for e in evals], "o-", label="removed")
        axes[1].plot(x, [100 * e["removed_clamp_free_fraction"] for e in evals], "s--", label="clamp-free")
        axes[2].plot(x, [e["gouge_mm2"] for e in evals], "o-")
    axes[0].set(xlabel="steps", ylabel="return", title="return")
    axes[1].set(xlabel="steps", ylabel="%", title="held-out removed burr")
    axes[2].set(xlabel="steps", ylabel="mm²", title="held-out gouge")
    for ax in axes[:2]:
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=80)
    plt.close(fig)
    return out_png
