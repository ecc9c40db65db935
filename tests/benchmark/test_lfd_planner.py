from deburr_env.benchmark import make_planner
from deburr_env.exceptions import WeightsError
from deburr_env.lfd.orientation import LEARNED_ORIENTATION, load_learned_orientation
from deburr_env.planning.planners import PipelinePlanner

import numpy as np
import pytest


def test_lfd_plans_with_the_shipped_learned_orientation():
    bench = make_planner("lfd")
    R, manifest = load_learned_orientation(LEARNED_ORIENTATION)
    assert isinstance(bench.planner, PipelinePlanner)
    assert np.allclose(bench.planner.T_burr_tcp[:3, :3], R)
    assert manifest["figures"]["frames_total"] == [116, 116, 116]  # the thesis' protocol


def test_lfd_names_a_missing_file(tmp_path):
    with pytest.raises(WeightsError, match="deburr-lfd learn"):
        make_planner(f"lfd:{tmp_path / 'none.json'}")
