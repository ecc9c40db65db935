"""Cells: the cell-level errors hold for every sole of a cell, the sole-level ones change; the splits' soles."""

from __future__ import annotations

from dataclasses import fields

from deburr_env.benchmark.suites import SUITES, suite
from deburr_env.exceptions import ConfigError
from deburr_env.sim.cell_errors import (
    CELL_LEVEL_FIELDS,
    SOLE_LEVEL_FIELDS,
    UNCERTAINTY_LEVELS,
    CellErrors,
    cell_errors_of,
    draw_cell_errors,
    draw_episode_errors,
)
from deburr_env.sim.cells import BENCHMARK_CELLS, cell_seeds, cell_suite_name, describe_cell, parse_cell_suite

import numpy as np
import pytest

SEVERE = UNCERTAINTY_LEVELS["severe"]


def _equal(a: CellErrors, b: CellErrors, names) -> bool:
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in names)


def test_the_fields_split_into_cell_and_sole_level_with_none_left_out():
    assert set(CELL_LEVEL_FIELDS) | set(SOLE_LEVEL_FIELDS) == {f.name for f in fields(CellErrors)}
    assert not set(CELL_LEVEL_FIELDS) & set(SOLE_LEVEL_FIELDS)


def test_in_a_cell_the_cell_level_errors_hold_and_the_sole_level_ones_change():
    a = draw_episode_errors(SEVERE, np.random.default_rng([11, 0xCE11]), cell=3)
    b = draw_episode_errors(SEVERE, np.random.default_rng([12, 0xCE11]), cell=3)
    assert _equal(a, b, CELL_LEVEL_FIELDS)
    assert a.sole_dz_m != b.sole_dz_m and a.outline_scale != b.outline_scale
    other = draw_episode_errors(SEVERE, np.random.default_rng([11, 0xCE11]), cell=4)
    assert not _equal(a, other, ("cam_rotvec",))
    # the sole's own errors are the episode's, whatever the cell
    assert _equal(a, other, SOLE_LEVEL_FIELDS)


def test_no_cell_draws_every_error_per_episode_bit_for_bit_as_before():
    rng_a, rng_b = np.random.default_rng([5, 0xCE11]), np.random.default_rng([5, 0xCE11])
    assert _equal(draw_episode_errors(SEVERE, rng_a, None), draw_cell_errors(SEVERE, rng_b),
                  [f.name for f in fields(CellErrors)])


def test_a_cell_at_severe_is_the_same_cell_at_typical_with_larger_errors():
    typical, severe = cell_errors_of(UNCERTAINTY_LEVELS["typical"], 7), cell_errors_of(SEVERE, 7)
    ratio = SEVERE.hand_eye_deg / UNCERTAINTY_LEVELS["typical"].hand_eye_deg
    assert np.allclose(severe.cam_rotvec, typical.cam_rotvec * ratio)
    d = describe_cell(7, "severe")
    assert d["hand_eye_deg"] == pytest.approx(np.degrees(np.linalg.norm(severe.cam_rotvec)))


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True, 2**31])
def test_a_cell_is_a_non_negative_integer(bad):
    with pytest.raises(ConfigError, match="cell"):
        cell_errors_of(SEVERE, bad)


def test_each_cell_has_its_own_soles_apart_from_every_suite_and_every_other_cell():
    suites = {ep.seed for name in SUITES for ep in suite(name)}
    seen: set[int] = set()
    for cell in BENCHMARK_CELLS:
        splits = {s: set(cell_seeds(cell, s) if s != "train" else cell_seeds(cell, s, 50)) for s in
                  ("train", "val", "test")}
        assert len(splits["val"]) == 8 and len(splits["test"]) == 20
        assert not (splits["train"] & splits["val"]) and not (splits["train"] & splits["test"])
        assert not (splits["val"] & splits["test"])
        everything = set().union(*splits.values())
        assert not everything & suites and not everything & seen
        seen |= everything


def test_a_cell_suite_is_named_and_parsed_back():
    assert cell_suite_name(3, "test") == "cell3-test"
    assert parse_cell_suite("cell3-test") == (3, "test")
    assert parse_cell_suite("cell3-train") is None and parse_cell_suite("dev") is None
    assert [ep.seed for ep in suite("cell3-val")] == cell_seeds(3, "val")
    with pytest.raises(ConfigError, match="train split has no fixed size"):
        cell_seeds(3, "train")
    with pytest.raises(ConfigError, match="outside the test split"):
        cell_seeds(3, "test", 5, start=18)
    with pytest.raises(ConfigError, match="cellN-val"):
        suite("cell3-everything")
