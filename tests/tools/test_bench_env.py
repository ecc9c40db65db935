"""deburr-figures env: the physics-only bound and the step's cost against it, in one run."""

from __future__ import annotations

from deburr_env.results.tables import env_table
from deburr_env.tools.bench_env import physics_bound, throughput


def test_the_physics_alone_bounds_the_env_step():
    bound = physics_bound(200)
    step = throughput("SoleDeburr-v0", 200, perception="oracle")
    assert bound > step > 0  # the env's step is the physics and more


def test_the_table_reports_the_ratios_to_the_physics_bound():
    record = {"modes": {}, "throughput_steps_s": {"SoleDeburr-v0": 500.0, "Pusher-v5": 5000.0, "physics_only": 2000.0,
                                                  "SoleDeburrCellSevere-v3 control steps": 400.0}}
    text = env_table(record)
    assert "SoleDeburr-v0 0.25" in text and "SoleDeburrCellSevere-v3 (force-control underneath, 400 control " \
        "steps/s) 0.20" in text


def test_memory_over_resets_records_the_box_and_the_growth_after_warm_up():
    from deburr_env.results.tables import memory_table
    from deburr_env.tools.bench_env import memory_over_resets

    run = memory_over_resets(4, warm_up=2, refiner_box="fixed")
    assert run["refiner_box"] == "fixed" and set(run["rss_mib"]) == {2, 4}
    assert run["growth_after_warm_up_mib"] == round(run["rss_mib"][4] - run["rss_mib"][2], 1)
    table = memory_table({"runs": [run, {**run, "refiner_box": "tight"}]})
    assert "| fixed | 4 |" in table and "| tight | 4 |" in table
    old = {k: v for k, v in run.items() if k != "refiner_box"}  # a record from before the boxes
    assert "| tight | 4 |" in memory_table(old)
