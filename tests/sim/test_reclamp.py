from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.geometry.burrs import points_on_outline
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.planning.clockwise import PlannerConfig
from deburr_env.sim.cutting import CuttingModel
from deburr_env.sim.placement import Placement
from deburr_env.sim.reclamp import ReclampConfig, remaining_burrs, shifted_placement

import numpy as np
import pytest

SEED = 710002  # a sole with about 150 mm² of burr under its first clamps


def _run(env, seed=SEED):
    obs, _ = env.reset(seed=seed)
    rows = {"progress": [obs[25]], "segments": [], "new_pass_at": None}
    steps = 0
    while True:
        obs, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        steps += 1
        rows["progress"].append(obs[25])
        if info.get("new_pass"):
            rows["new_pass_at"] = steps
        if term or trunc:
            return info, steps, rows


@pytest.fixture(scope="module")
def episodes():
    two, one = SoleDeburrEnv(), SoleDeburrEnv(reclamp=False)
    out = {"two": (two, *_run(two)), "one": (one, *_run(one))}
    yield out
    two.close()
    one.close()


def test_nothing_cut_leaves_every_scored_burr_column_in_a_remaining_burr():
    wp = make_workpiece(3)
    cutting = CuttingModel(wp)
    left = remaining_burrs(wp, cutting)
    assert len(left) == len(wp.burrs)  # one stretch each: nothing was cut
    covered = np.zeros(cutting.n_columns, bool)
    for b in left:
        covered |= np.mod(cutting.s_mm - b.s0_mm, wp.perimeter_mm) <= b.s1_mm - b.s0_mm
    scored = cutting.burr_left_mm2() > 0.05
    assert np.all(covered[scored])
    # The burr's tapered ends, narrower than the scoring band, are not "left": the stretches end inside them.
    for a, b in zip(left, wp.burrs):
        assert b.s0_mm <= a.s0_mm < a.s1_mm <= b.s1_mm and a.area_mm2 > 0.95 * b.area_mm2


def test_the_shift_is_drawn_as_documented():
    rng = np.random.default_rng(0)
    p = [shifted_placement(Placement(0.1, 0.2, 0.3), rng, ReclampConfig()) for _ in range(2000)]
    dx = np.array([q.x - 0.1 for q in p]) * 1e3
    dyaw = np.degrees([q.yaw - 0.3 for q in p])
    assert dx.std() == pytest.approx(1.0, rel=0.1) and dyaw.std() == pytest.approx(0.5, rel=0.1)
    still = shifted_placement(Placement(0.1, 0.2, 0.3), rng, ReclampConfig(shift_mm=0.0, yaw_deg=0.0))
    assert (still.x, still.y, still.yaw) == (0.1, 0.2, 0.3)


def test_both_passes_are_scored_and_add_up(episodes):
    env, info, steps, rows = episodes["two"]
    assert info["passes"] == 2 and info["failure"] == ""
    documented = ("passes", "removed_pass1_mm2", "removed_pass2_mm2", "gouge_pass1_mm2", "gouge_pass2_mm2",
                  "steps_pass1", "steps_pass2", "burr_left_under_clamps_mm2", "burr_under_new_clamps_mm2",
                  "reclamp_shift_mm", "reclamp_seconds", "poa_pass2")
    for key in documented:
        assert key in info and f"``{key}``" in SoleDeburrEnv.__doc__, key
    assert info["removed_pass1_mm2"] + info["removed_pass2_mm2"] == pytest.approx(info["removed_burr_mm2"])
    assert info["gouge_pass1_mm2"] + info["gouge_pass2_mm2"] == pytest.approx(info["gouge_mm2"])
    assert info["steps_pass1"] + info["steps_pass2"] == steps and rows["new_pass_at"] == info["steps_pass1"]
    assert info["removed_pass2_mm2"] > 100.0  # the burr the first clamps covered
    assert info["removed_burr_fraction"] > 0.99
    p = np.array(rows["progress"])
    assert np.all(np.diff(p) >= -1e-7) and p[-1] == pytest.approx(1.0)
    assert p[info["steps_pass1"]] == pytest.approx(0.5)  # progress covers both passes


def test_one_pass_is_the_first_pass_bit_for_bit(episodes):
    _, two, _, _ = episodes["two"]
    _, one, steps, _ = episodes["one"]
    assert one["passes"] == 1 and one["removed_pass2_mm2"] == 0.0 and steps == one["steps_pass1"]
    assert one["steps_pass1"] == two["steps_pass1"]
    assert one["removed_pass1_mm2"] == two["removed_pass1_mm2"] and one["gouge_pass1_mm2"] == two["gouge_pass1_mm2"]
    assert one["burr_left_under_clamps_mm2"] == two["burr_left_under_clamps_mm2"] > 100.0
    assert one["removed_clamp_free_fraction"] == pytest.approx(two["removed_clamp_free_fraction"], abs=1e-3)


def test_the_new_clamps_cover_no_burr_left_and_the_sole_moved(episodes):
    env, info, _, _ = episodes["two"]
    assert info["burr_under_new_clamps_mm2"] == 0.0
    _, left, T1, centres = env._views[1]
    _, _, T0, centres0 = env._views[0]
    assert not np.allclose(centres, centres0)
    assert 0.0 < info["reclamp_shift_mm"] < 6.0 and np.linalg.norm(T1[:2, 3] - T0[:2, 3]) * 1e3 == pytest.approx(
        info["reclamp_shift_mm"])
    # No point of a burr left lies within a new keep-out circle.
    keep_out = env._pass_poses[1][1]
    for b in left.burrs:
        p, _ = points_on_outline(left.nominal_mm, np.linspace(b.s0_mm, b.s1_mm, 40))
        xy = (np.c_[p * 1e-3, np.zeros(len(p))] @ T1[:3, :3].T + T1[:3, 3])[:, :2]
        for x, y, r in keep_out:
            assert np.all(np.hypot(xy[:, 0] - x, xy[:, 1] - y) > r)


def test_a_burr_cut_in_the_first_pass_is_not_planned_again(episodes):
    env, _, _, _ = episodes["two"]
    _, left, T1, _ = env._views[1]
    path, first = env._pass_poses[1][2], env._pass_poses[0][2]
    assert len(path) < len(first) and len(left.burrs) < len(env.workpiece.burrs)
    sole = ((path.cut_points_m - T1[:3, 3]) @ T1[:3, :3])[:, :2] * 1e3
    dense_s = np.linspace(0.0, left.perimeter_mm, 4000, endpoint=False)
    dense, _ = points_on_outline(left.nominal_mm, dense_s)
    s = dense_s[np.argmin(np.linalg.norm(sole[:, None] - dense[None], axis=-1), axis=1)]
    lead = PlannerConfig().lead_mm + 0.5  # strokes run on past their root by the lead
    near_left = np.zeros(len(s), bool)
    for b in left.burrs:
        near_left |= np.mod(s - b.s0_mm + lead, left.perimeter_mm) <= b.s1_mm - b.s0_mm + 2 * lead
    assert near_left.all(), "the second pass cuts where no burr is left"
    gone = [b for b in env.workpiece.burrs if not any(abs(a.s0_mm - b.s0_mm) < b.length_mm for a in left.burrs)]
    assert gone  # burrs the first pass took whole, which the second does not touch
    for b in gone:
        inside = np.mod(s - b.s0_mm - lead, left.perimeter_mm) <= b.s1_mm - b.s0_mm - 2 * lead
        assert not inside.any()


def test_the_pipeline_sees_the_shifted_sole_where_it_is():
    env = SoleDeburrEnv(perception="pipeline")
    info, _, _ = _run(env)
    assert info["passes"] == 2 and info["failure"] == ""
    perceived, truth = env.perception_of_pass(1), env.truth_of_pass(1)
    inter = np.count_nonzero(perceived.nominal_mask & truth.nominal_mask)
    assert inter / np.count_nonzero(perceived.nominal_mask | truth.nominal_mask) > 0.98
    assert info["removed_burr_fraction"] > 0.97 and info["path_error_mm"] < 0.3
    env.close()


def test_bad_reclamp_settings_are_refused():
    with pytest.raises(ConfigError, match="reclamp"):
        SoleDeburrEnv(reclamp="yes")
    with pytest.raises(ConfigError, match="shift_mm"):
        ReclampConfig(shift_mm=-1.0)


def test_reclamp_centres_cover_the_least_burr_left_and_keep_their_spacing():
    from deburr_env.geometry.burrs import arclength_mm
    from deburr_env.planning.targets import clamp_keep_out
    from deburr_env.sim.cell import CellLayout
    from deburr_env.sim.reclamp import burr_under_clamps_mm2, reclamp_centres_mm
    from deburr_env.sim.scene import CLAMP_SPACING_MM, clamp_centres_mm

    layout = CellLayout()
    T = np.eye(4)
    for seed in range(6):
        wp = make_workpiece(seed)
        cutting = CuttingModel(wp)  # nothing cut: every burr is left

        def covered(centres):
            return burr_under_clamps_mm2(wp, cutting, T, clamp_keep_out(
                centres * 1e-3, layout.clamp_major_radius + layout.clamp_minor_radius))

        new = reclamp_centres_mm(wp, cutting, layout)
        assert covered(new) <= covered(clamp_centres_mm(wp, layout.clamp_outset * 1e3)) + 1e-9
        s = arclength_mm(wp.nominal_mm)[:-1]
        idx = [int(np.argmin(np.linalg.norm(wp.nominal_mm - c, axis=1))) for c in new]
        for i in range(4):
            for j in range(i + 1, 4):
                d = abs(s[idx[i]] - s[idx[j]])
                assert min(d, wp.perimeter_mm - d) >= CLAMP_SPACING_MM - 1.0


def test_a_second_look_the_planner_refuses_ends_the_episode_after_one_pass():
    from deburr_env.exceptions import InputError
    from deburr_env.planning.planners import OraclePlanner

    class RefusesTheSecondLook(OraclePlanner):
        def plan(self, context):
            if context.workpiece is not env.workpiece:  # the second look plans on the burr left
                raise InputError("no sole in view")
            return super().plan(context)

    env = SoleDeburrEnv(planner=RefusesTheSecondLook())
    info, steps, _ = _run(env)
    assert info["passes"] == 1 and info["reclamp_error"].startswith("InputError") and info["failure"] == ""
    assert steps == info["steps_pass1"]
    env.close()
