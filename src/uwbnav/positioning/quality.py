"""How much to trust a position: geometric error estimates and per-range sanity checks."""

from __future__ import annotations

import math

import numpy as np

from uwbnav.records import Range

#: RX power − first-path power above which a range is probably NLOS (APS006 Part 3: < 6 dB LOS,
#: > 10 dB NLOS). Between the two the range noise is inflated gradually.
LOS_POWER_GAP_DB = 6.0
NLOS_POWER_GAP_DB = 10.0
#: Range noise multiplier for a probably-NLOS range.
NLOS_SIGMA_FACTOR = 3.0


def geometric_error_m(
    anchors_xyz: np.ndarray, p: np.ndarray, *, planar: bool, sigma_m: float, residual_rms_m: float
) -> float:
    """1σ horizontal error of a least-squares fix at ``p``: σ·HDOP, σ inflated by the residual.

    Returns ``inf`` when the geometry leaves the position undetermined.
    """
    k = 2 if planar else 3
    diff = p - anchors_xyz
    dist = np.maximum(np.linalg.norm(diff, axis=1), 1e-6)
    j = diff[:, :k] / dist[:, None]
    n = len(anchors_xyz)
    dof = n - k
    sigma = max(sigma_m, residual_rms_m * math.sqrt(n / dof)) if dof > 0 else sigma_m
    try:
        cov = np.linalg.inv(j.T @ j)
    except np.linalg.LinAlgError:
        return math.inf
    var = float(cov[0, 0] + cov[1, 1])
    return math.sqrt(var) * sigma if var >= 0 else math.inf


def weighted_error_m(anchors_xyz: np.ndarray, p: np.ndarray, sigmas_m: np.ndarray, *, planar: bool) -> float:
    """1σ horizontal error of a fix at ``p`` from ranges with per-anchor noise ``sigmas_m``.

    The weighted form of σ·HDOP: a link through a wall (larger σ) counts for less, so a fix
    that leans on such links says so. ``inf`` when the geometry leaves the position open.
    """
    k = 2 if planar else 3
    diff = p - anchors_xyz
    dist = np.maximum(np.sqrt(np.einsum("ij,ij->i", diff, diff)), 1e-6)
    j = diff[:, :k] / (dist * np.maximum(sigmas_m, 1e-6))[:, None]
    if k == 2:
        # Closed form of trace((JᵀJ)⁻¹) for 2 × 2: this runs on every filter fix.
        a = float(j[:, 0] @ j[:, 0])
        b = float(j[:, 0] @ j[:, 1])
        c = float(j[:, 1] @ j[:, 1])
        det = a * c - b * b
        if not det > 1e-12 * max(a * c, 1e-300):
            return math.inf
        var = (a + c) / det
        return math.sqrt(var) if var >= 0 else math.inf
    try:
        cov = np.linalg.inv(j.T @ j)
    except np.linalg.LinAlgError:
        return math.inf
    var = float(cov[0, 0] + cov[1, 1])
    return math.sqrt(var) if var >= 0 else math.inf


def sigma_factor(rng: Range) -> float:
    """Range-noise multiplier from the RX/first-path power gap (1 when the source gives none)."""
    if rng.rssi_dbm is None or rng.fp_power_dbm is None:
        return 1.0
    gap = rng.rssi_dbm - rng.fp_power_dbm
    if not math.isfinite(gap) or gap <= LOS_POWER_GAP_DB:
        return 1.0
    if gap >= NLOS_POWER_GAP_DB:
        return NLOS_SIGMA_FACTOR
    w = (gap - LOS_POWER_GAP_DB) / (NLOS_POWER_GAP_DB - LOS_POWER_GAP_DB)
    return 1.0 + w * (NLOS_SIGMA_FACTOR - 1.0)
