"""Averaging rotations (Hartley, Trumpf, Dai and Li, "Rotation Averaging", IJCV 2013).

- :func:`chordal_mean`: the L2 chordal mean, the rotation closest (Frobenius) to the arithmetic
  mean of the matrices: the SVD projection of that mean (Moakher 2002). Optimal for small
  Gaussian noise, but an outlier pulls it in proportion to its size.
- :func:`geodesic_median`: the L1 geodesic median by Weiszfeld's iteration on SO(3) (Hartley,
  Aftab and Trumpf, CVPR 2011), started from the chordal mean. A frame whose pose the network
  got wrong (a flipped planar pose, a tool hidden by the hand) weighs by direction, not by its
  angle, so a few such frames barely move it. This is the average the orientation learning uses.

The thesis averaged quaternions (the eigenvector method of Markley et al. 2007 is the same
estimate as the chordal mean, up to the metric).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["chordal_mean", "geodesic_median"]


def _check(R: NDArray[np.float64]) -> NDArray[np.float64]:
    R = np.asarray(R, dtype=np.float64)
    if R.ndim != 3 or R.shape[1:] != (3, 3) or len(R) == 0:
        raise ValueError(f"rotations must be an (N, 3, 3) array with N >= 1, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError("rotations contain NaN or inf")
    return R


def chordal_mean(R: NDArray[np.float64], weights: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The L2 chordal mean of ``(N, 3, 3)`` rotations (optionally weighted), a 3x3 rotation."""
    R = _check(R)
    w = np.ones(len(R)) if weights is None else np.asarray(weights, dtype=np.float64)
    M = np.einsum("n,nij->ij", w, R)
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def geodesic_median(R: NDArray[np.float64], iterations: int = 100, tol_rad: float = 1e-10) -> NDArray[np.float64]:
    """The L1 geodesic median of ``(N, 3, 3)`` rotations (Weiszfeld on SO(3)), a 3x3 rotation."""
    R = _check(R)
    S = chordal_mean(R)
    for _ in range(iterations):
        v = Rotation.from_matrix(np.einsum("ji,njk->nik", S, R)).as_rotvec()  # log(S^T R_n)
        d = np.linalg.norm(v, axis=1)
        keep = d > 1e-12  # a sample at the estimate has no direction
        if not np.any(keep):
            break
        step = (v[keep] / d[keep, None]).sum(0) / (1.0 / d[keep]).sum()
        S = S @ Rotation.from_rotvec(step).as_matrix()
        if np.linalg.norm(step) < tol_rad:
            break
    return S
