"""A particle filter over the free space of a floor plan, with a skewed through-wall likelihood.

Why (issue 13): in a building whose anchors sit at corridor crossings, every line-of-sight
anchor of a corridor is on its centre line, so the across-corridor position comes from ranges
through walls. Such a range reads long by a positive, heavy-tailed amount (a delayed or lost
first path), and occasionally by metres (a reflection). A Gaussian filter can only de-bias and
widen it, and projecting its mean onto free space holds a single hypothesis. Here

* particles live in allowed space only (a particle that moves into a wall or off the map dies),
  so the corridor's own walls bound the across-corridor spread;
* a range through ``w`` metres of wall (per particle, from :meth:`FreeSpace.wall_m_many`) has an
  exponentially modified Gaussian likelihood: Gaussian noise plus an exponential delay of mean
  ``min(wall_bias_m_per_m · w, wall_bias_max_m)``; a reading much longer than predicted then
  costs little, one shorter than predicted costs a lot (the lower envelope carries the
  information, as it should);
* every range also has a small uniform outlier share, so one reflection cannot kill the cloud.

The filter is a helper of :class:`~uwbnav.positioning.positioner.Positioner`: the EKF keeps the
common range offset, the gating statistics, restarts and the valid flag; after every range the
cloud's mean and covariance replace the EKF's position (docs/positioning.md, "Particle filter").
Pure numpy, vectorised: one range update is a few array operations over ``n`` particles.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import log_ndtr

from uwbnav.positioning.mapfit import FreeSpace

#: Fastest a walking person moves, m/s (particle velocities are clipped to it).
_MAX_SPEED_MPS = 1.8
#: Position jitter after resampling (m): keeps copies of one particle from staying identical.
_ROUGHEN_M = 0.02
#: A resample when the effective sample size drops below this share of the particles.
_ESS_SHARE = 0.5
#: Range span of the uniform outlier component (a reflection adds 0.5–3 m).
_OUTLIER_SPAN_M = 4.0
#: Shortest exponential delay mean used for a wall link (m): keeps the likelihood finite.
_MIN_DELAY_M = 0.02


class MapParticleFilter:
    """Position/velocity particles ``[x, y, vx, vy]`` in allowed space of one floor plan.

    :param free_space: the floor plan.
    :param n: number of particles.
    :param accel_sigma_mps2: white-noise acceleration of each particle's constant-velocity model.
    :param rng: random generator (seeded by the caller for reproducible runs).
    """

    def __init__(
        self,
        free_space: FreeSpace,
        *,
        n: int,
        accel_sigma_mps2: float,
        rng: np.random.Generator,
    ) -> None:
        self.fs = free_space
        self.n = n
        self.accel = accel_sigma_mps2
        self.rng = rng
        self.x = np.zeros((n, 4))
        self.logw = np.full(n, -math.log(n))
        self.t: float | None = None

    # ---- state -------------------------------------------------------------------------------
    def init(self, t: float, xy: tuple[float, float], sigma_m: float, vel_sigma_mps: float = 0.5) -> bool:
        """Scatter the particles around ``xy`` (1σ ``sigma_m``) in allowed space; False if none fit."""
        rng = self.rng
        n = self.n
        pts = np.empty((0, 2))
        for spread in (sigma_m, 2.0 * sigma_m, 4.0 * sigma_m):
            cand = np.asarray(xy) + spread * rng.standard_normal((4 * n, 2))
            ok = self.fs.allowed_many(cand[:, 0], cand[:, 1])
            pts = np.vstack([pts, cand[ok]])
            if len(pts) >= n:
                break
        if len(pts) == 0:
            return False
        if len(pts) < n:
            pts = pts[rng.integers(len(pts), size=n)]
        self.x[:, :2] = pts[:n]
        self.x[:, 2:] = vel_sigma_mps * rng.standard_normal((n, 2))
        self.logw[:] = -math.log(n)
        self.t = t
        return True

    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Weighted mean position (2,), its covariance (2, 2) and the mean velocity (2,)."""
        w = self._weights()
        m = w @ self.x
        d = self.x[:, :2] - m[:2]
        return m[:2], (d * w[:, None]).T @ d, m[2:]

    def _weights(self) -> np.ndarray:
        lw = self.logw - self.logw.max()
        w = np.exp(lw)
        return w / w.sum()

    # ---- steps -------------------------------------------------------------------------------
    def predict_to(self, t: float) -> None:
        """Move every particle to ``t``; particles ending in walls or off the map get no weight."""
        assert self.t is not None
        dt = t - self.t
        if dt <= 0.0:
            return
        x = self.x
        a = self.accel * self.rng.standard_normal((self.n, 2))
        x[:, :2] += x[:, 2:] * dt + 0.5 * a * dt * dt
        x[:, 2:] += a * dt
        speed = np.hypot(x[:, 2], x[:, 3])
        fast = speed > _MAX_SPEED_MPS
        if fast.any():
            x[fast, 2:] *= (_MAX_SPEED_MPS / speed[fast])[:, None]
        ok = self.fs.allowed_many(x[:, 0], x[:, 1])
        self.logw[~ok] = -np.inf
        self.t = t

    def update(
        self,
        anchor_id: str,
        anchor_xyz: np.ndarray,
        z_m: float,
        range_m: float,
        *,
        sigma_m: float,
        wall_sigma_m: float,
        delay_m_per_m: float,
        delay_max_m: float,
        outlier_share: float,
    ) -> bool:
        """Weigh the particles by one range (already corrected for the common offset).

        ``sigma_m``: Gaussian noise of a line-of-sight range; a wall link adds ``wall_sigma_m``
        (in proportion to its wall up to 0.5 m) and an exponential delay of mean
        ``min(delay_m_per_m · wall, delay_max_m)``. Returns False when no particle is left (the
        caller restarts the cloud).
        """
        x = self.x
        ax, ay, az = float(anchor_xyz[0]), float(anchor_xyz[1]), float(anchor_xyz[2])
        d = np.sqrt((x[:, 0] - ax) ** 2 + (x[:, 1] - ay) ** 2 + (z_m - az) ** 2)
        e = range_m - d
        wall = self.fs.wall_m_many(x[:, 0], x[:, 1], anchor_id, (ax, ay))
        share = np.minimum(wall / 0.5, 1.0)
        sig = np.sqrt(sigma_m**2 + (wall_sigma_m * share) ** 2)
        mu = np.maximum(np.minimum(delay_m_per_m * wall, delay_max_m), _MIN_DELAY_M)
        # Exponentially modified Gaussian, log density: log λ + λ²σ²/2 − λe + log Φ((e − λσ²)/σ).
        lam = 1.0 / mu
        emg = np.log(lam) + 0.5 * (lam * sig) ** 2 - lam * e + log_ndtr((e - lam * sig * sig) / sig)
        gauss = -0.5 * (e / sig) ** 2 - np.log(sig * math.sqrt(2.0 * math.pi))
        ll = np.where(wall > 0.0, emg, gauss)
        ll = np.logaddexp(ll + math.log1p(-outlier_share), math.log(outlier_share / _OUTLIER_SPAN_M))
        self.logw += ll
        top = self.logw.max()
        if not math.isfinite(top):
            return False
        self.logw -= top
        w = np.exp(self.logw)
        w /= w.sum()
        if 1.0 / float(w @ w) < _ESS_SHARE * self.n:
            self._resample(w)
        return True

    def _resample(self, w: np.ndarray) -> None:
        """Systematic resampling, then a little jitter (kept only where it stays allowed)."""
        n = self.n
        pos = (self.rng.random() + np.arange(n)) / n
        idx = np.searchsorted(np.cumsum(w), pos)
        np.minimum(idx, n - 1, out=idx)
        x = self.x[idx]
        j = x[:, :2] + _ROUGHEN_M * self.rng.standard_normal((n, 2))
        ok = self.fs.allowed_many(j[:, 0], j[:, 1])
        x[ok, :2] = j[ok]
        self.x = x
        self.logw = np.full(n, -math.log(n))
