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

import copy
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

#: Heading-aided motion: 1σ of a particle's walking direction against the IMU heading (head
#: turned against the body, compass error), its random walk per √s, the sideways speed (1σ,
#: stationary) and how fast it fades, and the fastest walk backwards.
HEADING_OFFSET_RAD = math.radians(10.0)
HEADING_WALK_RAD = math.radians(3.0)
HEADING_LATERAL_MPS = 0.05
HEADING_LATERAL_TAU_S = 0.5
HEADING_BACK_MPS = 0.2
#: Standing and walking (heading-aided model): rates (per particle and second) of stopping and
#: of setting off, and the pace a particle sets off at (uniform, m/s).
STAND_RATE_HZ = 0.3
WALK_RATE_HZ = 0.2
START_PACE_MPS = (0.3, 1.2)
#: With the stand/walk detector: its belief is clipped to [this, 1 − this] before it adds to
#: the rates, so no reading, however sure, pushes only one way.
GAIT_FLOOR = 0.05
#: The wearer's own pace, learnt while the cloud clearly walks: this share of particles that
#: set off take it (± the spread), and how fast it follows (weight per walking step).
PACE_SHARE = 0.7
PACE_SIGMA_MPS = 0.1
PACE_EMA = 0.02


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
        self._w: np.ndarray | None = None  # normalised weights, while logw has not changed since
        self.delta = np.zeros(n)  # per particle: its walking direction minus the heading (rad)
        self.pace_mps: float | None = None  # the wearer's walking pace, once learnt
        self.still = np.zeros(n, dtype=bool)  # per particle: standing still (heading-aided model)
        # per particle, heading-aided model: speed along its own direction and sideways (m/s)
        self._along: np.ndarray | None = None
        self._side: np.ndarray | None = None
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
        self.delta = HEADING_OFFSET_RAD * rng.standard_normal(n)
        self.still = rng.random(n) < 0.5
        self.x[self.still, 2:] = 0.0
        self._along = self._side = None
        self.logw[:] = -math.log(n)
        self._w = None
        self.t = t
        return True

    def set_free_space(self, free_space: FreeSpace) -> bool:
        """Move to another plan of the same floor; particles now in disallowed space lose their
        weight. False (and unchanged) when none would be left."""
        ok = free_space.allowed_many(self.x[:, 0], self.x[:, 1]) & np.isfinite(self.logw)
        if not ok.any():
            return False
        self.fs = free_space
        self.logw[~ok] = -np.inf
        self._w = None
        return True

    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Weighted mean position (2,), its covariance (2, 2) and the mean velocity (2,)."""
        w = self._weights()
        m = w @ self.x
        d = self.x[:, :2] - m[:2]
        return m[:2], (d * w[:, None]).T @ d, m[2:]

    def _weights(self) -> np.ndarray:
        if self._w is not None:
            return self._w  # as the last update left them
        lw = self.logw - self.logw.max()
        w = np.exp(lw)
        return w / w.sum()

    # ---- steps -------------------------------------------------------------------------------
    def predict_to(
        self,
        t: float,
        heading_deg: float | None = None,
        gait: tuple[float, float, float] | None = None,
    ) -> None:
        """Move every particle to ``t``; particles ending in walls or off the map get no weight.

        With ``heading_deg`` (the wearer's compass bearing, from the IMU) each particle walks
        along that heading plus its own offset (head against body, compass error): its speed
        along it changes with ``accel_sigma_mps2``, its sideways speed is small and fades
        (:data:`HEADING_LATERAL_MPS`, :data:`HEADING_LATERAL_TAU_S`). Without, constant velocity
        with white acceleration in any direction.

        ``gait`` = (belief that the wearer walks 0..1, weight 0..1, rate per s) from the
        stand/walk detector conditions the standing/walking state (:meth:`_gait_rates`); None
        (no detector reading) keeps the fixed rates.
        """
        assert self.t is not None
        dt = t - self.t
        if dt <= 0.0:
            return
        x = self.x
        rng = self.rng
        if heading_deg is None:
            self._along = self._side = None
            a = self.accel * rng.standard_normal((self.n, 2))
            x[:, :2] += x[:, 2:] * dt + 0.5 * a * dt * dt
            x[:, 2:] += a * dt
            speed = np.hypot(x[:, 2], x[:, 3])
            fast = speed > _MAX_SPEED_MPS
            if fast.any():
                x[fast, 2:] *= (_MAX_SPEED_MPS / speed[fast])[:, None]
        else:
            self._walk_along(dt, heading_deg, gait)
        ok = self.fs.allowed_many(x[:, 0], x[:, 1])
        if not ok.all():
            self.logw[~ok] = -np.inf
            self._w = None
        self.t = t

    def forecast(
        self,
        t: float,
        heading_deg: float | None = None,
        gait: tuple[float, float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Where the cloud would be at ``t`` with no range since: (mean (2,), covariance (2, 2)).

        :meth:`predict_to` on a copy, with a generator of its own (seeded by ``t``): the cloud
        itself, its generator and what it learnt are left as they were, so the fixes made from
        ranges are the same with or without forecasts between them. ``None`` when every
        particle would have walked into a wall.
        """
        c = copy.copy(self)
        # the arrays a prediction changes in place are the copy's own
        c.x, c.logw, c.delta, c.still = self.x.copy(), self.logw.copy(), self.delta.copy(), self.still.copy()
        c._along = None if self._along is None else self._along.copy()
        c._side = None if self._side is None else self._side.copy()
        c.rng = np.random.default_rng(round(t * 1000.0) & 0xFFFFFFFF)
        c.predict_to(t, heading_deg, gait)
        if not np.isfinite(c.logw).any():
            return None
        m, cov, _ = c.moments()
        return m, cov

    @staticmethod
    def _gait_rates(gait: tuple[float, float, float] | None) -> tuple[float, float]:
        """(set-off rate, stop rate) per particle and second.

        Without a detector reading: :data:`WALK_RATE_HZ`, :data:`STAND_RATE_HZ`. With belief
        ``p`` that the wearer walks (clipped to [:data:`GAIT_FLOOR`, 1 − it]), weight ``w`` and
        rate ``r``, the detector *adds* to them: ``WALK_RATE_HZ + w·r·p`` and
        ``STAND_RATE_HZ + w·r·(1 − p)``. A soft prior, not a switch: the fixed rates stay, so
        the cloud keeps particles of both kinds whatever the detector says and the ranges still
        choose between them; a detector that is wrong for a second (it lags a stop by ~0.4 s, it
        reads stepping round on the spot as walking) shifts the mix, it cannot empty a state.
        Replacing the fixed rates instead (the cloud's walking share set to ``p``) was measured
        and dropped: with a perfect detector it is as good, with this one it is much worse
        (docs/positioning.md, "Standing or walking").
        """
        if gait is None:
            return WALK_RATE_HZ, STAND_RATE_HZ
        p, w, r = gait
        p = min(max(p, GAIT_FLOOR), 1.0 - GAIT_FLOOR)
        return WALK_RATE_HZ + w * r * p, STAND_RATE_HZ + w * r * (1.0 - p)

    def _walk_along(
        self, dt: float, heading_deg: float, gait: tuple[float, float, float] | None = None
    ) -> None:
        """The heading-aided step of :meth:`predict_to` (vectorised: one array op per line)."""
        x = self.x
        rng = self.rng
        n = self.n
        z = rng.standard_normal((3, n))
        u = rng.random(n)
        delta = self.delta
        delta += (HEADING_WALK_RAD * math.sqrt(dt)) * z[0]
        th = delta + math.radians(heading_deg)
        ux, uy = np.sin(th), np.cos(th)  # compass: 0 = +y, 90 = +x
        vx0, vy0 = x[:, 2].copy(), x[:, 3].copy()
        if self._along is None or self._side is None:
            # The first heading: the velocities so far, split along and across it.
            self._along = vx0 * ux + vy0 * uy
            self._side = vx0 * uy - vy0 * ux
        # A walker who turns keeps their pace: the speed is kept along the particle's own
        # direction, which turns with the heading.
        along, side = self._along, self._side
        along += (self.accel * dt) * z[1]
        np.minimum(np.maximum(along, -HEADING_BACK_MPS, out=along), _MAX_SPEED_MPS, out=along)
        fade = math.exp(-dt / HEADING_LATERAL_TAU_S)
        side *= fade
        side += (HEADING_LATERAL_MPS * math.sqrt(1.0 - fade * fade)) * z[2]
        if STAND_RATE_HZ > 0.0:
            # Standing still is a state of its own (a person waits, listens, turns on the
            # spot): a standing particle does not move at all, so standing averages ranges for
            # as long as it lasts. Particles set off and stop at random.
            walk_hz, stand_hz = self._gait_rates(gait)
            p_start = 1.0 - math.exp(-walk_hz * dt)
            p_stop = 1.0 - math.exp(-stand_hz * dt)
            still = np.where(self.still, u >= p_start, u < p_stop)
            start = self.still & ~still
            if start.any():
                k = int(start.sum())
                pace = rng.uniform(*START_PACE_MPS, k)
                if self.pace_mps is not None and PACE_SHARE > 0.0:
                    # A person sets off at their own pace: most new walkers take the one learnt.
                    own = rng.random(k) < PACE_SHARE
                    pace[own] = self.pace_mps + PACE_SIGMA_MPS * rng.standard_normal(int(own.sum()))
                along[start] = pace
                side[start] = 0.0
            self.still = still
            moving = ~still
            along *= moving
            side *= moving
        if PACE_SHARE > 0.0:
            self._learn_pace(along, still if STAND_RATE_HZ > 0.0 else None)
        vx = along * ux + side * uy
        vy = along * uy - side * ux
        half = 0.5 * dt
        x[:, 0] += half * (vx0 + vx)
        x[:, 1] += half * (vy0 + vy)
        x[:, 2] = vx
        x[:, 3] = vy

    def _learn_pace(self, along: np.ndarray, still: np.ndarray | None) -> None:
        """Follow the cloud's walking pace while it is clearly walking (slow average)."""
        w = self._weights()
        walking = w if still is None else w * ~still
        share = float(walking.sum())
        if share < 0.7:
            return
        v = float(walking @ along) / share
        if v < START_PACE_MPS[0]:
            return
        self.pace_mps = v if self.pace_mps is None else self.pace_mps + PACE_EMA * (v - self.pace_mps)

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
        xs, ys = x[:, 0], x[:, 1]
        dx = xs - ax
        dy = ys - ay
        d2 = dx * dx
        d2 += dy * dy
        d2 += (z_m - az) ** 2
        e = range_m - np.sqrt(d2)
        wall = self.fs.wall_m_many(xs, ys, anchor_id, (ax, ay))
        walled = wall > 0.0
        n_walled = int(np.count_nonzero(walled))
        # A line-of-sight particle: Gaussian (its σ is the plain range noise).
        if n_walled < self.n:
            gauss = (-0.5 / sigma_m**2) * (e * e)
            gauss -= math.log(sigma_m * math.sqrt(2.0 * math.pi))
        if n_walled:
            # Through a wall: exponentially modified Gaussian, log density
            # log λ + λ²σ²/2 − λe + log Φ((e − λσ²)/σ), with σ and λ from the wall length.
            share = np.minimum(wall * 2.0, 1.0)
            share *= wall_sigma_m
            var = share * share
            var += sigma_m**2
            sig = np.sqrt(var)
            mu = np.minimum(delay_m_per_m * wall, max(delay_max_m, _MIN_DELAY_M))
            lam = 1.0 / np.maximum(mu, _MIN_DELAY_M, out=mu)
            emg = np.log(lam)
            emg += 0.5 * lam * lam * var
            emg -= lam * e
            emg += log_ndtr((e - lam * var) / sig)
            ll = emg if n_walled == self.n else np.where(walled, emg, gauss)
        else:
            ll = gauss
        # Mixed with the uniform outlier share, in probability space (ll is bounded above by the
        # Gaussian's peak, so exp cannot overflow; an underflow leaves the outlier share).
        lik = np.exp(ll)
        lik *= 1.0 - outlier_share
        lik += outlier_share / _OUTLIER_SPAN_M
        ll = np.log(lik)
        logw = self.logw
        logw += ll
        self._w = None
        top = logw.max()
        if not math.isfinite(top):
            return False
        logw -= top
        w = np.exp(logw)
        total = float(w.sum())
        w /= total
        if _ESS_SHARE * self.n * float(w @ w) > 1.0:  # effective sample size 1/Σw² < share·n
            self._resample(w)
        else:
            self._w = w
        return True

    def inject(self, xy: tuple[float, float], sigma_m: float, share: float) -> int:
        """Replace ``share`` of the particles by new ones around ``xy`` (sensor resetting).

        For a cloud stuck where the ranges no longer are (it started from a bad fix, or it
        followed reflections into the next room): the cloud is resampled, then that share is
        drawn anew in allowed space around the other estimate, standing still; the ranges that
        follow decide between the old and the new. Returns how many were placed.
        """
        self._resample(self._weights())
        n_new = round(share * self.n)
        cand = np.asarray(xy) + sigma_m * self.rng.standard_normal((4 * n_new, 2))
        cand = cand[self.fs.allowed_many(cand[:, 0], cand[:, 1])][:n_new]
        k = len(cand)
        if k:
            idx = self.rng.choice(self.n, size=k, replace=False)
            self.x[idx, :2] = cand
            self.x[idx, 2:] = 0.0
            self.still[idx] = True
            self.delta[idx] = HEADING_OFFSET_RAD * self.rng.standard_normal(k)
            if self._along is not None and self._side is not None:
                self._along[idx] = 0.0
                self._side[idx] = 0.0
        return k

    def _resample(self, w: np.ndarray) -> None:
        """Systematic resampling, then a little jitter (kept only where it stays allowed)."""
        n = self.n
        pos = (self.rng.random() + np.arange(n)) / n
        idx = np.searchsorted(np.cumsum(w), pos)
        np.minimum(idx, n - 1, out=idx)
        x = self.x[idx]
        self.delta = self.delta[idx]
        self.still = self.still[idx]
        if self._along is not None and self._side is not None:
            self._along, self._side = self._along[idx], self._side[idx]
        j = x[:, :2] + _ROUGHEN_M * self.rng.standard_normal((n, 2))
        ok = self.fs.allowed_many(j[:, 0], j[:, 1])
        x[ok, :2] = j[ok]
        self.x = x
        self.logw = np.full(n, -math.log(n))
        self._w = np.full(n, 1.0 / n)
