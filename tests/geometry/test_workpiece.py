"""Procedural workpieces: families, sizes, burr distributions, sole frame, user outlines, errors."""

from __future__ import annotations

from deburr_env.exceptions import ConfigError, OutlineError
from deburr_env.geometry.burrs import arclength_mm, signed_curvature
from deburr_env.geometry.mesh import prism_mesh
from deburr_env.geometry.outline import FAMILIES, make_outline
from deburr_env.geometry.polygon import load_outline, polygon_area_mm2
from deburr_env.geometry.raster import SoleRaster, rasterize_polygons
from deburr_env.geometry.workpiece import OUTLINE_POINTS, WorkpieceConfig, make_workpiece

import numpy as np
import pytest
import shapely

SEEDS = range(40)


@pytest.fixture(scope="module")
def workpieces():
    return [make_workpiece(s) for s in SEEDS]


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("size", [36, 41, 46])
def test_every_family_side_and_size_gives_a_simple_ccw_outline_of_the_right_length(family, side, size):
    pts = make_outline(family, size, side, np.random.default_rng(size))
    ring = shapely.LinearRing(pts)
    assert ring.is_simple and polygon_area_mm2(pts) > 0
    length = np.ptp(pts[:, 1])
    assert 225 <= length <= 305
    assert abs(length - (230 + 7 * (size - 36))) < 8
    # the waist is concave on the medial side
    assert signed_curvature(pts).min() < 0


def test_left_and_right_are_mirror_images():
    r = make_outline("sneaker", 40, "right", np.random.default_rng(3))
    left = make_outline("sneaker", 40, "left", np.random.default_rng(3))
    assert shapely.Polygon(r).symmetric_difference(shapely.Polygon(left * [-1, 1])).area < 1.0


def test_burrs_follow_the_configured_distributions(workpieces):
    counts = [len(w.burrs) for w in workpieces]
    assert min(counts) >= 2 and max(counts) <= 8 and len(set(counts)) >= 4
    for w in workpieces:
        nominal = w.nominal_polygon
        for b in w.burrs:
            poly = shapely.Polygon(b.polygon_mm)
            assert poly.is_valid
            assert 10 - 1e-6 <= b.length_mm <= 90 + 1e-6
            assert 1.0 <= b.thickness_mm <= 2.0
            assert b.width_max_mm <= 12.0 + 1e-9
            # outside the nominal sole, up to the root's sliver
            assert poly.intersection(nominal).area < 0.01 * poly.area + 0.05
            # its outer edge reaches the drawn width outward from the outline
            reach = max(nominal.exterior.distance(shapely.Point(p)) for p in b.polygon_mm)
            assert reach == pytest.approx(b.width_max_mm, rel=0.05, abs=0.2)
        for a, b in zip(w.burrs, w.burrs[1:]):
            assert shapely.Polygon(a.polygon_mm).intersection(shapely.Polygon(b.polygon_mm)).area < 1e-6
        assert w.burr_area_mm2 > 0


def test_burrs_sit_on_toe_or_heel_curves_and_on_the_concave_waist(workpieces):
    on_waist = 0
    for w in workpieces:
        s = arclength_mm(w.nominal_mm)
        kappa = signed_curvature(w.nominal_mm)
        waist = s[int(np.argmin(kappa))]
        per = s[-1]
        on_waist += any((waist - b.s0_mm) % per <= b.length_mm for b in w.burrs)
    assert on_waist >= 0.8 * len(workpieces)


def test_sole_frame_is_the_thesis_one(workpieces):
    for w in workpieces[:10]:
        box = shapely.oriented_envelope(w.sole_with_burrs)
        c = shapely.get_coordinates(box)[:4]
        np.testing.assert_allclose(c.mean(axis=0), 0.0, atol=1e-6)
        sides = np.diff(c[:3], axis=0)
        long_side = sides[np.argmax(np.linalg.norm(sides, axis=1))]
        assert abs(long_side[0]) < 1e-6 * np.linalg.norm(long_side)  # long side along y
        assert w.nominal_mm.shape == (OUTLINE_POINTS, 2)
        # the toe points to +y: the forefoot half is wider than the heel half
        fore, heel = w.nominal_mm[w.nominal_mm[:, 1] > 0], w.nominal_mm[w.nominal_mm[:, 1] < 0]
        assert np.ptp(fore[:, 0]) > np.ptp(heel[:, 0])


def test_same_seed_same_workpiece_bit_for_bit():
    a, b = make_workpiece(11), make_workpiece(11)
    np.testing.assert_array_equal(a.nominal_mm, b.nominal_mm)
    assert len(a.burrs) == len(b.burrs)
    for x, y in zip(a.burrs, b.burrs):
        np.testing.assert_array_equal(x.polygon_mm, y.polygon_mm)
    assert (a.thickness_mm, a.parting_z_mm) == (b.thickness_mm, b.parting_z_mm)
    assert not np.array_equal(a.nominal_mm, make_workpiece(12).nominal_mm)


def test_all_families_and_both_sides_appear(workpieces):
    assert {w.family for w in workpieces} == set(FAMILIES)
    assert {w.side for w in workpieces} == {"left", "right"}


def test_user_outline_from_csv_and_array(tmp_path):
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    pts = np.c_[45 * np.cos(t), 130 * np.sin(t)]
    path = tmp_path / "sole.csv"
    np.savetxt(path, pts, delimiter=",", header="x,y", comments="")
    w = make_workpiece(0, outline=path)
    assert w.family == "user"
    assert abs(shapely.Polygon(w.nominal_mm).area - np.pi * 45 * 130) < 0.01 * np.pi * 45 * 130
    w2 = make_workpiece(0, outline=pts[::-1])  # clockwise is accepted and reoriented
    assert polygon_area_mm2(w2.nominal_mm) > 0


@pytest.mark.parametrize(
    "pts, match",
    [
        (np.zeros((10, 3)), "shape"),
        (np.array([[0, 0], [100, 0], [0, 100], [100, 100]] * 3, float), "vertices|simple"),
        (np.c_[np.r_[0:280:10, 280:0:-10], np.r_[[0] * 28, [50] * 28]] * [1, 1] + [[0, 0]], None),
        (np.c_[np.cos(np.linspace(0, 6.28, 50)), np.sin(np.linspace(0, 6.28, 50))] * 10.0, "long"),
        (np.c_[[0, 1, np.nan] * 4, [0, 1, 2] * 4], "NaN"),
    ],
)
def test_bad_outlines_get_a_clear_error(pts, match):
    if match is None:  # a valid rectangle-ish outline passes
        load_outline(pts)
        return
    with pytest.raises(OutlineError, match=match):
        load_outline(pts)


def test_bowtie_outline_is_rejected_as_not_simple():
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    bowtie = np.c_[50 * np.sin(2 * t), 130 * np.sin(t)]
    with pytest.raises(OutlineError, match="not a simple polygon"):
        load_outline(bowtie)


def test_missing_and_corrupt_outline_files(tmp_path):
    with pytest.raises(OutlineError, match="does not exist"):
        load_outline(tmp_path / "nope.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\nthree,four\n")
    with pytest.raises(OutlineError, match="not a CSV"):
        load_outline(bad)


def test_invalid_config_values_are_rejected():
    with pytest.raises(ConfigError, match="n_burrs"):
        WorkpieceConfig(n_burrs=(3, 12))
    with pytest.raises(ConfigError, match="families"):
        WorkpieceConfig(families=("clog",))
    with pytest.raises(ConfigError, match="seed"):
        make_workpiece(-1)


def test_no_burr_config_gives_clean_soles():
    w = make_workpiece(3, WorkpieceConfig(n_burrs=(0, 0)))
    assert w.burrs == () and w.burr_area_mm2 == 0


@pytest.mark.parametrize("res", [0.25, 0.125])
def test_raster_area_matches_polygon_area(workpieces, res):
    w = workpieces[0]
    raster = SoleRaster.around(np.vstack([w.nominal_mm, *w.burr_polygons_mm]), res)
    area = rasterize_polygons(raster, [w.nominal_mm]).sum() * raster.cell_area_mm2
    assert area == pytest.approx(w.nominal_polygon.area, rel=2e-3)
    burrs = rasterize_polygons(raster, w.burr_polygons_mm).sum() * raster.cell_area_mm2
    assert burrs == pytest.approx(w.burr_area_mm2, rel=0.03)


def test_prism_mesh_is_a_closed_solid_with_the_right_volume(workpieces):
    w = workpieces[0]
    pm = prism_mesh(w.nominal_mm, 0.0, w.thickness_mm)
    tm = pm.to_trimesh()
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume == pytest.approx(w.nominal_polygon.area * w.thickness_mm * 1e-9, rel=1e-9)


def test_burr_chunk_meshes_are_closed_solids_covering_the_burr(workpieces):
    from deburr_env.geometry.mesh import ladder_prism_meshes

    w = workpieces[1]
    for b in w.burrs:
        rings = b.chunk_rings_mm(w.nominal_mm, 8, 8)
        meshes = ladder_prism_meshes(rings, 5.0, 6.0)
        volume = 0.0
        for pm in meshes:
            tm = pm.to_trimesh()
            assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
            volume += tm.volume
        # the chunks cover the burr plus the 0.3 mm hidden overlap into the sole
        area_mm2 = volume / 1e-9
        assert b.area_mm2 < area_mm2 < b.area_mm2 + 0.3 * b.length_mm * 1.1
