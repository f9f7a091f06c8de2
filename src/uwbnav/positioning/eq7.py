"""The paper's eq. 7: linear least squares on cyclic differences of the range equations.

For anchors 1..N with ranges d_i, subtracting equation (k) from (k+1), cyclically ((2)−(1),
(3)−(2), …, (1)−(N)), gives the linear system 2AX = B of eqs. (5)–(6) with rows

    A_k = X_k − X_{k+1},   B_k = d_{k+1}² − |X_{k+1}|² − d_k² + |X_k|²

and eq. 7, X = ½ (AᵀA)⁻¹ AᵀB. We solve the same least-squares problem with an SVD
(``numpy.linalg.lstsq``) instead of forming (AᵀA)⁻¹, which squares the condition number.

The cyclic rows always sum to zero, so A has rank ≤ N−1: three anchors never give z, and
anchors mounted at one height (the usual case: walls or a ceiling) leave AᵀA singular in z.
Then the system is solved in 2-D: with a known tag height z_t each equation becomes
(x−x_i)² + (y−y_i)² = d_i² − (z_t − z_i)², which has exactly the same cyclic form in (x, y).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from uwbnav.errors import AnchorError
from uwbnav.positioning.anchors import COPLANAR_TOL_M, Anchor, anchor_array
from uwbnav.positioning.solution import Solution

#: Smallest/largest singular value of A below which the z direction counts as unobservable.
#: With the LIAS hall's anchors (2 mm height spread over 7 m) the ratio is ~3e-4; anchors
#: spread 1.5 m in height over a 3 m room give ~0.3.
Z_CONDITION_MIN = 0.05


def _select(anchors: Sequence[Anchor], ranges_m: Mapping[str, float] | Sequence[float]):
    if isinstance(ranges_m, Mapping):
        used = [a for a in anchors if a.id in ranges_m and math.isfinite(float(ranges_m[a.id]))]
        d = np.array([float(ranges_m[a.id]) for a in used])
    else:
        if len(ranges_m) != len(anchors):
            raise AnchorError(f"{len(ranges_m)} ranges given for {len(anchors)} anchors")
        pairs = [(a, float(r)) for a, r in zip(anchors, ranges_m, strict=True) if math.isfinite(float(r))]
        used = [a for a, _ in pairs]
        d = np.array([r for _, r in pairs])
    if len(used) < 3:
        raise AnchorError(f"eq. 7 needs ranges to at least 3 anchors, got {len(used)}")
    return used, d


def cyclic_system(xyz: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6) for anchor positions ``xyz`` (N, k) and squared ranges ``d2`` (N,): (A, B) of 2AX = B."""
    nxt = np.roll(np.arange(len(d2)), -1)
    a = xyz - xyz[nxt]
    sq = np.einsum("ij,ij->i", xyz, xyz)
    b = d2[nxt] - sq[nxt] - d2 + sq
    return a, b


def needs_planar(anchors: Sequence[Anchor]) -> bool:
    """True when eq. 7 cannot resolve z for these anchors (three anchors, or all at about one height)."""
    if len(anchors) < 4:
        return True
    xyz = anchor_array(anchors)
    if float(np.ptp(xyz[:, 2])) < COPLANAR_TOL_M:
        return True
    a, _ = cyclic_system(xyz, np.zeros(len(anchors)))
    sv = np.linalg.svd(a, compute_uv=False)
    return bool(sv[-1] < Z_CONDITION_MIN * sv[0])


def residual_rms(anchors_xyz: np.ndarray, d: np.ndarray, p: np.ndarray) -> float:
    """RMS of |p − a_i| − d_i."""
    r = np.linalg.norm(anchors_xyz - p, axis=1) - d
    return float(np.sqrt(np.mean(r**2)))


def solve_eq7(
    anchors: Sequence[Anchor],
    ranges_m: Mapping[str, float] | Sequence[float],
    *,
    tag_height_m: float | None = None,
    planar: bool | None = None,
) -> Solution:
    """Position from ranges by the paper's eq. 7 (3-D when the anchors allow, else 2-D).

    :param anchors: the anchors, in the order whose cyclic differences eq. 5 takes.
    :param ranges_m: anchor id → range (anchors without one are left out) or one range per anchor.
    :param tag_height_m: the tag's z for the 2-D solve; when ``None`` and the anchors are
        coplanar, z is estimated below the anchor plane from the ranges (noted in the result).
    :param planar: force (True) or forbid (False) the 2-D solve; ``None`` decides from geometry.
    :raises AnchorError: fewer than three usable ranges, or anchors on one line.
    """
    used, d = _select(anchors, ranges_m)
    xyz = anchor_array(used)
    go_2d = needs_planar(used) if planar is None else planar
    note = ""
    if not go_2d:
        a, b = cyclic_system(xyz, d**2)
        p, *_ = np.linalg.lstsq(2.0 * a, b, rcond=None)
        return Solution(*map(float, p), tuple(x.id for x in used), residual_rms(xyz, d, p), planar=False)
    z_t = tag_height_m if tag_height_m is not None else float(xyz[:, 2].mean())
    rho2 = d**2 - (z_t - xyz[:, 2]) ** 2
    a, b = cyclic_system(xyz[:, :2], rho2)
    sv = np.linalg.svd(a, compute_uv=False)
    if sv[-1] < 1e-6 * max(sv[0], 1e-12):
        raise AnchorError("eq. 7: the anchors with ranges lie on one line; no 2-D fix")
    pxy, *_ = np.linalg.lstsq(2.0 * a, b, rcond=None)
    if tag_height_m is None:
        # Coplanar anchors: eq. 7 in (x, y) needs no height (the z terms cancel); recover the
        # height below the plane, where a worn tag is.
        horiz2 = np.sum((xyz[:, :2] - pxy) ** 2, axis=1)
        dz = math.sqrt(max(0.0, float(np.mean(d**2 - horiz2))))
        z_t = float(xyz[:, 2].mean()) - dz
        note = "tag height not configured: z estimated below the anchor plane"
    p = np.array([pxy[0], pxy[1], z_t])
    return Solution(
        float(p[0]),
        float(p[1]),
        float(p[2]),
        tuple(x.id for x in used),
        residual_rms(xyz, d, p),
        True,
        note=note,
    )
