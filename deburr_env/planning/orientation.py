"""The tool orientation in the burr frame, T' of eq. 6.4: the demonstrated R_final (thesis Table 6.1).

Until an orientation is learned from demonstrations, the planner places the
TCP at ``burr_frame @ T_BURR_TCP_DEMONSTRATED``: the printed R_final, projected
on SO(3), with no translation (the TCP is the blade tip, on the root).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["R_FINAL", "pose_from_rotation"]

# Printed with 3 decimals, the matrix is not quite orthonormal; its nearest
# rotation (SVD projection) is used. Intrinsic Euler XYZ: (178.72, -9.60,
# -178.78) deg, the thesis' "[178.70 - 9.61 - 178.77]" read with minus signs.
_R_PRINTED = np.array([[-0.986, 0.021, -0.167], [0.025, 0.999, -0.022], [0.166, -0.026, -0.986]])
_u, _, _vt = np.linalg.svd(_R_PRINTED)
#: Expert TCP orientation in the burr frame (nearest rotation to the thesis' printed matrix).
R_FINAL: NDArray[np.float64] = _u @ _vt
del _u, _vt


def pose_from_rotation(R: NDArray[np.float64], p: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """4x4 pose from a rotation ``(3, 3)`` and an optional translation ``(3,)`` [m]."""
    T = np.eye(4)
    T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T
