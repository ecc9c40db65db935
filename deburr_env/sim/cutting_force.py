"""The cutting force: what the edge cuts each step, turned into the force that resists the blade.

Machining's rule, ``F = k_c A``: the force is the cross-section ``A`` of material the edge
meets head-on times the material's specific cutting resistance ``k_c``. For a sharp edge
parting an elastomer, ``k_c A`` is the fracture energy ``G_c`` per area of new cut face
(Lake & Yeoh's razor-blade cutting; ``docs/force_sensing.md`` has the sources) times the
height of the cut: a kerf through a flash of thickness ``t`` costs ``F = G_c t`` (at the
default ``G_c`` = 1 kJ/m², in the sourced range 150 J/m² to 3 kJ/m², a 1-2 mm flash
resists with 1-2 N).

From one step of the material-removal model (:class:`~deburr_env.sim.cutting.Engagement`):
the volume cut per millimetre the engaged edge advanced, ``(V_burr + V_nominal) / d``, is the
cross-section swept. The edge meets at most the kerf's cross-section, ``w t``, head-on: more
is swept sideways by its flank when the blade moves across its own plane (which the removal
model lets it remove, but which is not the edge cutting), or is the whole edge plunging in
on a stroke's first step. So

    F = (G_c / w) · min((V_burr + V_nominal) / d, w t) · (V_burr + κ V_nominal) / (V_burr + V_nominal)

along ``-û``, against the edge's motion. The last factor is the mix of materials: 1 in flash,
``κ`` (``nominal_factor``, reasoned, not sourced) in the sole body. Why more: flash cut at
its root is a thin free ligament that bends away from the blade, while a kerf in the body is
closed on both sides, so the blade also wedges the material apart and rubs both flanks, the
term the slice-push literature names the largest. So along a cut the force reads about 0
beyond the burr, ``G_c t`` in flash, ``κ G_c t`` in the sole and values between while the
kerf straddles the root: what a force controller can hold.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.sim.cutting import Engagement
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray

__all__ = ["CuttingForceConfig", "cutting_force_sole"]


@dataclass(frozen=True)
class CuttingForceConfig:
    """Parameters of the cutting force and of the flange's force/torque sensor.

    Attributes:
        fracture_energy_j_m2: ``G_c``, cutting energy per area of new cut face [J/m²] (= [N/mm] × 1000);
            0 turns the cutting force off.
        nominal_factor: ``κ``, how much harder the sole body cuts than flash, per cross-section [-].
        sensor_noise_n: Standard deviation of the F/T sensor's force noise, each axis [N].
        sensor_noise_nm: Standard deviation of its torque noise, each axis [N·m].
    """

    fracture_energy_j_m2: float = 1000.0
    nominal_factor: float = 3.0
    sensor_noise_n: float = 0.05
    sensor_noise_nm: float = 0.003

    def __post_init__(self) -> None:
        check_ranges(self, {"fracture_energy_j_m2": (0.0, 1e5), "nominal_factor": (1.0, 100.0),
                            "sensor_noise_n": (0.0, 10.0), "sensor_noise_nm": (0.0, 1.0)})


def cutting_force_sole(engagement: Engagement | None, kerf_width_mm: float,
                       config: CuttingForceConfig) -> NDArray[np.float64]:
    """Cutting force on the blade, ``(3,)`` in the sole frame [N] (zeros when it cut nothing).

    Args:
        engagement: What the kerf cut this step (:attr:`~deburr_env.sim.cutting.CutDelta.engagement`).
        kerf_width_mm: Width of the kerf, ``w`` [mm].
        config: ``G_c`` and ``κ``.
    """
    if engagement is None or engagement.advance_mm <= 0.0 or config.fracture_energy_j_m2 == 0.0:
        return np.zeros(3)
    volume = engagement.burr_mm3 + engagement.nominal_mm3
    if volume <= 0.0:
        return np.zeros(3)
    g_c = config.fracture_energy_j_m2 * 1e-3  # J/m² = N/m -> N/mm
    head_on_mm2 = min(volume / engagement.advance_mm, kerf_width_mm * engagement.slab_mm)
    mix = (engagement.burr_mm3 + config.nominal_factor * engagement.nominal_mm3) / volume
    return -(g_c / kerf_width_mm * head_on_mm2 * mix) * engagement.direction_sole
