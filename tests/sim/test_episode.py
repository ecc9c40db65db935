"""One cell draw for every consumer: deterministic, the same distribution for the env and the dataset."""

from __future__ import annotations

from dataclasses import replace

import deburr_env  # noqa: F401
from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.episode import EXPOSURE_RANGE, cell_truth, draw_cell, show_cell
from deburr_env.sim.lighting import Lighting

import numpy as np
import pytest


def test_a_seed_draws_one_cell_bit_for_bit(scene):
    wp = make_workpiece(4)
    a = draw_cell(wp, np.random.default_rng(4), T_world_cam=scene.T_world_cam_home)
    b = draw_cell(wp, np.random.default_rng(4), T_world_cam=scene.T_world_cam_home)
    assert a.placement == b.placement and a.lighting == b.lighting and a.background == b.background
    np.testing.assert_array_equal(a.clamp_centres_mm, b.clamp_centres_mm)
    assert EXPOSURE_RANGE[0] <= a.lighting.exposure <= EXPOSURE_RANGE[1]


def test_a_fixed_fixture_and_a_fixed_light_draw_nothing_from_the_stream(scene):
    wp = make_workpiece(5)
    cam = scene.T_world_cam_home
    r0, r1 = np.random.default_rng(9), np.random.default_rng(9)
    on = draw_cell(wp, r0, T_world_cam=cam, clamp_probability=1.0)
    off = draw_cell(wp, r1, T_world_cam=cam, clamp_probability=0.0)
    assert on.clamps and not off.clamps and on.placement == off.placement
    assert r0.random() == r1.random()  # both streams are where they were
    fixed = draw_cell(wp, np.random.default_rng(9), T_world_cam=cam, lighting=Lighting("darker"))
    assert fixed.placement == on.placement and fixed.lighting == Lighting("darker")


def test_the_clamp_probability_is_honoured_and_validated(scene):
    cam = scene.T_world_cam_home
    wp = make_workpiece(6)
    mounted = [draw_cell(wp, np.random.default_rng(s), T_world_cam=cam, clamp_probability=0.75).clamps
               for s in range(60)]
    assert 0.55 < np.mean(mounted) < 0.95
    for bad in (-0.1, 1.5, float("nan"), "yes"):
        with pytest.raises(ConfigError, match="clamp_probability"):
            draw_cell(wp, np.random.default_rng(0), T_world_cam=cam, clamp_probability=bad)


def test_show_cell_puts_the_draw_in_the_scene_and_the_truth_matches_the_render(scene):
    draw = draw_cell(make_workpiece(7), np.random.default_rng(7), T_world_cam=scene.T_world_cam_home,
                     lighting=Lighting())
    show_cell(scene, replace(draw, background="aluminium"))
    assert scene.workpiece is draw.workpiece and scene.placement == draw.placement
    np.testing.assert_array_equal(scene.clamp_centres_mm, draw.clamp_centres_mm)
    np.testing.assert_allclose(scene.T_world_sole, draw.T_world_sole, atol=1e-12)
    truth = cell_truth(draw, scene.T_world_cam_home)
    dark = scene.render().mean(axis=2) < 128
    keep = ~truth.clamps
    iou = ((dark & truth.visible_sole) & keep).sum() / ((dark | truth.visible_sole) & keep).sum()
    assert iou > 0.99


def test_the_env_and_the_dataset_draw_the_same_cell_from_the_same_stream(scene):
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv()
    env.reset(seed=11)
    rng = np.random.default_rng([env.episode_seed, 0x5E7])
    draw = draw_cell(env.workpiece, rng, T_world_cam=scene.T_world_cam_home)
    assert draw.placement == env.placement and env.scene.lighting == draw.lighting
    env.close()
