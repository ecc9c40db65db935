"""Paired statistics: the t-interval, the signed-rank test, median and wins/losses, and when they agree."""

from __future__ import annotations

from deburr_env.benchmark.compare import paired_difference
from deburr_env.benchmark.suites import seed_range, suite

import numpy as np
import pytest


def test_a_clear_gain_is_significant_by_both_tests():
    rng = np.random.default_rng(0)
    b = rng.normal(size=40)
    d = paired_difference(b + 1.0 + 0.1 * rng.normal(size=40), b)
    assert d["wins"] == 40 and d["losses"] == 0
    assert d["median"] == pytest.approx(1.0, abs=0.1)
    assert d["p_signed_rank"] < 1e-6 and d["significant"] == 1


def test_a_few_large_swings_carry_the_mean_but_not_the_median():
    """The issue's case: most episodes lose a little, a few win a lot; the t-test alone would call it a gain."""
    d = np.r_[np.full(6, 30.0), np.full(34, -1.0)]
    out = paired_difference(d, np.zeros_like(d))
    assert out["mean"] > 0 and out["median"] < 0
    assert out["wins"] == 6 and out["losses"] == 34
    assert out["significant"] == 0


def test_no_difference_is_not_significant():
    out = paired_difference(np.ones(10), np.ones(10))
    assert out["wins"] == out["losses"] == 0 and out["significant"] == 0


def test_a_seed_range_from_a_suite_start_is_the_suite():
    assert seed_range(720_000, 720_200) == suite("test")
    far = seed_range(5_000_000, 5_000_030)
    assert [e.seed for e in far] == list(range(5_000_000, 5_000_030))
    assert len({(e.family, e.side, e.lighting) for e in far}) == 24  # every family, side and light: 4 x 2 x 3
