"""Template matching (thesis §4.1-4.3) on ground-truth masks: every rotation, side, family, a user outline."""

from __future__ import annotations

import math

from deburr_env.exceptions import ConfigError, OutlineError
from deburr_env.geometry.polygon import resample_closed
from deburr_env.geometry.workpiece import WorkpieceConfig, make_workpiece
from deburr_env.perception.match import MatchConfig, fit_nominal_template, initial_poses, overlap_poa
from deburr_env.perception.template import SimilarityPose, Template, fill_polygon_px
from deburr_env.sim.camera import backproject_to_plane, depth_ratio, project_points
from deburr_env.sim.placement import Placement, check_placement
from deburr_env.sim.truth import image_truth

import numpy as np
import pytest
from scipy.spatial import cKDTree

# Measured by deburr-figures matching on 200 soles: mean 0.09 mm, p95 0.23 mm (docs/results/matching.md). A single sole
# is allowed more, but a wrong toe/heel choice or a shrunken template is off by millimetres.
MAX_MEAN_ERR_MM = 0.35
MAX_ERR_MM = 1.0


def _case(scene, workpiece, yaw, dx=0.0, dy=0.0):
    cx, cy = scene.config.layout.plate_centre
    pl = Placement(cx + dx, cy + dy, yaw)
    check_placement(workpiece, pl, plate_z=scene.plate_z, intrinsics=scene.config.intrinsics,
                    T_world_cam=scene.T_world_cam_home)
    T = pl.T_world_sole(scene.plate_z)
    truth = image_truth(workpiece, T, scene.T_world_cam_home, scene.config.intrinsics)
    z_top = scene.plate_z + workpiece.thickness_mm * 1e-3
    return T, truth, z_top, depth_ratio(scene.T_world_cam_home, z_top, scene.plate_z)


def _errors_mm(scene, contour_px, workpiece, T, z_top):
    world = backproject_to_plane(scene.config.intrinsics, scene.T_world_cam_home, contour_px, z_top)
    sole = ((world - T[:3, 3]) @ T[:3, :3])[:, :2] * 1e3
    d, _ = cKDTree(resample_closed(workpiece.nominal_mm, 20_000)).query(sole)
    return d


def _fit(scene, workpiece, yaw, dx=0.0, dy=0.0, method="sdf", known_scale=True):
    T, truth, z_top, ratio = _case(scene, workpiece, yaw, dx, dy)
    tpl = Template.from_outline(workpiece.nominal_mm)
    scale = tpl.scale_px_at(scene.config.intrinsics.fx, scene.T_world_cam_home[2, 3] - z_top) if known_scale else None
    cfg = MatchConfig(method=method, depth_ratio=ratio, scale_px=scale)
    res = fit_nominal_template(truth.sole, tpl, cfg)
    return res, _errors_mm(scene, res.contour_px, workpiece, T, z_top), truth


@pytest.mark.parametrize("yaw_deg", range(0, 360, 30))
def test_every_rotation(scene, yaw_deg):
    wp = make_workpiece(11)
    res, err, _ = _fit(scene, wp, math.radians(yaw_deg + 7), dx=0.02, dy=-0.01)
    assert err.mean() < MAX_MEAN_ERR_MM and err.max() < MAX_ERR_MM, (err.mean(), err.max())
    assert res.poa >= 0.995 > res.poa_init


@pytest.mark.parametrize("family", ["sneaker", "dress", "boot", "sandal"])
@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("known_scale", [True, False])
def test_every_family_and_side(scene, family, side, known_scale):
    wp = make_workpiece(5, WorkpieceConfig(families=(family,), sides=(side,)))
    res, err, _ = _fit(scene, wp, 2.0, known_scale=known_scale)
    assert err.mean() < MAX_MEAN_ERR_MM and err.max() < MAX_ERR_MM, (err.mean(), err.max())


def test_user_outline(scene):
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    # An egg: wide toe, narrow heel, so the two senses of the box axis differ.
    outline = np.c_[45 * np.cos(t) * (1 + 0.25 * np.sin(t)), 130 * np.sin(t)]
    wp = make_workpiece(3, outline=outline)
    res, err, _ = _fit(scene, wp, 4.0)
    assert err.mean() < MAX_MEAN_ERR_MM and err.max() < MAX_ERR_MM


def test_thesis_direct_search_reaches_target(scene):
    wp = make_workpiece(1)
    res, err, _ = _fit(scene, wp, 1.0, method="thesis")
    assert res.poa >= 0.995 > res.poa_init
    assert err.mean() < 1.0  # the thesis search stops at the target POA, not at the best contour


def test_any_scale_in_the_image():
    # Pure image space: the template drawn at several scales, rotations and positions, plus two burrs.
    tpl = Template.from_outline(make_workpiece(7).nominal_mm)
    rng = np.random.default_rng(0)
    for scale in (140.0, 300.0, 560.0):
        pose = SimilarityPose(scale, rng.uniform(-np.pi, np.pi), 320 + rng.uniform(-20, 20), 240)
        if scale > 450:
            pose = SimilarityPose(scale, 0.05, 320, 240)  # only fits in the image lying along u
        pts = pose.apply(tpl.pts)
        mask = np.zeros((480, 640), np.uint8)
        fill_polygon_px(mask, pts)
        for i in (40, 300):  # discs on the contour as burrs
            c = pts[i] + 0.02 * scale * tpl.normals[i] @ np.array(
                [[np.cos(pose.theta), np.sin(pose.theta)], [-np.sin(pose.theta), np.cos(pose.theta)]])
            yy, xx = np.mgrid[:480, :640]
            mask[(xx + 0.5 - c[0]) ** 2 + (yy + 0.5 - c[1]) ** 2 < (0.03 * scale) ** 2] = 1
        res = fit_nominal_template(mask > 0, tpl)
        err = np.linalg.norm(res.contour_px - pts, axis=1)
        # Small templates come out about 0.2 % large (the distance field of a pixel mask
        # is biased along slanted edges), which costs them some POA.
        assert err.mean() < 0.3 and res.poa > 0.99, (scale, err.mean(), res.poa)


def test_initial_poses_are_the_two_senses_of_the_box():
    tpl = Template.from_outline(make_workpiece(2).nominal_mm)
    mask = np.zeros((480, 640), np.uint8)
    fill_polygon_px(mask, SimilarityPose(300.0, 0.3, 330, 230).apply(tpl.pts))
    a, b = initial_poses(mask)
    assert abs(a.scale - 300.0) < 2.0 and np.hypot(a.tx - 330, a.ty - 230) < 2.0
    assert math.isclose(abs(b.theta - a.theta), math.pi)
    def wrap(a):
        return abs((a + np.pi) % (2 * np.pi) - np.pi)

    assert min(wrap(a.theta - 0.3), wrap(b.theta - 0.3)) < 0.02


def test_template_from_mask_matches_the_cad_template(scene):
    wp = make_workpiece(4)
    _, truth, _, _ = _case(scene, wp, 0.0)
    from_image = Template.from_mask(truth.nominal).pts
    from_cad = Template.from_outline(wp.nominal_mm).pts
    tree = cKDTree(resample_closed(from_cad, 4000))
    d = min(tree.query(from_image)[0].max(), tree.query(-from_image)[0].max())
    assert d < 0.01  # of the long side: about 3 px


def test_template_from_rendered_image(scene):
    wp = make_workpiece(9, WorkpieceConfig(n_burrs=(0, 0)))
    cx, cy = scene.config.layout.plate_centre
    scene.set_clamps_visible(False)
    scene.set_workpiece(wp, Placement(cx, cy, 0.5))
    tpl = Template.from_image(scene.render())
    T, truth, z_top, _ = _case(scene, wp, 0.5)
    res = fit_nominal_template(truth.sole, tpl)
    assert _errors_mm(scene, res.contour_px, wp, T, z_top).mean() < 0.5


def test_contour_is_clockwise_seen_from_above(scene):
    wp = make_workpiece(6)
    res, _, _ = _fit(scene, wp, 0.0)
    T, _, z_top, _ = _case(scene, wp, 0.0)
    world = backproject_to_plane(scene.config.intrinsics, scene.T_world_cam_home, res.contour_px, z_top)
    x, y = world[:, 0], world[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) < 0  # negative area: clockwise


def test_mm_to_px_agrees_with_the_camera(scene):
    wp = make_workpiece(8)
    res, _, _ = _fit(scene, wp, 1.3)
    T, _, z_top, _ = _case(scene, wp, 1.3)
    P = Template.from_outline(wp.nominal_mm).mm_to_px(res.pose)
    px = wp.nominal_mm @ P[:2, :2].T + P[:2, 2]
    pts = np.c_[wp.nominal_mm * 1e-3, np.full(len(wp.nominal_mm), wp.thickness_mm * 1e-3)]
    truth_px = project_points(scene.config.intrinsics, scene.T_world_cam_home, pts @ T[:3, :3].T + T[:3, 3])
    # On the curve within the fit's error (0.44 mm = 0.57 px here); along it the fit may slide more.
    assert cKDTree(resample_closed(truth_px, 20_000)).query(px)[0].max() < 0.8
    assert np.linalg.norm(px - truth_px, axis=1).max() < 1.2


def test_deterministic(scene):
    wp = make_workpiece(10)
    a, _, _ = _fit(scene, wp, 2.5)
    b, _, _ = _fit(scene, wp, 2.5)
    np.testing.assert_array_equal(a.contour_px, b.contour_px)
    assert a.poa == b.poa


def test_bad_input():
    tpl = Template.from_outline(make_workpiece(0).nominal_mm)
    with pytest.raises(OutlineError, match="bool"):
        fit_nominal_template(np.ones((480, 640), np.uint8), tpl)
    with pytest.raises(OutlineError, match="no sole"):
        fit_nominal_template(np.zeros((480, 640), bool), tpl)
    with pytest.raises(OutlineError, match="2-D"):
        fit_nominal_template(np.zeros((480, 640, 3), bool), tpl)
    with pytest.raises(OutlineError, match="millimetre"):
        Template.from_mask(np.pad(np.ones((100, 200), bool), 50)).mm_to_px(SimilarityPose(1, 0, 0, 0))
    with pytest.raises(OutlineError, match="simple"):
        Template.from_outline(np.array([[0, 0], [100, 250], [100, 0], [0, 250]] * 3, float))
    for bad in ({"method": "icp"}, {"target_poa": 1.5}, {"depth_ratio": 0.0}, {"max_evals": 0},
                {"cutoffs_px": ()}, {"iterations": 0}, {"side_wall": "top"}):
        with pytest.raises(ConfigError):
            MatchConfig(**bad)


def test_overlap_poa_of_a_contour_inside_and_outside():
    tpl = Template.from_outline(make_workpiece(0).nominal_mm)
    pts = SimilarityPose(300.0, 0.0, 320, 240).apply(tpl.pts)
    mask = np.zeros((480, 640), np.uint8)
    fill_polygon_px(mask, pts)
    assert overlap_poa(mask > 0, pts) > 0.995
    assert overlap_poa(mask > 0, pts + (0.0, 60.0)) < 0.8


def _wall_missed(scene, workpiece, T, truth):
    """``truth.sole`` without the side wall: the strip where only the bottom face shows."""
    intr, cam = scene.config.intrinsics, scene.T_world_cam_home
    faces = []
    for z_mm in (workpiece.thickness_mm, 0.0):
        pts = np.c_[workpiece.nominal_mm, np.full(len(workpiece.nominal_mm), z_mm)] * 1e-3
        face = np.zeros(truth.sole.shape, np.uint8)
        fill_polygon_px(face, project_points(intr, cam, pts @ T[:3, :3].T + T[:3, 3]))
        faces.append(face > 0)
    return truth.sole & ~(faces[1] & ~faces[0] & ~truth.burrs)


@pytest.mark.parametrize("seed", [3, 8])
def test_a_missed_side_wall_does_not_push_the_outline_in(scene, seed):
    wp = make_workpiece(seed)
    T, truth, z_top, ratio = _case(scene, wp, 0.6, dx=-0.08)  # far off the camera's axis: the wall shows
    tpl = Template.from_outline(wp.nominal_mm)
    scale = tpl.scale_px_at(scene.config.intrinsics.fx, scene.T_world_cam_home[2, 3] - z_top)
    missed = _wall_missed(scene, wp, T, truth)
    assert (truth.sole & ~missed).sum() > 200  # a wall the segmenter would have missed
    err = {}
    for wall in ("seen", "either"):
        for name, mask in (("full", truth.sole), ("missed", missed)):
            cfg = MatchConfig(depth_ratio=ratio, scale_px=scale, side_wall=wall)
            e = _errors_mm(scene, fit_nominal_template(mask, tpl, cfg).contour_px, wp, T, z_top)
            err[wall, name] = float(np.percentile(e, 95))
    assert err["either", "full"] < 0.15 and err["either", "missed"] < 0.2, err
    assert err["seen", "missed"] > 2 * err["either", "missed"], err  # what "either" is for
