"""The material-removal model against answers known in closed form."""

from __future__ import annotations

import math

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.burrs import arclength_mm, burr_from_profile
from deburr_env.geometry.workpiece import Workpiece, make_workpiece
from deburr_env.sim.cutting import CuttingConfig, CuttingModel

import numpy as np
import pytest

W_KERF, BAND = 0.3, 0.5
PARTING, SLAB = 6.0, 1.5
BURR_W, X0, X1 = 5.0, -30.0, 30.0  # rectangular burr on the bottom edge, 60 mm long


def rectangle(half_x=100.0, half_y=40.0, step=0.5):
    """Counter-clockwise rectangle starting at the bottom-left corner, vertices every ``step`` mm."""
    bottom = np.c_[np.arange(-half_x, half_x, step), np.full(int(2 * half_x / step), -half_y)]
    right = np.c_[np.full(int(2 * half_y / step), half_x), np.arange(-half_y, half_y, step)]
    top = np.c_[np.arange(half_x, -half_x, -step), np.full(int(2 * half_x / step), half_y)]
    left = np.c_[np.full(int(2 * half_y / step), -half_x), np.arange(half_y, -half_y, -step)]
    return np.vstack([bottom, right, top, left])


def workpiece_with(outline, s0, s1, width):
    s = np.linspace(s0, s1, 400)
    burr = burr_from_profile(outline, s, np.full_like(s, width), SLAB)
    assert burr is not None
    return Workpiece(outline, (burr,), 12.0, PARTING, "test", "unknown", float("nan"), 0)


@pytest.fixture(scope="module")
def straight():
    outline = rectangle()
    return workpiece_with(outline, X0 + 100.0, X1 + 100.0, BURR_W)


def drive(model, tips_xy, tilt_deg=30.0, length=10.0, heading=None):
    """Move the blade tip through ``tips_xy`` [mm] just below the slab, edge rising along the motion."""
    tips_xy = np.asarray(tips_xy, float)
    z_tip = PARTING - SLAB / 2 - 0.2
    delta = None
    for k, tip in enumerate(tips_xy):
        if heading is not None:
            d = np.asarray(heading(k), float)
        else:
            nxt = tips_xy[min(k + 1, len(tips_xy) - 1)] - tips_xy[max(k - 1, 0)]
            d = nxt / np.linalg.norm(nxt)
        a = math.radians(tilt_deg)
        heel = np.r_[tip + length * math.cos(a) * d, z_tip + length * math.sin(a)]
        delta = model.step(np.r_[tip, z_tip] * 1e-3, heel * 1e-3)
    return delta


def line(x0, x1, y, step=0.2):
    xs = np.arange(x0, x1 + 1e-9, step)
    return np.c_[xs, np.full_like(xs, y)]


def test_cutting_exactly_along_the_root_removes_everything_without_gouge(straight):
    model = CuttingModel(straight, CuttingConfig(kerf_width_mm=W_KERF, band_mm=BAND))
    drive(model, line(X0 - 10, X1 + 5, -40.0))
    sc = model.scores()
    assert sc.removed_fraction == pytest.approx(1.0, abs=1e-9)
    assert sc.gouge_mm2 == pytest.approx(0.0, abs=1e-9)
    assert sc.scored_burr_mm2 == pytest.approx((BURR_W - BAND) * (X1 - X0), rel=1e-3)


def test_cut_1_mm_outward_leaves_the_strip_between_band_and_kerf(straight):
    model = CuttingModel(straight)
    drive(model, line(X0 - 10, X1 + 5, -41.0))
    expected = (1.0 - W_KERF / 2 - BAND) * (X1 - X0)
    sc = model.scores()
    assert sc.remaining_mm2 == pytest.approx(expected, rel=0.02)
    assert sc.gouge_mm2 == pytest.approx(0.0, abs=1e-9)


def test_cut_1_mm_inward_takes_the_nominal_strip_with_the_burr_as_gouge(straight):
    model = CuttingModel(straight)
    # One stroke 1 mm inside along the burr, then two cross-cuts outward 2 mm
    # beyond its ends. The in-slab edge runs from e0 to e1 ahead of the tip, so
    # the tips are placed for the kerfs to meet end to end.
    a = math.radians(30.0)
    e0, e1 = 0.2 / math.tan(a), (0.2 + SLAB) / math.tan(a)
    xs = np.linspace(X0 - 2.0 - e0, X1 + 2.0 - e1, 400)
    drive(model, np.c_[xs, np.full_like(xs, -39.0)])
    for x in (X0 - 2.0, X1 + 2.0):
        model.lift()
        ys = np.linspace(-39.0 + e0, -40.0 - BURR_W - 2.0, 60)
        drive(model, np.c_[np.full_like(ys, x), ys])
    sc = model.scores()
    assert sc.removed_fraction == pytest.approx(1.0, abs=1e-9)
    length = (X1 + 2.0 + W_KERF / 2) - (X0 - 2.0 - W_KERF / 2)
    expected = (1.0 + W_KERF / 2 - BAND) * length
    assert sc.gouge_mm2 == pytest.approx(expected, rel=0.02)


def test_a_blade_moving_backwards_or_sideways_removes_nothing(straight):
    model = CuttingModel(straight)
    backwards = drive(model, line(X0 - 10, X1 + 5, -40.0)[::-1], heading=lambda k: (1.0, 0.0))
    assert model.scores().removed_mm2 == 0.0 and model.scores().gouge_mm2 == 0.0
    assert not backwards.cutting
    model.reset()
    drive(model, np.c_[np.zeros(40), np.linspace(-50, -30, 40)], heading=lambda k: (1.0, 0.0))
    assert model.scores().removed_mm2 == 0.0 and model.scores().gouge_mm2 == 0.0


def test_a_half_finished_cut_separates_nothing_until_it_is_complete(straight):
    model = CuttingModel(straight)
    drive(model, line(X0 - 10, 0.0, -40.0))
    assert model.scores().removed_mm2 == pytest.approx(0.0, abs=1e-6)
    assert not model.chunk_removed().any()
    model_full = CuttingModel(straight)
    tips = line(X0 - 10, X1 + 5, -40.0)
    removed_at = []
    for k in range(1, len(tips) + 1):
        drive(model_full, tips[max(k - 2, 0):k]) if k > 1 else None
        removed_at.append(model_full.scores().removed_mm2)
    jumps = np.nonzero(np.diff(removed_at) > 1.0)[0]
    assert len(jumps) == 1  # all of it falls off in one step, when the cut reaches the end
    assert model_full.chunk_removed().all()


def concave_workpiece(radius=40.0):
    """Rectangle whose bottom edge has a circular notch (concave arc) of ``radius``, burr along the notch."""
    half_x, half_y = 100.0, 40.0
    depth = 10.0
    half_chord = math.sqrt(radius**2 - (radius - depth) ** 2)
    centre_y = -half_y - (radius - depth)
    t = np.linspace(math.pi / 2 + math.asin(half_chord / radius), math.pi / 2 - math.asin(half_chord / radius), 400)
    notch = np.c_[radius * np.cos(t), centre_y + radius * np.sin(t)][::-1][::-1]
    notch = notch[np.argsort(notch[:, 0])]
    left = np.c_[np.arange(-half_x, -half_chord, 0.5), np.full(len(np.arange(-half_x, -half_chord, 0.5)), -half_y)]
    right_x = np.arange(half_chord + 0.5, half_x, 0.5)
    bottom = np.vstack([left, notch[1:-1], np.c_[right_x, np.full(len(right_x), -half_y)]])
    r = rectangle(half_x, half_y)
    rest = r[r[:, 1] > -half_y + 1e-9]
    rest = np.vstack([np.c_[np.full(1, half_x), [-half_y]], rest])
    outline = np.vstack([bottom, rest])
    s_cum = arclength_mm(outline)
    i0 = len(left) + 40
    i1 = len(left) + len(notch) - 40
    return workpiece_with(outline, s_cum[i0], s_cum[i1], 4.0), (s_cum[i0], s_cum[i1])


@pytest.mark.parametrize("steep", [60.0])
def test_on_a_concave_arc_a_tilted_long_chord_blade_gouges_more_than_a_steep_one(steep):
    wp, (s0, s1) = concave_workpiece()
    from deburr_env.geometry.burrs import points_on_outline

    s = np.arange(s0 - 5, s1 + 5, 0.2)
    tips, normals = points_on_outline(wp.nominal_mm, s)
    tangent = np.c_[-normals[:, 1], normals[:, 0]]
    gouges = {}
    for tilt in (8.0, steep):
        model = CuttingModel(wp)
        drive(model, tips, tilt_deg=tilt, heading=lambda k: tangent[k])
        gouges[tilt] = model.scores().gouge_mm2
    assert gouges[8.0] > gouges[steep] + 1.0, gouges


def test_scores_do_not_depend_on_the_raster_resolution():
    wp = make_workpiece(3)
    from deburr_env.geometry.burrs import points_on_outline

    results = []
    for res in (0.25, 0.125):
        model = CuttingModel(wp, CuttingConfig(res_mm=res))
        for b in wp.burrs[:3]:
            s = np.arange(b.s0_mm - 4, b.s1_mm + 4, 0.25)
            p, n = points_on_outline(wp.nominal_mm, s)
            tips = p - 0.3 * n  # a little inside: some gouge, all removed
            tangent = np.c_[-n[:, 1], n[:, 0]]
            model.lift()
            drive(model, tips, tilt_deg=20.0, heading=lambda k: tangent[k])
        sc = model.scores()
        results.append((sc.scored_burr_mm2, sc.removed_mm2, sc.gouge_mm2))
    (a0, r0, g0), (a1, r1, g1) = results
    assert a1 == pytest.approx(a0, rel=0.01)
    assert r1 == pytest.approx(r0, rel=0.01)
    assert g1 == pytest.approx(g0, rel=0.01)


def test_an_uncut_sole_scores_nothing_and_reset_restores_it(straight):
    model = CuttingModel(straight)
    sc = model.scores()
    assert sc.removed_mm2 == 0.0 and sc.gouge_mm2 == 0.0 and sc.remaining_mm2 == sc.scored_burr_mm2
    drive(model, line(X0 - 10, X1 + 5, -40.0))
    model.reset()
    assert model.scores().removed_mm2 == 0.0


def test_per_step_increments_add_up_to_the_totals(straight):
    model = CuttingModel(straight)
    total_r = total_g = 0.0
    tips = line(X0 - 10, X1 + 5, -39.5)
    for k in range(len(tips)):
        d = drive(model, tips[max(k - 1, 0):k + 1]) if k else None
        if d is not None:
            total_r += d.removed_mm2
            total_g += d.gouge_mm2
    sc = model.scores()
    assert total_r == pytest.approx(sc.removed_mm2, abs=1e-9)
    assert total_g == pytest.approx(sc.gouge_mm2, abs=1e-9)


def test_invalid_inputs_are_rejected(straight):
    with pytest.raises(ConfigError, match="kerf_width_mm"):
        CuttingConfig(kerf_width_mm=-1.0)
    with pytest.raises(ConfigError, match="res_mm"):
        CuttingConfig(res_mm=float("nan"))
    model = CuttingModel(straight)
    with pytest.raises(ValueError, match="finite"):
        model.step(np.array([np.nan, 0, 0]), np.zeros(3))


def test_expert_strokes_remove_burrs_and_the_render_loses_them(scene):
    from deburr_env.sim.episode import cell_truth, draw_cell
    from deburr_env.sim.expert import expert_edges

    wp = make_workpiece(0)
    draw = draw_cell(wp, np.random.default_rng(0), T_world_cam=scene.T_world_cam_home)
    scene.set_workpiece(wp, draw.placement, clamp_centres=draw.clamp_centres_mm)
    truth = cell_truth(draw, scene.T_world_cam_home)
    before = scene.render().mean(axis=2) < 128
    model = CuttingModel(wp)
    for tip, heel in expert_edges(wp, 0):
        model.step(tip, heel)
    sc = model.scores()
    assert sc.per_burr_removed_mm2[0] >= 0.95 * sc.per_burr_mm2[0]
    assert np.all(sc.per_burr_removed_mm2[1:] == 0.0)
    removed = model.chunk_removed()
    assert removed[0].all() and not removed[1:].any()
    scene.hide_burr_chunks(removed)
    after = scene.render().mean(axis=2) < 128
    burr0 = (truth.burr_ids == 1) & ~truth.clamps
    assert before[burr0].mean() > 0.9 and after[burr0].mean() < 0.1
    others = (truth.burr_ids > 1) & ~truth.clamps
    assert after[others].mean() > 0.9


def test_blade_edge_is_read_from_the_scene_in_the_sole_frame(scene):
    from deburr_env.sim.placement import Placement

    scene.set_workpiece(make_workpiece(1), Placement(-0.02, 0.5, 1.0))
    scene.reset_robot()
    tip, heel = scene.blade_edge_sole()
    T = scene.T_world_sole
    np.testing.assert_allclose(T[:3, :3] @ tip + T[:3, 3], scene.data.site("tcp").xpos, atol=1e-12)
    assert np.linalg.norm(heel - tip) == pytest.approx(0.010, abs=1e-9)


def test_a_transit_over_the_sole_between_strokes_does_not_lose_the_blade():
    # Regression: the nearest-column search kept a window around its last answer; a transit
    # straight across the sole left it on a wrong local minimum and later cuts missed.
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    from deburr_env.planning.toolpath import CUT

    env = SoleDeburrEnv()
    env.reset(seed=1)
    path, wp, T = env.path, env.workpiece, env.scene.T_world_sole
    env.close()

    def run(keep):
        model = CuttingModel(wp)
        for k in np.flatnonzero(keep):
            if k > 0 and path.segment[k] != CUT and path.segment[k - 1] == CUT:
                model.lift()
            tip = path.T_base_tcp[k, :3, 3]
            heel = tip - 0.010 * path.T_base_tcp[k, :3, 0]
            model.step((tip - T[:3, 3]) @ T[:3, :3], (heel - T[:3, 3]) @ T[:3, :3])
        return model.scores().removed_fraction

    cut_only = run(path.segment == CUT)
    assert cut_only > 0.95
    assert run(np.ones(len(path), bool)) == pytest.approx(cut_only, abs=0.01)


def test_a_tilt_that_slides_the_edge_in_the_slab_does_not_stop_the_cut(straight):
    # The tilt alternates between 30 and 40 degrees: the edge's intersection with the slab jumps
    # 0.7 mm back and forth along the edge while the blade advances 0.2 mm a step (a tool whose
    # orientation wavers, as under a residual policy's exploration).
    model = CuttingModel(straight)
    tips = line(X0 - 10, X1 + 5, -40.0)
    z_tip = PARTING - SLAB / 2 - 0.2
    for k, tip in enumerate(tips):
        a = math.radians(30.0 if k % 2 else 40.0)
        heel = np.r_[tip + 10.0 * math.cos(a) * np.array([1.0, 0.0]), z_tip + 10.0 * math.sin(a)]
        model.step(np.r_[tip, z_tip] * 1e-3, heel * 1e-3)
    assert model.scores().removed_fraction == pytest.approx(1.0, abs=1e-9)


def test_a_jump_to_another_stroke_starts_the_kerf_again(straight):
    model = CuttingModel(straight)
    drive(model, line(X1 + 20, X1 + 30, -40.0), heading=lambda k: (1.0, 0.0))  # a stroke past the burr
    drive(model, line(X0 - 10, X1 + 5, -40.0))  # no lift: the first step back is a 35 mm jump
    assert model.scores().removed_fraction == pytest.approx(1.0, abs=1e-9)
