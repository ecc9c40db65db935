"""Compiled inner loops of the material-removal model (numba; see ``cutting.py`` for the model).

Columns hold material as sorted d-intervals in ``lo[c, k] < hi[c, k]``; empty
slots hold ``(inf, -inf)`` after the occupied ones. All lengths are in mm.
The functions work in place on preallocated arrays and allocate nothing per
call beyond scalars.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["column_scores", "drop_detached", "kerf_half_planes", "material_area", "nearest_columns", "subtract_kerf"]

INF = np.inf


@njit(cache=True)
def nearest_columns(P: np.ndarray, pts: np.ndarray, out: np.ndarray, hint: int, radius: int,
                    near2: float) -> None:
    """Index of the column foot point ``P`` ``(C, 2)`` nearest to each of ``pts`` ``(M, 2)``.

    Searches ``radius`` columns around ``hint`` first (the blade moves little
    between steps) and the whole outline when the best lies on that border or
    is farther than ``sqrt(near2)``: away from the outline (a transit over the
    sole) the window may hold a local minimum on the wrong side.
    """
    n = P.shape[0]
    for m in range(pts.shape[0]):
        best, arg = INF, 0
        span = min(radius, n // 2)
        for off in range(-span, span + 1):
            c = (hint + off) % n
            dx, dy = P[c, 0] - pts[m, 0], P[c, 1] - pts[m, 1]
            d = dx * dx + dy * dy
            if d < best:
                best, arg = d, c
        rel = (arg - hint + n // 2) % n - n // 2
        if span < n // 2 and (abs(rel) >= span - 1 or best > near2):
            for c in range(n):
                dx, dy = P[c, 0] - pts[m, 0], P[c, 1] - pts[m, 1]
                d = dx * dx + dy * dy
                if d < best:
                    best, arg = d, c
        out[m] = arg


@njit(cache=True)
def kerf_half_planes(pts: np.ndarray, radius: float, caps: np.ndarray, normals: np.ndarray,
                     offsets: np.ndarray) -> int:
    """Half-planes ``n . x <= h`` of conv(pts) dilated by ``radius``; returns their count.

    ``pts`` ``(4, 2)``: the two edge segments of the sweep. The edges of the
    convex hull give exact long sides; the ``caps`` directions (unit, ``(16, 2)``)
    close the ends. ``normals``/``offsets`` need room for 12 + 16 planes.
    """
    n_pts = pts.shape[0]
    count = 0
    # Every pair of points whose line leaves all points on one side is a hull edge.
    for i in range(n_pts):
        for j in range(n_pts):
            if i == j:
                continue
            ex, ey = pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1]
            length = np.sqrt(ex * ex + ey * ey)
            if length < 1e-9:
                continue
            nx, ny = ey / length, -ex / length  # right-hand normal
            ok = True
            base = nx * pts[i, 0] + ny * pts[i, 1]
            for k in range(n_pts):
                v = nx * pts[k, 0] + ny * pts[k, 1]
                if v > base + 1e-9:
                    ok = False
                    break
            if ok:
                normals[count, 0], normals[count, 1] = nx, ny
                offsets[count] = base + radius
                count += 1
    for q in range(caps.shape[0]):
        nx, ny = caps[q, 0], caps[q, 1]
        hmax = -INF
        for k in range(n_pts):
            hmax = max(hmax, nx * pts[k, 0] + ny * pts[k, 1])
        normals[count, 0], normals[count, 1] = nx, ny
        offsets[count] = hmax + radius
        count += 1
    return count


@njit(cache=True)
def subtract_kerf(lo: np.ndarray, hi: np.ndarray, cols: np.ndarray, P: np.ndarray, N: np.ndarray,
                  normals: np.ndarray, offsets: np.ndarray, n_planes: int, changed: np.ndarray) -> int:
    """Remove from each column of ``cols`` its chord through the convex kerf region.

    The column's line is X(d) = P[c] + d N[c]; the region is the intersection
    of ``n_planes`` half-planes. Writes the columns that lost material into
    ``changed`` and returns how many. A column that would hold more pieces
    than it has slots drops its smallest one (never seen in practice).
    """
    K = lo.shape[1]
    m = 0
    for ci in range(cols.shape[0]):
        c = cols[ci]
        a, b = -INF, INF
        for j in range(n_planes):
            num = offsets[j] - (normals[j, 0] * P[c, 0] + normals[j, 1] * P[c, 1])
            den = normals[j, 0] * N[c, 0] + normals[j, 1] * N[c, 1]
            if den > 1e-12:
                b = min(b, num / den)
            elif den < -1e-12:
                a = max(a, num / den)
            elif num < 0.0:
                a, b = INF, -INF
                break
        if not a < b:
            continue
        hit = False
        for k in range(K):
            if hi[c, k] > lo[c, k] and min(hi[c, k], b) - max(lo[c, k], a) > 1e-9:
                hit = True
                break
        if not hit:
            continue
        # Rebuild the column: every piece minus [a, b], in order.
        new_lo = np.empty(K + 1)
        new_hi = np.empty(K + 1)
        n_new = 0
        for k in range(K):
            l0, h0 = lo[c, k], hi[c, k]
            if not h0 > l0:
                break
            for l1, h1 in ((l0, min(h0, a)), (max(l0, b), h0)):
                if h1 - l1 > 1e-9:
                    new_lo[n_new], new_hi[n_new] = l1, h1
                    n_new += 1
        if n_new > K:  # drop the smallest piece
            worst, arg = INF, 0
            for k in range(n_new):
                if new_hi[k] - new_lo[k] < worst:
                    worst, arg = new_hi[k] - new_lo[k], k
            for k in range(arg, n_new - 1):
                new_lo[k], new_hi[k] = new_lo[k + 1], new_hi[k + 1]
            n_new -= 1
        for k in range(K):
            if k < n_new:
                lo[c, k], hi[c, k] = new_lo[k], new_hi[k]
            else:
                lo[c, k], hi[c, k] = INF, -INF
        changed[m] = c
        m += 1
    return m


@njit(cache=True)
def drop_detached(lo: np.ndarray, hi: np.ndarray, region: np.ndarray, depth: float, closed: bool,
                  attached: np.ndarray, stack: np.ndarray) -> int:
    """Remove the pieces of ``region`` (consecutive columns) not connected to the sole body.

    A piece is attached when it reaches d = -depth (the body), or overlaps an
    attached piece of a neighbouring column (4-connectivity); when the region
    is not the ``closed`` whole outline, its two end columns join material
    outside it and count as attached. Breadth-first search over pieces; the
    work arrays ``attached`` (bool) and ``stack`` (int) hold R * K entries.
    Returns the number of pieces dropped.
    """
    R = region.shape[0]
    K = lo.shape[1]
    top = 0
    for r in range(R):
        c = region[r]
        for k in range(K):
            node = r * K + k
            valid = hi[c, k] > lo[c, k]
            seed = valid and (lo[c, k] <= -depth + 1e-9 or (not closed and (r == 0 or r == R - 1)))
            attached[node] = seed
            if seed:
                stack[top] = node
                top += 1
    while top > 0:
        top -= 1
        node = stack[top]
        r, k = node // K, node % K
        c = region[r]
        for step in (-1, 1):
            r2 = r + step
            if r2 < 0 or r2 >= R:
                if not closed:
                    continue
                r2 = r2 % R
            c2 = region[r2]
            for k2 in range(K):
                n2 = r2 * K + k2
                if attached[n2] or not hi[c2, k2] > lo[c2, k2]:
                    continue
                if min(hi[c, k], hi[c2, k2]) - max(lo[c, k], lo[c2, k2]) > 1e-9:
                    attached[n2] = True
                    stack[top] = n2
                    top += 1
    dropped = 0
    for r in range(R):
        c = region[r]
        w = 0
        for k in range(K):
            if hi[c, k] > lo[c, k]:
                if attached[r * K + k]:
                    lo[c, w], hi[c, w] = lo[c, k], hi[c, k]
                    w += 1
                else:
                    dropped += 1
        for k in range(w, K):
            lo[c, k], hi[c, k] = INF, -INF
    return dropped


@njit(cache=True)
def column_scores(lo: np.ndarray, hi: np.ndarray, cols: np.ndarray, w0: np.ndarray, w1: np.ndarray,
                  width: np.ndarray, band: float, depth: float, burr_out: np.ndarray,
                  burr_any: np.ndarray, deep: np.ndarray, rooted: np.ndarray) -> None:
    """Per column of ``cols``: burr left beyond the band, burr left, nominal left deeper than the band, and
    burr beyond the band still joined to the body within the column (the first interval, when it reaches
    ``-depth``) [mm²].

    Area of [a, b] in column c: w0 (b - a) + w1 (b^2 - a^2) / 2.
    """
    K = lo.shape[1]
    for ci in range(cols.shape[0]):
        c = cols[ci]
        s_out = s_any = s_deep = s_root = 0.0
        for k in range(K):
            a0, b0 = lo[c, k], hi[c, k]
            if not b0 > a0:
                break
            for which in range(3):
                if which == 0:
                    a, b = max(a0, band), min(b0, width[c])
                elif which == 1:
                    a, b = max(a0, 0.0), min(b0, width[c])
                else:
                    a, b = max(a0, -depth), min(b0, -band)
                if b > a:
                    area = w0[c] * (b - a) + w1[c] * (b * b - a * a) / 2.0
                    if which == 0:
                        s_out += area
                        if k == 0 and a0 <= -depth + 1e-9:
                            s_root = area
                    elif which == 1:
                        s_any += area
                    else:
                        s_deep += area
        burr_out[c], burr_any[c], deep[c], rooted[c] = s_out, s_any, s_deep, s_root


@njit(cache=True)
def material_area(lo: np.ndarray, hi: np.ndarray, cols: np.ndarray, w0: np.ndarray, w1: np.ndarray,
                  out: np.ndarray) -> None:
    """Material left in the columns ``cols``, summed: ``out[0]`` outside the outline (d > 0, burr),
    ``out[1]`` inside it (d < 0, nominal sole) [mm²]."""
    K = lo.shape[1]
    s_burr = s_nom = 0.0
    for ci in range(cols.shape[0]):
        c = cols[ci]
        for k in range(K):
            a0, b0 = lo[c, k], hi[c, k]
            if not b0 > a0:
                break
            a, b = max(a0, 0.0), b0
            if b > a:
                s_burr += w0[c] * (b - a) + w1[c] * (b * b - a * a) / 2.0
            a, b = a0, min(b0, 0.0)
            if b > a:
                s_nom += w0[c] * (b - a) + w1[c] * (b * b - a * a) / 2.0
    out[0], out[1] = s_burr, s_nom
