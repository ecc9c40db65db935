"""Burr identification (thesis §4.4) against the true burrs."""

from __future__ import annotations

import math

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.burrs import arclength_mm
from deburr_env.geometry.workpiece import WorkpieceConfig, make_workpiece
from deburr_env.perception.burr_regions import BurrConfig, identify_burrs
from deburr_env.perception.match import MatchConfig, fit_nominal_template
from deburr_env.perception.template import Template
from deburr_env.sim.camera import backproject_to_plane, depth_ratio
from deburr_env.sim.placement import Placement
from deburr_env.sim.truth import image_truth

import numpy as np
import pytest
from scipy.spatial import cKDTree


def _detect(scene, wp, yaw=0.7, config=None):
    cx, cy = scene.config.layout.plate_centre
    T = Placement(cx, cy, yaw).T_world_sole(scene.plate_z)
    truth = image_truth(wp, T, scene.T_world_cam_home, scene.config.intrinsics)
    z_top = scene.plate_z + wp.thickness_mm * 1e-3
    ratio = depth_ratio(scene.T_world_cam_home, z_top, scene.plate_z)
    tpl = Template.from_outline(wp.nominal_mm)
    scale = tpl.scale_px_at(scene.config.intrinsics.fx, scene.T_world_cam_home[2, 3] - z_top)
    match = fit_nominal_template(truth.sole, tpl, MatchConfig(depth_ratio=ratio, scale_px=scale))
    det = identify_burrs(truth.sole, match.contour_px, config, bottom_px=match.bottom_px)
    return det, truth, T, z_top


def test_no_burrs_finds_nothing(scene):
    for seed in range(4):
        wp = make_workpiece(seed, WorkpieceConfig(n_burrs=(0, 0)))
        det, _, _, _ = _detect(scene, wp, yaw=seed * 1.7)
        assert det.burrs == () and not det.burr_mask.any()


@pytest.mark.parametrize("family", ["sneaker", "dress", "boot", "sandal"])
def test_wide_burrs_found_one_id_each(scene, family):
    wp = make_workpiece(21, WorkpieceConfig(families=(family,), burr_width_mm=(4.0, 12.0)))
    det, truth, T, z_top = _detect(scene, wp)
    ids = truth.burr_ids
    for k in range(len(wp.burrs)):
        true_k = ids == k + 1
        labels = np.unique(det.labels[true_k])
        covered = (det.labels[true_k] > 0).mean()
        assert covered > 0.8, (k, covered)
        assert len(labels[labels > 0]) == 1  # one id per burr
    # Every detection lies on a true burr.
    for b in det.burrs:
        assert (ids[det.labels == b.label] > 0).mean() > 0.8


def test_roots_lie_on_the_true_roots(scene):
    wp = make_workpiece(33, WorkpieceConfig(burr_width_mm=(4.0, 12.0)))
    det, truth, T, z_top = _detect(scene, wp, yaw=2.2)
    s_nom = arclength_mm(wp.nominal_mm)
    tree = cKDTree(wp.nominal_mm)
    perimeter = s_nom[-1]
    for b in det.burrs:
        assert len(b.root_idx) >= 3
        assert np.all(np.diff(b.root_idx) % 512 == 1)  # one contiguous stretch, in contour order
        world = backproject_to_plane(scene.config.intrinsics, scene.T_world_cam_home, b.root_px, z_top)
        sole = ((world - T[:3, 3]) @ T[:3, :3])[:, :2] * 1e3
        d, i = tree.query(sole)
        assert d.max() < 1.0  # on the nominal outline
        s = s_nom[i]
        owner = [k for k, tb in enumerate(wp.burrs)
                 if np.mean([(tb.s0_mm - 3 <= x <= tb.s1_mm + 3) or (tb.s0_mm - 3 <= x + perimeter <= tb.s1_mm + 3)
                             for x in s]) > 0.9]
        assert owner, "a root that is no true burr's root"


def test_thesis_recipe_erodes(scene):
    wp = make_workpiece(21, WorkpieceConfig(burr_width_mm=(6.0, 12.0)))
    ours, truth, _, _ = _detect(scene, wp)
    thesis, _, _, _ = _detect(scene, wp, config=BurrConfig.thesis())
    assert 0 < thesis.burr_mask.sum() < ours.burr_mask.sum()
    assert (truth.burrs[thesis.burr_mask]).mean() > 0.95


def test_occluder_region_claims_no_burr_alone(scene):
    wp = make_workpiece(5, WorkpieceConfig(n_burrs=(0, 0)))
    cx, cy = scene.config.layout.plate_centre
    T = Placement(cx, cy, 0.0).T_world_sole(scene.plate_z)
    truth = image_truth(wp, T, scene.T_world_cam_home, scene.config.intrinsics)
    match = fit_nominal_template(truth.sole, Template.from_outline(wp.nominal_mm))
    bulge = truth.sole.copy()
    p = match.contour_px[100]
    yy, xx = np.mgrid[:480, :640]
    disc = (xx + 0.5 - p[0]) ** 2 + (yy + 0.5 - p[1]) ** 2 < 36
    bulge |= disc
    assert len(identify_burrs(bulge, match.contour_px).burrs) == 1
    assert identify_burrs(bulge, match.contour_px, occluder=disc).burrs == ()


def test_bad_config():
    for bad in ({"combine": "and"}, {"clean": "blur"}, {"kernel_px": 0}, {"min_area_px": 0},
                {"probe_px": ()}, {"min_extent_px": 0.0}):
        with pytest.raises(ConfigError):
            BurrConfig(**bad)


def test_root_run_wraps_through_zero():
    from deburr_env.perception.burr_regions import _root_runs

    hit = np.zeros(20, bool)
    hit[[18, 19, 0, 1, 2]] = True
    hit[[8, 9]] = True
    np.testing.assert_array_equal(_root_runs(hit), [18, 19, 0, 1, 2])
    assert math.isclose(len(_root_runs(np.ones(7, bool))), 7)
