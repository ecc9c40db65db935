"""The cell scene: home image against the projected ground truth, in-place workpiece swaps, looks."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.episode import cell_truth, draw_cell
from deburr_env.sim.lighting import Lighting
from deburr_env.sim.scene import Scene, SceneConfig

import numpy as np
import pytest


def place(scene, seed):
    """The seed's sole and placement in the scene; its looks stay as the test set them."""
    draw = draw_cell(make_workpiece(seed), np.random.default_rng(seed), T_world_cam=scene.T_world_cam_home)
    scene.set_workpiece(draw.workpiece, draw.placement, clamp_centres=draw.clamp_centres_mm)
    return draw.workpiece, draw


def truth(scene, wp, draw):
    return cell_truth(draw, scene.T_world_cam_home, scene.config.intrinsics)


def test_renderer_is_created_lazily_and_kept_across_new_soles():
    s = Scene()
    assert s._renderer is None
    place(s, 0)
    assert s._renderer is None
    s.render()
    r = s._renderer
    place(s, 1)
    s.render()
    assert s._renderer is r
    s.close()
    s.close()


def test_two_scenes_in_one_process_keep_their_own_meshes():
    a = Scene()
    place(a, 0)
    ref = a.render().copy()
    place(a, 2)
    a.render()
    b = Scene()
    place(b, 1)
    b.render()  # b's context is current now, then gone
    b.close()
    place(a, 0)  # the uploads must reach a's context
    np.testing.assert_array_equal(a.render(), ref)
    a.close()


def test_dark_pixels_of_the_home_image_match_the_projected_truth_on_20_seeds(scene):
    scene.set_lighting(Lighting("standard"))
    ious = []
    for seed in range(20):
        wp, pl = place(scene, seed)
        gray = scene.render().mean(axis=2)
        t = truth(scene, wp, pl)
        keep = ~t.clamps
        dark = gray < 128
        ious.append(((dark & t.visible_sole) & keep).sum() / ((dark | t.visible_sole) & keep).sum())
    assert min(ious) >= 0.99, ious


def test_a_new_sole_changes_the_image_and_the_same_sole_renders_identically(scene):
    place(scene, 3)
    a = scene.render().copy()
    place(scene, 4)
    b = scene.render().copy()
    place(scene, 3)
    c = scene.render().copy()
    assert (a != b).any()
    np.testing.assert_array_equal(a, c)


def test_lighting_levels_order_the_brightness(scene):
    place(scene, 5)
    means = {}
    for level in ("darker", "standard", "brighter"):
        scene.set_lighting(Lighting(level))
        means[level] = scene.render().mean()
    scene.set_lighting(Lighting("standard", exposure=1.3))
    exposed = scene.render().mean()
    scene.set_lighting(Lighting("standard"))
    assert means["darker"] < means["standard"] < exposed < means["brighter"]


def test_backgrounds_and_clamps_switch_in_place(scene):
    place(scene, 6)
    base = scene.render().copy()
    scene.set_background("felt")
    felt = scene.render().copy()
    scene.set_background("aluminium")
    scene.set_clamps_visible(False)
    bare = scene.render().copy()
    scene.set_clamps_visible(True)
    assert (felt != base).mean() > 0.3
    wp, pl = place(scene, 6)
    clamps = truth(scene, wp, pl).clamps
    assert (bare[clamps] != base[clamps]).any(axis=1).mean() > 0.9


def test_invalid_looks_are_rejected_with_the_valid_names(scene):
    with pytest.raises(ConfigError, match="aluminium"):
        scene.set_background("marble")
    with pytest.raises(ConfigError, match="brighter"):
        Lighting("dim")
    with pytest.raises(ConfigError, match="exposure"):
        Lighting(exposure=float("nan"))
    with pytest.raises(ConfigError):
        SceneConfig(background="marble")


def test_unused_burr_slots_are_hidden(scene):
    from deburr_env.sim.scene import HIDDEN_GROUP

    wp, _ = place(scene, 2)
    groups = scene.model.geom_group[scene.burr_chunk_geoms]
    hidden = (groups == HIDDEN_GROUP).all(axis=1)
    assert hidden.sum() == 8 - len(wp.burrs) and not hidden[: len(wp.burrs)].any()
