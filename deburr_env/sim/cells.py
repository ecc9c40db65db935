"""The benchmark's cells: fixed cell numbers, each with its own training, validation and test soles.

A residual is trained in the cell it runs in: the cell's calibration, fixture and tool errors
are constants there (:func:`~deburr_env.sim.cell_errors.draw_episode_errors` with a ``cell``),
and only the sole changes. A cell number ``N`` names those errors at every level (the same
standard normals, scaled by the level's σ), and its soles are reset seeds no other cell and no
suite uses:

| split | reset seeds of cell ``N`` | for |
|---|---|---|
| ``train`` | ``10**9 (N + 1) + [0, 10**8)`` | training: any number of soles, never scored |
| ``val`` | ``10**9 (N + 1) + 10**8 + [0, 8)`` | choosing a checkpoint while training |
| ``test`` | ``10**9 (N + 1) + 2·10**8 + [0, 20)`` | the scores (``deburr-bench --cell N``) |

The suites' seeds (``smoke``, ``dev``, ``test``, ``val``: 700 000-730 049) lie below every
cell's. :data:`BENCHMARK_CELLS` are the published cells (the same numbers at both levels);
their drawn errors are in ``docs/results/cells.md`` (``deburr-figures cells``), and
:func:`describe_cell` gives them in the units a cell engineer reads.
"""

from __future__ import annotations

from deburr_env.exceptions import ConfigError
from deburr_env.sim.cell_errors import cell_error_config, cell_errors_of, check_cell

import numpy as np

__all__ = ["BENCHMARK_CELLS", "CELL_SPLITS", "cell_seeds", "cell_suite_name", "describe_cell", "parse_cell_suite"]

#: The published cells: cell numbers 0-11, at either level.
BENCHMARK_CELLS = tuple(range(12))
#: Split -> (offset of its first seed within the cell's block, number of soles; None: as many as asked).
CELL_SPLITS: dict[str, tuple[int, int | None]] = {"train": (0, None), "val": (10**8, 8), "test": (2 * 10**8, 20)}
_BLOCK = 10**9


def cell_seeds(cell: int, split: str, n: int | None = None, start: int = 0) -> list[int]:
    """Reset seeds of ``split`` soles of cell ``cell``: ``n`` of them from the ``start``-th (all of ``val`` or
    ``test`` when ``n`` is None; ``train`` needs ``n``)."""
    cell = check_cell(cell)
    if cell is None:
        raise ConfigError("cell_seeds needs a cell number, got None")
    if split not in CELL_SPLITS:
        raise ConfigError(f"split {split!r} is not one of {sorted(CELL_SPLITS)}")
    offset, size = CELL_SPLITS[split]
    if n is None:
        if size is None:
            raise ConfigError("the train split has no fixed size: give how many soles (n)")
        n = size - start
    if n < 0 or start < 0 or (size is not None and start + n > size):
        raise ConfigError(f"soles {start} to {start + n - 1} are outside the {split} split of {size} soles")
    first = _BLOCK * (cell + 1) + offset + start
    return list(range(first, first + n))


def cell_suite_name(cell: int, split: str = "test") -> str:
    """The suite name of a cell's split, as rows record it: ``"cell3-test"``."""
    cell_seeds(cell, split, 0)  # checks both
    return f"cell{int(cell)}-{split}"


def parse_cell_suite(name: str) -> tuple[int, str] | None:
    """``(cell, split)`` of a suite name such as ``"cell3-test"``; None when the name is no cell's."""
    head, sep, split = name.partition("-")
    if not (sep and head.startswith("cell") and head[4:].isdigit() and split in CELL_SPLITS and split != "train"):
        return None
    return int(head[4:]), split


def describe_cell(cell: int, level: str) -> dict[str, float]:
    """The cell-level errors of cell ``cell`` at ``level``, in a cell engineer's units (truth minus belief)."""
    e = cell_errors_of(cell_error_config(level), cell)
    deg = np.degrees
    return {"cell": int(cell), "level": level,
            "hand_eye_mm": float(np.linalg.norm(e.cam_offset_m) * 1e3),
            "hand_eye_deg": float(deg(np.linalg.norm(e.cam_rotvec))),
            "hand_eye_tilt_deg": float(deg(np.linalg.norm(e.cam_rotvec[:2]))),
            "focal_pct": float((e.focal_scale - 1.0) * 100.0), "plate_mm": float(e.plate_dz_m * 1e3),
            "tcp_mm": float(np.linalg.norm(e.tcp_offset_m) * 1e3),
            "tcp_tilt_deg": float(deg(np.linalg.norm(e.tcp_tilt)))}
