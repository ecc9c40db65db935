"""deburr-figures cutting --figure: the partly cut sole is drawn on the env's own path, and the arm never
touches the cell on the way (the expert strokes alone would put the blade into the plate)."""

from __future__ import annotations

from deburr_env.tools.bench_cutting import partly_cut_figure

from PIL import Image


def test_the_partly_cut_figure_runs_the_planned_path_without_touching_the_cell(tmp_path):
    info = partly_cut_figure(tmp_path / "cut.png", seed=0, n_burrs=1)
    assert Image.open(tmp_path / "cut.png").size == (1280, 480)  # wrist view beside the overview
    assert 0.0 < info["removed_fraction"] < 1.0  # one burr off, not all
    assert info["tracking_mm_max"] < 0.5 and info["gouge_mm2"] < 1.0
