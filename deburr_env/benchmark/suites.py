"""Fixed seed suites: every episode names its seed, outline family, side and lighting.

Suites cycle through all (family, side, lighting) combinations, so even
``smoke`` covers several families, both sides and all lighting levels.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from deburr_env.exceptions import ConfigError
from deburr_env.validation import MAX_SEED

__all__ = ["MAX_RANGE_EPISODES", "SUITES", "Episode", "seed_range", "suite"]

#: Suite name -> (number of episodes, first seed). Seed ranges are disjoint. ``val`` is the held-out
#: suite agents are evaluated on while they train (``deburr-train``), so ``test`` stays unseen.
SUITES = {"smoke": (5, 700_000), "dev": (50, 710_000), "test": (200, 720_000), "val": (50, 730_000)}
LEVELS = ("standard", "brighter", "darker")


@dataclass(frozen=True)
class Episode:
    """One benchmark episode.

    Attributes:
        seed: Reset seed.
        family: Outline family.
        side: ``"left"`` or ``"right"``.
        lighting: Lighting level.
    """

    seed: int
    family: str
    side: str
    lighting: str

    @property
    def options(self) -> dict:
        """``reset(options=...)`` of this episode."""
        from deburr_env.geometry.workpiece import WorkpieceConfig

        return {"workpiece_config": WorkpieceConfig(families=(self.family,), sides=(self.side,)),
                "lighting": self.lighting}


#: The most episodes a seed range ``START:STOP`` holds (a day of 2-core benchmarking is a few thousand).
MAX_RANGE_EPISODES = 100_000


def suite(name: str) -> list[Episode]:
    """The episodes of a named suite (see :data:`SUITES`), of seeds ``"START:STOP"`` (:func:`seed_range`), or of a
    cell's validation or test soles (``"cell3-test"``: :mod:`~deburr_env.sim.cells`)."""
    from deburr_env.sim.cells import cell_seeds, parse_cell_suite

    in_cell = parse_cell_suite(name)
    if in_cell is not None:
        seeds = cell_seeds(*in_cell)
        return seed_range(seeds[0], seeds[-1] + 1)
    if name not in SUITES:
        start, sep, stop = name.partition(":")
        if sep and start.isdigit() and stop.isdigit() and int(start) < int(stop):
            if int(stop) - int(start) > MAX_RANGE_EPISODES or int(stop) - 1 > MAX_SEED:
                raise ConfigError(f"seeds {name!r}: a range holds at most {MAX_RANGE_EPISODES:,} episodes, seeds "
                                  f"up to {MAX_SEED} (2^63 - 1); split a longer run into ranges")
            return seed_range(int(start), int(stop))
        raise ConfigError(f"unknown suite {name!r}; valid: {sorted(SUITES)}, seeds START:STOP "
                          "(non-negative integers, START < STOP), or a cell's soles cellN-val, cellN-test")

    n, first = SUITES[name]
    return seed_range(first, first + n)


def seed_range(start: int, stop: int) -> list[Episode]:
    """Episodes of seeds ``start`` to ``stop - 1``, families, sides and lights cycling as in the suites.

    Episode ``i`` of the range gets the combination a suite's ``i``-th episode gets, so a range that
    starts where a suite starts is that suite.
    """
    from deburr_env.geometry.outline import FAMILIES

    combos = list(itertools.product(sorted(FAMILIES), ("left", "right"), LEVELS))
    first, n = int(start), int(stop) - int(start)
    # Step through the combinations with a stride coprime to their count, so short suites spread out.
    stride = 7
    return [Episode(first + i, *combos[(i * stride) % len(combos)]) for i in range(n)]
