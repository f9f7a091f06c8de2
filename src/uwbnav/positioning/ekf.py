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
    ) -> None:
        self.planar = planar
        self.k = 2 if planar else 3
        self.dim = 2 * self.k + 1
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
    ) -> None:
        """Start at ``xyz`` with the given uncertainties (velocity unknown, walking pace)."""
        k = self.k
        x = np.zeros((self.dim, 1))
        x[:k, 0] = xyz[:k]
        x[-1, 0] = offset_m
        p = np.zeros((self.dim, self.dim))
        p[:k, :k] = self._eye * pos_sigma_m**2
        p[k : 2 * k, k : 2 * k] = self._eye * vel_sigma_mps**2
        p[-1, -1] = offset_sigma_m**2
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
        return float(self.kf.x[-1, 0])

    @property
    def horizontal_sigma_m(self) -> float:
        """1σ horizontal position error from the covariance: sqrt(Pxx + Pyy)."""
        p = self.kf.P
        return math.sqrt(max(0.0, float(p[0, 0] + p[1, 1])))

    # ---- filter steps ------------------------------------------------------------------------
    def predict_to(self, t: float) -> None:
        """Propagate the state to time ``t`` (no-op for a range stamped at the same time)."""
        assert self.t is not None
        dt = t - self.t
        if dt <= 0.0:
            return
        k = self.k
        f = np.eye(self.dim)
        f[:k, k : 2 * k] = self._eye * dt
        q = np.zeros((self.dim, self.dim))
        # Discretised white-noise acceleration, per axis.
        q[:k, :k] = self._eye * (dt**3 / 3.0) * self.accel_var
        q[:k, k : 2 * k] = q[k : 2 * k, :k] = self._eye * (dt**2 / 2.0) * self.accel_var
        q[k : 2 * k, k : 2 * k] = self._eye * dt * self.accel_var
        q[-1, -1] = dt * self.offset_walk_var
        self.kf.F = f
        self.kf.Q = q
        self.kf.predict()
        self.t = t

    def _hx(self, x: np.ndarray) -> np.ndarray:
        return np.array([[np.linalg.norm(self._pos(x) - self._anchor) + x[-1, 0]]])

    def _pos(self, x: np.ndarray) -> np.ndarray:
        if self.planar:
            return np.array([x[0, 0], x[1, 0], self.z_m])
        return x[:3, 0]

    def _jac(self, x: np.ndarray) -> np.ndarray:
        diff = self._pos(x) - self._anchor
        dist = max(float(np.linalg.norm(diff)), 1e-6)
        h = np.zeros((1, self.dim))
        h[0, : self.k] = diff[: self.k] / dist
        h[0, -1] = 1.0
        return h

    def innovation(self, anchor_xyz: np.ndarray, range_m: float, range_var: float) -> tuple[float, float]:
        """(innovation, its variance) a range would have, without applying it."""
        self._anchor = np.asarray(anchor_xyz, dtype=float)
        h = self._jac(self.kf.x)
        s = float((h @ self.kf.P @ h.T)[0, 0]) + range_var
        return range_m - float(self._hx(self.kf.x)[0, 0]), s

    def update(self, anchor_xyz: np.ndarray, range_m: float, range_var: float) -> None:
        """Apply one range measurement."""
        self._anchor = np.asarray(anchor_xyz, dtype=float)
        self.kf.update(np.array([range_m]), self._jac, self._hx, R=np.array([[range_var]]))
