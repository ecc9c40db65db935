"""The cutting force against its closed form: G_c t in flash, κ G_c t in the sole, nothing beyond the burr."""

from __future__ import annotations

from deburr_env.exceptions import ConfigError
from deburr_env.sim.cutting import CuttingConfig, CuttingModel
from deburr_env.sim.cutting_force import CuttingForceConfig, cutting_force_sole

import numpy as np
import pytest
from test_cutting import BURR_W, SLAB, W_KERF, X0, X1, drive, line, rectangle, workpiece_with

G_C = 1.0  # N/mm at the default 1 kJ/m²
KAPPA = 3.0
RES = 0.25  # the model's column spacing [mm]


@pytest.fixture(scope="module")
def straight():
    """The rectangle of ``test_cutting`` with its 5 mm burr along 60 mm of the bottom edge (y = -40 mm)."""
    return workpiece_with(rectangle(), X0 + 100.0, X1 + 100.0, BURR_W)


def force_midway(workpiece, y_mm: float, config: CuttingForceConfig | None = None) -> np.ndarray:
    """Mean force of a stroke along the bottom edge at ``y_mm``, over 10 mm halfway along the burr (sole frame, N).

    The steps are one column (0.25 mm) long, so that each one's kerf front crosses one column.
    """
    model = CuttingModel(workpiece, CuttingConfig(kerf_width_mm=W_KERF))
    drive(model, line(X0 - 10, -10.0, y_mm, step=RES))
    forces = [cutting_force_sole(drive(model, [p], heading=lambda k: (1.0, 0.0)).engagement, W_KERF,
                                 config or CuttingForceConfig()) for p in line(-10.0 + RES, 0.0, y_mm, step=RES)]
    return np.mean(forces, axis=0)


@pytest.mark.parametrize(("y_mm", "expected_n"), [
    (-41.0, G_C * SLAB),                     # 1 mm outward: the kerf in flash only
    (-39.0, KAPPA * G_C * SLAB),             # 1 mm inward: in the sole only
    (-40.0, (1 + KAPPA) / 2 * G_C * SLAB),   # on the root: half and half
    (-47.0, 0.0),                            # 2 mm beyond the burr: nothing to cut
])
def test_the_force_is_the_cross_section_times_the_cutting_resistance(straight, y_mm, expected_n):
    force = force_midway(straight, y_mm)
    assert np.linalg.norm(force) == pytest.approx(expected_n, rel=0.03, abs=1e-9)
    if expected_n:
        assert force @ np.array([1.0, 0.0, 0.0]) < 0  # against the motion (+x)


def test_deeper_than_the_modelled_strip_the_sole_is_still_solid_and_gouged(straight):
    model = CuttingModel(straight, CuttingConfig(kerf_width_mm=W_KERF))
    depth = model.config.depth_inside_mm + 2.0
    drive(model, line(X0 - 10, 0.0, -40.0 + depth))
    delta = drive(model, line(0.2, 0.2, -40.0 + depth), heading=lambda k: (1.0, 0.0))
    assert np.linalg.norm(cutting_force_sole(delta.engagement, W_KERF, CuttingForceConfig())) == pytest.approx(
        KAPPA * G_C * SLAB, rel=0.03)
    swept_mm = 40.2  # every step after the stroke's first, from x = -40 to 0.2 mm
    assert model.scores().gouge_mm2 == pytest.approx(W_KERF * swept_mm, rel=0.01)


def test_sweeping_the_edge_sideways_does_not_inflate_the_force(straight):
    """Moving across its own plane, the blade removes a band as wide as its edge; it meets only the kerf head-on."""
    model = CuttingModel(straight, CuttingConfig(kerf_width_mm=W_KERF))
    xs = X0 + 1.0 + 0.2 * np.arange(40)
    ys = -40.5 - 0.08 * np.arange(len(xs))  # 0.08 mm out per 0.2 mm on (22 degrees off the edge), in the burr
    delta = drive(model, np.c_[xs, ys], heading=lambda k: (1.0, 0.0))
    assert delta.engagement.burr_mm3 > 2 * W_KERF * 0.2 * SLAB  # it did remove more than a kerf
    assert np.linalg.norm(cutting_force_sole(delta.engagement, W_KERF, CuttingForceConfig())) == pytest.approx(
        G_C * SLAB, rel=1e-9)


def test_no_fracture_energy_no_force_and_the_config_is_validated(straight):
    assert not force_midway(straight, -40.0, CuttingForceConfig(fracture_energy_j_m2=0.0)).any()
    assert not cutting_force_sole(None, W_KERF, CuttingForceConfig()).any()
    for bad in ({"fracture_energy_j_m2": -1.0}, {"nominal_factor": 0.5}, {"sensor_noise_n": float("nan")}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            CuttingForceConfig(**bad)
