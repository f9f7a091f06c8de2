"""Robust fix: nonlinear least squares on the ranges, seeded by eq. 7, with NLOS rejection.

Model: ``d_i = |p − a_i| + b + e_i`` where ``b`` is a range offset common to all anchors (the
DW1000 antenna-delay error makes real ranges read long together, by 10–27 cm on the LIAS
recordings) and ``e_i`` is noise. ``b`` is estimated with a Gaussian prior (``offset_prior_m``,
``offset_sigma_m``): where the geometry pins it down (tag inside the anchors) the data wins;
where it does not (tag outside a small anchor cluster) the prior keeps it from absorbing the
position. Gauss–Newton, a handful of iterations from the eq. 7 seed.

Non-line-of-sight ranges read long (a body or a table in the path times a reflection). With
four or more anchors every leave-one-out subset is solved (with the offset fixed at its prior,
so the subset stays over-determined) and an anchor is rejected when its range exceeds what the
others predict by more than ``gate_m`` while the others agree among themselves. With three
anchors no outlier can be identified; a large residual then only marks the fix degraded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from uwbnav.errors import AnchorError
from uwbnav.positioning.anchors import Anchor, anchor_array
from uwbnav.positioning.eq7 import needs_planar, solve_eq7
from uwbnav.positioning.solution import Solution

_ITERATIONS = 8
_STEP_TOL_M = 1e-4
_MAX_STEP_M = 2.0


def gauss_newton(
    xyz: np.ndarray,
    d: np.ndarray,
    seed: np.ndarray,
    *,
    planar: bool,
    offset_prior_m: float,
    offset_sigma_m: float | None,
    sigma_m: float,
) -> tuple[np.ndarray, float, np.ndarray]:
    """Solve for p (3,) and the common offset b; returns (p, b, covariance of the unknowns).

    ``offset_sigma_m=None`` fixes b at ``offset_prior_m``. In ``planar`` mode z stays at
    ``seed[2]``. The covariance is for unknowns (x, y[, z][, b]) with range noise ``sigma_m``.
    """
    p = seed.astype(float).copy()
    b = offset_prior_m
    k = 2 if planar else 3
    # A zero prior width (offset_prior_sigma_m = 0 is a valid setting) means b is known.
    est_b = offset_sigma_m is not None and offset_sigma_m > 0.0
    n_unk = k + (1 if est_b else 0)
    w_prior = (sigma_m / offset_sigma_m) ** 2 if est_b and offset_sigma_m else 0.0
    jtj = np.eye(n_unk)
    for _ in range(_ITERATIONS):
        diff = p - xyz
        dist = np.linalg.norm(diff, axis=1)
        dist = np.maximum(dist, 1e-6)
        r = d - (dist + b)  # measured minus predicted
        j = diff[:, :k] / dist[:, None]
        if est_b:
            j = np.hstack([j, np.ones((len(d), 1))])
        jtj = j.T @ j
        jtr = j.T @ r
        if est_b:
            jtj[-1, -1] += w_prior
            jtr[-1] += w_prior * (offset_prior_m - b)
        try:
            step = np.linalg.solve(jtj, jtr)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(step)):
            break
        # Trust region: far outside a small anchor cluster the linearisation is poor and an
        # unbounded step can run away; a capped step still converges from any sane seed.
        norm = float(np.linalg.norm(step[:k]))
        if norm > _MAX_STEP_M:
            step = step * (_MAX_STEP_M / norm)
        p[:k] += step[:k]
        if est_b:
            b += float(step[-1])
        if float(np.max(np.abs(step))) < _STEP_TOL_M:
            break
    try:
        cov = np.linalg.inv(jtj) * sigma_m**2
    except np.linalg.LinAlgError:
        cov = np.full((n_unk, n_unk), np.inf)
    return p, b, cov


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if len(x) else 0.0


def solve_robust(
    anchors: Sequence[Anchor],
    ranges_m: Mapping[str, float],
    *,
    tag_height_m: float | None = None,
    sigma_m: float = 0.08,
    gate_m: float = 0.5,
    offset_prior_m: float = 0.0,
    offset_sigma_m: float | None = 0.2,
    seed_xyz: Sequence[float] | None = None,
) -> Solution:
    """The robust fix from one epoch of ranges (anchor id → range, metres).

    :param sigma_m: range noise (1σ) for the error estimate and the prior weighting.
    :param gate_m: a range this much longer than the other anchors predict is rejected as NLOS.
    :param offset_prior_m: expected common range offset (0 once calibrated).
    :param offset_sigma_m: prior 1σ of the common offset; ``None`` disables its estimation.
    :param seed_xyz: start point (e.g. the last fix); eq. 7 seeds otherwise.
    :raises AnchorError: fewer than three usable ranges, or anchors on one line.
    """
    used = [a for a in anchors if a.id in ranges_m and math.isfinite(float(ranges_m[a.id]))]
    if len(used) < 3:
        raise AnchorError(f"a fix needs ranges to at least 3 anchors, got {len(used)}")
    planar = needs_planar(used) or tag_height_m is not None
    xyz = anchor_array(used)
    d = np.array([float(ranges_m[a.id]) for a in used])
    notes: list[str] = []
    if seed_xyz is not None:
        seed = np.array(seed_xyz, dtype=float)
        if tag_height_m is not None:
            seed[2] = tag_height_m
    else:
        s0 = solve_eq7(
            used,
            {a.id: float(r) - offset_prior_m for a, r in zip(used, d, strict=True)},
            tag_height_m=tag_height_m,
            planar=planar,
        )
        seed = s0.xyz
        if s0.note:
            notes.append(s0.note)
    # Too few anchors for the offset to be separable from the position: keep it at the prior.
    k = 2 if planar else 3
    est_sigma = offset_sigma_m if len(used) >= k + 2 else None
    p, b, cov = gauss_newton(
        xyz, d, seed, planar=planar, offset_prior_m=offset_prior_m, offset_sigma_m=est_sigma, sigma_m=sigma_m
    )
    res = d - (np.linalg.norm(p - xyz, axis=1) + b)
    keep = np.ones(len(used), dtype=bool)
    ambiguous = False
    if len(used) >= 4 and float(np.max(np.abs(res))) > gate_m / 2:
        # (inner residual, excluded index, subset solution, excess range of the excluded anchor)
        cands: list[tuple[float, int, np.ndarray, float]] = []
        for i in range(len(used)):
            m = np.arange(len(used)) != i
            ps, _, _ = gauss_newton(
                xyz[m],
                d[m],
                p,
                planar=planar,
                offset_prior_m=offset_prior_m,
                offset_sigma_m=None,
                sigma_m=sigma_m,
            )
            pred = np.linalg.norm(ps - xyz, axis=1) + offset_prior_m
            cands.append((_rms(d[m] - pred[m]), i, ps, float(d[i] - pred[i])))
        # An outlier is named when the others agree among themselves and it reads long.
        good = sorted((c for c in cands if c[3] > gate_m and c[0] < gate_m / 2), key=lambda c: c[0])
        if good:
            best = good[0]
            # Another subset that also explains the ranges but puts the tag elsewhere: a tag on
            # the diagonal of a square can absorb one long range by sliding along it. Say so.
            ambiguous = any(float(np.linalg.norm(c[2][:2] - best[2][:2])) > gate_m for c in good[1:])
            keep[best[1]] = False
            notes.append(f"anchor {used[best[1]].id} rejected as NLOS (+{best[3]:.2f} m)")
            if ambiguous:
                notes.append("ambiguous: another anchor could be the NLOS one")
            est_sigma = offset_sigma_m if int(keep.sum()) >= k + 2 else None
            p, b, cov = gauss_newton(
                xyz[keep],
                d[keep],
                best[2],
                planar=planar,
                offset_prior_m=offset_prior_m,
                offset_sigma_m=est_sigma,
                sigma_m=sigma_m,
            )
            res = d[keep] - (np.linalg.norm(p - xyz[keep], axis=1) + b)
    n, n_unk = int(keep.sum()), cov.shape[0]
    rms = _rms(res)
    # Inflate the geometric covariance when the ranges disagree more than the noise model says.
    dof = n - n_unk + (1 if est_sigma is not None else 0)
    scale = max(1.0, (rms * math.sqrt(n / dof) / sigma_m) ** 2) if dof > 0 else 1.0
    err = math.sqrt(max(0.0, float(cov[0, 0] + cov[1, 1]) * scale))
    return Solution(
        float(p[0]),
        float(p[1]),
        float(p[2]),
        tuple(a.id for a, k_ in zip(used, keep, strict=True) if k_),
        rms,
        planar,
        error_m=err,
        offset_m=float(b),
        rejected=tuple(a.id for a, k_ in zip(used, keep, strict=True) if not k_),
        note="; ".join(notes),
        ambiguous=ambiguous,
    )
