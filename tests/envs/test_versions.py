"""Registered versions: each new id is its predecessor with ``NEXT_VERSION_KWARGS``; the old ids keep theirs."""

from __future__ import annotations

import deburr_env
from deburr_env import CELL_TASK_KWARGS, CELL_TASK_V1_KWARGS, ENV_IDS, NEXT_VERSION_KWARGS
from deburr_env.sim.look import LookConfig

import gymnasium as gym
import numpy as np
import pytest

# Each id with the id it is a new version of.
SUCCESSORS = {"SoleDeburr-v1": "SoleDeburr-v0", "SoleDeburrCell-v1": "SoleDeburrCell-v0",
              "SoleDeburrCellForce-v1": "SoleDeburrCellForce-v0",
              "SoleDeburrCellTypical-v2": "SoleDeburrCellTypical-v1",
              "SoleDeburrCellSevere-v2": "SoleDeburrCellSevere-v1"}


def test_every_id_is_registered_with_its_arguments():
    for env_id, kwargs in ENV_IDS.items():
        assert gym.spec(env_id).kwargs == kwargs
        assert gym.spec(env_id).entry_point == "deburr_env.envs.factory:make_sole_deburr_env"
        assert gym.spec(env_id).max_episode_steps is None


@pytest.mark.parametrize("new, old", sorted(SUCCESSORS.items()))
def test_a_new_version_is_its_predecessor_in_the_workshop_look_with_one_view_per_placement(new, old):
    assert ENV_IDS[new] == {**ENV_IDS[old], **NEXT_VERSION_KWARGS}
    assert "look" not in ENV_IDS[old]


def test_the_old_ids_keep_the_arguments_their_results_were_measured_with():
    assert ENV_IDS["SoleDeburr-v0"] == {}
    assert ENV_IDS["SoleDeburrCell-v0"] == CELL_TASK_KWARGS
    assert ENV_IDS["SoleDeburrCellForce-v0"] == {**CELL_TASK_KWARGS, "base_policy": "force-control"}
    for env_id, level in deburr_env.CELL_TASK_V1_LEVELS.items():
        assert ENV_IDS[env_id] == {**CELL_TASK_V1_KWARGS, "uncertainty": level}
    # The in-cell tasks (version 3) are new tasks beside these (tests/envs/test_task_v3.py).
    assert set(ENV_IDS) == (set(SUCCESSORS) | set(SUCCESSORS.values()) | set(deburr_env.CELL_TASK_V3_LEVELS)
                            | {"SoleDeburr-v2"})


def test_v2_is_v1_with_the_refiner_on_fixed_sizes_and_the_rings_fitted():
    assert ENV_IDS["SoleDeburr-v2"] == {**ENV_IDS["SoleDeburr-v1"], "refiner_box": "fixed", "fit_rings": True}
    assert all("refiner_box" not in kwargs and "fit_rings" not in kwargs for env_id, kwargs in ENV_IDS.items()
               if env_id != "SoleDeburr-v2")


def test_v1_renders_the_workshop_look_and_v0_the_plain_one():
    v0, v1 = gym.make("SoleDeburr-v0", render_mode="rgb_array"), gym.make("SoleDeburr-v1", render_mode="rgb_array")
    try:
        assert v0.unwrapped.look is None and isinstance(v1.unwrapped.look, LookConfig)
        v0.reset(seed=710_000)
        v1.reset(seed=710_000)
        a, b = v0.render(), v1.render()
        assert a.shape == b.shape
        # the same cell, another picture: sole colour, light and clutter change most pixels
        assert np.mean(np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > 8) > 0.3
    finally:
        v0.close()
        v1.close()


@pytest.mark.parametrize("old, new", [("SoleDeburr-v0", "SoleDeburr-v1"),
                                      ("SoleDeburrCellTypical-v1", "SoleDeburrCellTypical-v2")])
def test_with_oracle_perception_and_the_state_observation_the_look_changes_no_score(old, new):
    a, b = gym.make(old, max_steps=120), gym.make(new, max_steps=120)
    try:
        oa, _ = a.reset(seed=720_003)
        ob, _ = b.reset(seed=720_003)
        assert np.array_equal(oa, ob)
        assert np.array_equal(a.unwrapped.path.T_base_tcp, b.unwrapped.path.T_base_tcp)
        zero = np.zeros(a.action_space.shape, np.float32)
        for _ in range(120):
            oa, ra, ta, ua, ia = a.step(zero)
            ob, rb, tb, ub, ib = b.step(zero)
            assert np.array_equal(oa, ob) and ra == rb and (ta, ua) == (tb, ub)
            if ta or ua:
                break
        assert ia["removed_burr_mm2"] == ib["removed_burr_mm2"] and ia["gouge_mm2"] == ib["gouge_mm2"]
    finally:
        a.close()
        b.close()


# One SoleDeburr-v0 episode (oracle perception, both passes, zero residual) as measured when v1 came in
# (2026-12-19): a change to v0's results fails here. Floats to 1e-9 relative (the float rounding of another
# CPU's vector units, not a change of behaviour); counts exactly.
V0_EPISODE_710000 = {"path_samples": 2570, "steps": 2957, "return": 11.093561113793411,
                     "removed_burr_mm2": 891.7104957985496, "gouge_mm2": 0.1032382137273089}


def test_a_v0_episode_scores_what_it_scored_when_v1_came_in():
    env = gym.make("SoleDeburr-v0")
    try:
        env.reset(seed=710_000)
        got = {"path_samples": len(env.unwrapped.path), "steps": 0, "return": 0.0}
        zero = np.zeros(env.action_space.shape, np.float32)
        while True:
            _, r, terminated, truncated, info = env.step(zero)
            got["steps"] += 1
            got["return"] += r
            if terminated or truncated:
                break
        got.update(removed_burr_mm2=info["removed_burr_mm2"], gouge_mm2=info["gouge_mm2"])
    finally:
        env.close()
    assert got == pytest.approx(V0_EPISODE_710000, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("looks_again, renders", [(True, 2), (False, 1)])
def test_a_replan_looks_again_in_v0_and_reuses_its_view_in_v1(looks_again, renders):
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv(perception="pipeline", reclamp=False, look="workshop", replan_looks_again=looks_again)
    calls = []
    render = env.scene.render
    env.scene.render = lambda *a, **k: calls.append(1) or render(*a, **k)
    try:
        env.reset(seed=1)  # its first path grazes a clamp: planned again with wider keep-out zones
        assert env.path_replans == 1 and env.path_check.ok and len(calls) == renders
    finally:
        env.close()


def test_replan_looks_again_must_be_a_bool():
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    from deburr_env.exceptions import ConfigError

    with pytest.raises(ConfigError, match="replan_looks_again"):
        SoleDeburrEnv(replan_looks_again="no")


@pytest.mark.parametrize("side_wall", ["seen", "either"])
def test_the_template_fit_reads_the_side_wall_as_the_env_says(side_wall):
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv(perception="pipeline", reclamp=False, side_wall=side_wall)
    pipeline = env.planner.pipeline
    fits = []
    run = pipeline.run
    pipeline.run = lambda *a, **k: fits.append(k["side_wall"]) or run(*a, **k)
    try:
        env.reset(seed=3)
        assert fits and set(fits) == {side_wall}
        assert env.planner._last_view[1].match.method == "sdf"
    finally:
        env.close()
    assert SoleDeburrEnv().side_wall == "seen" and NEXT_VERSION_KWARGS["side_wall"] == "either"


def test_side_wall_must_be_seen_or_either():
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    from deburr_env.exceptions import ConfigError

    with pytest.raises(ConfigError, match="side_wall"):
        SoleDeburrEnv(side_wall="top")


def test_the_kept_ids_make_without_gymnasiums_out_of_date_warning():
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        import deburr_env  # noqa: F401  (its filter, as on import)

        deburr_env._register()
        gym.make("SoleDeburr-v0").close()
    assert not [w for w in caught if "out of date" in str(w.message)]


def test_the_refiner_box_reaches_the_pipeline_and_a_wrong_one_is_named():
    from deburr_env.exceptions import ConfigError

    env = gym.make("SoleDeburr-v2", perception="pipeline", reclamp=False)
    env.reset(seed=3)
    assert env.unwrapped.planner.pipeline.segmenter.refiner_box == "fixed"
    env.close()
    with pytest.raises(ConfigError, match="refiner_box must be one of"):
        gym.make("SoleDeburr-v0", perception="pipeline", refiner_box="loose")


def test_v2_fits_the_clamp_rings_and_the_old_ids_do_not():
    assert gym.make("SoleDeburr-v2").unwrapped.fit_rings and not gym.make("SoleDeburr-v1").unwrapped.fit_rings


def test_the_env_s_perception_arguments_reach_a_pipeline_planner_through_the_context(monkeypatch):
    import deburr_env.planning.planners as planners

    seen = {}
    real = planners.targets_from_image

    def spy(*args, **kwargs):
        seen["ring_layout"] = kwargs.get("ring_layout")
        return real(*args, **kwargs)

    monkeypatch.setattr(planners, "targets_from_image", spy)
    for env_id, fitted in (("SoleDeburr-v2", True), ("SoleDeburr-v1", False)):
        env = gym.make(env_id, perception="pipeline", reclamp=False, planner=planners.PipelinePlanner())
        env.reset(seed=5)
        assert (seen["ring_layout"] is not None) is fitted
        box = env.unwrapped.planner.pipeline.segmenter.refiner_box
        assert box == ("fixed" if fitted else "tight")
        env.close()
