"""deburr-bench --cell N: the cell's test soles, the in-cell task for the controllers, the reach in every row."""

from __future__ import annotations

from deburr_env import CELL_REACH_MM
from deburr_env.benchmark.episode_task import _env_for, run_episode
from deburr_env.benchmark.run import main as bench_main
from deburr_env.benchmark.suites import suite
from deburr_env.results.cell_tables import cells_table, in_cell_table
from deburr_env.tools.bench_in_cell import gap_figures

import pytest


def test_in_a_cell_the_controllers_run_the_in_cell_task_and_the_ceiling_its_own_residual():
    fc_env, fc_policy = _env_for("force-control", "severe", False, "plain", 0, 3)
    assert fc_policy is None  # the task's own controller acts: the agent's action is zero
    core = fc_env.unwrapped
    assert core.cell == 3 and core.residual_on == "feedforward" and core.observe_plan
    assert core.max_offset == pytest.approx(CELL_REACH_MM["severe"] * 1e-3)
    oc_env, oc_policy = _env_for("oracle-correction", "severe", False, "plain", 0, 3)
    assert oc_env.unwrapped.base_policy is None and oc_env.unwrapped.max_offset == core.max_offset
    plain_env, _ = _env_for("force-control", "severe", False, "plain", 0, None)
    assert plain_env.unwrapped.cell is None and plain_env.unwrapped.residual_on == "output"


def test_a_row_in_a_cell_records_the_cell_and_how_much_of_the_ceiling_the_reach_clips():
    ep = suite("cell3-test")[0]
    row = run_episode("force-control", ep, "severe", False, cell=3)
    assert row["cell"] == 3 and 0.0 <= row["ceiling_clipped_fraction"] <= 1.0
    assert row["beyond_reach"] == (row["ceiling_clipped_fraction"] > 0.05)
    assert "cell" not in run_episode("oracle", suite("smoke")[0], "typical", False)


def test_a_cell_needs_errors_and_defaults_to_its_test_soles(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench_main(["--planner", "oracle", "--cell", "2", "--out", str(tmp_path)])
    assert "--uncertainty typical or severe" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        bench_main(["--planner", "oracle", "--suite", "cell2-everything", "--out", str(tmp_path)])
    assert "cellN-val" in capsys.readouterr().err


def _rows(planner, removed, gouge=1.0, n=6):
    return [{"planner": planner, "seed": s, "removed_burr_fraction": removed + 0.01 * s, "gouge_mm2": gouge,
             "failure": "", "beyond_reach": s == 0} for s in range(n)]


def test_the_gap_figures_pair_the_soles_and_give_the_share_of_the_gap():
    rows = _rows("force-control", 0.2) + _rows("oracle-correction", 0.8) + _rows("RL", 0.5) + _rows("run-to-run", 0.4)
    f = gap_figures(rows, "RL")
    assert f["episodes"] == 6 and f["share_of_gap"] == pytest.approx(0.5)
    assert f["rl_minus_fc"]["mean"] == pytest.approx(0.3) and f["rl_minus_run_to_run"]["mean"] == pytest.approx(0.1)
    assert f["beyond_reach"] == 1
    table = in_cell_table({"level": "severe", "runs": [{"cell": 1, "seed": 0, "timesteps": 10, "wall_s": 60,
                                                          "figures": f}], "pooled": {**f, "cells": [1]}})
    assert "50 %" in table and "pooled: 1" in table
    cells = {"level": "severe", "split": "val", "planners": ["force-control"], "cells": {"4": {
        "errors": {"hand_eye_mm": 1.0, "hand_eye_deg": 2.0, "focal_pct": 0.5, "plate_mm": 0.1, "tcp_mm": 0.3,
                   "tcp_tilt_deg": 0.4}, "means": {"force-control": {"removed_burr_fraction": 0.25, "gouge_mm2": 3.0}},
        "ceiling_clipped_fraction": 0.2, "beyond_reach": True}}}
    assert "| 4 (beyond reach) |" in cells_table(cells) and "25.0 / 3.0" in cells_table(cells)
