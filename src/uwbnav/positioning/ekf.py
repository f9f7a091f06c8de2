"""Range-by-range extended Kalman filter (filterpy ``ExtendedKalmanFilter``).

State ``[x, y, (z,) vx, vy, (vz,) b]``: a constant-velocity walker plus ``b``, the range offset
common to all anchors (antenna delay; it drifts slowly with temperature, so a random walk).
In planar mode z is not a state but the configured tag height. Every range is its own scalar
measurement ``d = |p − a| + b``, so it does not matter that ranges arrive one anchor at a time
or that an anchor is missing for seconds.

Innovation gating: a range whose normalised innovation exceeds ``gate_sigma`` is not applied
(NLOS ranges read long; a body in the path adds up to ~1 m). Gating and re-initialisation
policy (after a gap or a jump) live in :class:`~uwbnav.positioning.positioner.Positioner`;
this class is the bare filter.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

#: velocity 1σ (m/s) of a track re-seated at a standing wearer (:meth:`RangeEKF.move_to`)
RESEAT_VEL_SIGMA_MPS = 0.3


class RangeEKF:
    """The filter core. Times in seconds, positions in metres.

    :param planar: solve x, y only, z fixed at ``z_m``.
    :param accel_sigma_mps2: white-noise acceleration (1σ) of the constant-velocity model.
    :param offset_walk_m: random walk of the common offset, metres per √s.
    """

    def __init__(
        self,
        *,
        planar: bool,
        z_m: float,
        range_sigma_m: float,
        accel_sigma_mps2: float,
        offset_walk_m: float,
        anchor_ids: tuple[str, ...] = (),
    ) -> None:
        self.planar = planar
        self.k = 2 if planar else 3
        #: index of the common offset b; each anchor of ``anchor_ids`` has its own offset after it
        self.ib = 2 * self.k
        self._ic = {a: self.ib + 1 + i for i, a in enumerate(anchor_ids)}
        self.dim = 2 * self.k + 1 + len(anchor_ids)
        self.z_m = z_m
        self.range_var = range_sigma_m**2
        self.accel_var = accel_sigma_mps2**2
        self.offset_walk_var = offset_walk_m**2
        self.kf = ExtendedKalmanFilter(dim_x=self.dim, dim_z=1)
        self.t: float | None = None
        self._anchor = np.zeros(3)
        self._eye = np.eye(self.k)

    # ---- state -------------------------------------------------------------------------------
    def init(
        self,
        t: float,
        xyz: np.ndarray,
        pos_sigma_m: float,
        offset_m: float,
        offset_sigma_m: float,
        vel_sigma_mps: float = 0.7,
        anchor_offsets: dict[str, tuple[float, float]] | None = None,
    ) -> None:
        """Start at ``xyz`` with the given uncertainties (velocity unknown, walking pace).

        ``anchor_offsets``: per anchor of ``anchor_ids`` (mean, 1σ) of its own offset.
        """
        k = self.k
        x = np.zeros((self.dim, 1))
        x[:k, 0] = xyz[:k]
        x[self.ib, 0] = offset_m
        p = np.zeros((self.dim, self.dim))
        p[:k, :k] = self._eye * pos_sigma_m**2
        p[k : 2 * k, k : 2 * k] = self._eye * vel_sigma_mps**2
        p[self.ib, self.ib] = offset_sigma_m**2
        for a, i in self._ic.items():
            mean, sigma = (anchor_offsets or {}).get(a, (0.0, 0.0))
            x[i, 0] = mean
            p[i, i] = sigma**2
        self.kf.x = x
        self.kf.P = p
        self.kf.R = np.array([[self.range_var]])
        self.t = t

    @property
    def position(self) -> np.ndarray:
        """Current estimate (3,), z from the state or the fixed tag height."""
        x = self.kf.x[:, 0]
        z = self.z_m if self.planar else float(x[2])
        return np.array([x[0], x[1], z])

    @property
    def velocity(self) -> np.ndarray:
        """Current velocity estimate (k,)."""
        return self.kf.x[self.k : 2 * self.k, 0].copy()

    @property
    def offset_m(self) -> float:
        """Estimated common range offset."""
        return float(self.kf.x[self.ib, 0])

    @property
    def offset_sigma_m(self) -> float:
        """1σ of the common offset."""
        return math.sqrt(max(float(self.kf.P[self.ib, self.ib]), 0.0))

    def anchor_offset_m(self, anchor_id: str) -> float:
        """Estimated offset of one anchor on top of the common one (0 when it has none)."""
        i = self._ic.get(anchor_id)
        return 0.0 if i is None else float(self.kf.x[i, 0])

    def anchor_offsets(self) -> dict[str, tuple[float, float]]:
        """(mean, 1σ) of every anchor's own offset."""
        x, p = self.kf.x, self.kf.P
        return {a: (float(x[i, 0]), math.sqrt(max(float(p[i, i]), 0.0))) for a, i in self._ic.items()}

    def move_to(self, xy: tuple[float, float], sigma_m: float) -> None:
        """Re-seat the horizontal position at ``xy`` (1σ ``sigma_m``), standing; offsets kept.

        The velocity restarts at zero with :data:`RESEAT_VEL_SIGMA_MPS`: a re-seat happens to a
        wearer the cloud holds still, so a walking pace's uncertainty would let the next
        through-wall range pull the track away again.
        """
        x, p = self.kf.x, self.kf.P
        k = self.k
        x[0, 0], x[1, 0] = xy
        x[k : 2 * k, 0] = 0.0
        for i in (0, 1, k, k + 1):
            p[i, :] = 0.0
            p[:, i] = 0.0
        p[0, 0] = p[1, 1] = sigma_m**2
        p[k, k] = p[k + 1, k + 1] = RESEAT_VEL_SIGMA_MPS**2

    @property
    def horizontal_sigma_m(self) -> float:
        """1σ horizontal position error from the covariance: sqrt(Pxx + Pyy)."""
        p = self.kf.P
        return math.sqrt(max(0.0, float(p[0, 0] + p[1, 1])))

    # ---- filter steps ------------------------------------------------------------------------
    def predict_to(self, t: float) -> None:
        """Propagate the state to time ``t`` (no-op for a range stamped at the same time).

        Written out by hand (x ← F x, P ← F P Fᵀ + Q for the constant-velocity F): the
        general matrix products of filterpy's ``predict`` cost more than the whole filter step.
        """
        assert self.t is not None
        dt = t - self.t
        if dt <= 0.0:
            return
        k = self.k
        x, p = self.kf.x, self.kf.P
        x[:k, 0] += dt * x[k : 2 * k, 0]
        p[:k, :] += dt * p[k : 2 * k, :]  # F P
        p[:, :k] += dt * p[:, k : 2 * k]  # (F P) Fᵀ
        # Discretised white-noise acceleration, per axis, and the offset's random walk.
        q = self.accel_var
        for i in range(k):
            j = k + i
            p[i, i] += (dt**3 / 3.0) * q
            p[i, j] += (dt**2 / 2.0) * q
            p[j, i] += (dt**2 / 2.0) * q
            p[j, j] += dt * q
        p[self.ib, self.ib] += dt * self.offset_walk_var
        self.t = t

    def _h(self, anchor_xyz: np.ndarray, anchor_id: str | None = None) -> tuple[np.ndarray, float]:
        """Measurement row (dim,) and predicted range at the current state.

        With ``anchor_id`` (and that anchor's own offset in the state) the range includes it.
        """
        x = self.kf.x[:, 0]
        ax, ay, az = float(anchor_xyz[0]), float(anchor_xyz[1]), float(anchor_xyz[2])
        dx, dy = float(x[0]) - ax, float(x[1]) - ay
        dz = (self.z_m if self.planar else float(x[2])) - az
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        d = max(dist, 1e-6)
        h = np.zeros(self.dim)
        h[0], h[1] = dx / d, dy / d
        if not self.planar:
            h[2] = dz / d
        h[self.ib] = 1.0
        pred = dist + float(x[self.ib])
        i = self._ic.get(anchor_id) if anchor_id is not None else None
        if i is not None:
            h[i] = 1.0
            pred += float(x[i])
        return h, pred

    def innovation(
        self, anchor_xyz: np.ndarray, range_m: float, range_var: float, anchor_id: str | None = None
    ) -> tuple[float, float]:
        """(innovation, its variance) a range would have, without applying it."""
        h, pred = self._h(anchor_xyz, anchor_id)
        s = float(h @ self.kf.P @ h) + range_var
        return range_m - pred, s

    def update(
        self, anchor_xyz: np.ndarray, range_m: float, range_var: float, anchor_id: str | None = None
    ) -> None:
        """Apply one range measurement (scalar EKF update, Joseph form as filterpy's)."""
        h, pred = self._h(anchor_xyz, anchor_id)
        p = self.kf.P
        ph = p @ h
        s = float(h @ ph) + range_var
        gain = ph / s
        self.kf.x[:, 0] += gain * (range_m - pred)
        a = p - np.outer(gain, ph)  # (I − K H) P
        self.kf.P = a - np.outer(a @ h, gain) + range_var * np.outer(gain, gain)
