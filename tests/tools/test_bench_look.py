"""deburr-figures look: the reset's time comes with its perception stages, from the reset that ran."""

from __future__ import annotations

from deburr_env.tools.bench_look import time_resets


def test_the_reset_timing_names_each_perception_stage_and_the_plans():
    resets, stages = time_resets("workshop", 2)
    assert len(resets) == 2 and all(t > 0 for t in resets)
    assert set(stages) == {"segment", "reconstruct", "match", "burrs", "plans"}
    assert all(len(v) == 2 for v in stages.values()) and all(p >= 1 for p in stages["plans"])
    # the stages are part of the reset that ran them
    assert all(sum(stages[k][i] for k in ("segment", "reconstruct", "match", "burrs")) < resets[i] for i in range(2))
