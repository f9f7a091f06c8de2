"""Simulated BNO055 heading: the true head bearing plus noise and slow drift, in the sensor's frame.

The daemon adds the config's ``heading_offset_deg`` to the raw yaw to get a map bearing
(docs/formats.md), so the simulated sensor reports ``true − offset (+ errors)``: the daemon's
offset maps it back. Errors: white noise ``sigma_deg`` per sample, plus a drift that is a slow
random walk (``drift_deg_per_sqrt_s``) bounded to ``drift_max_deg``: the magnetometer-fused NDOF
heading wanders by a few degrees indoors near steel furniture but does not run away.
The calibration tuple reports a fully calibrated sensor (3, 3, 3, 3).

Not modelled: magnetic disturbances tied to places, gyro saturation, the BNO055's own
re-calibration jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwbnav.frames import wrap360
from uwbnav.records import Heading
from uwbnav.tunables import tunable


@dataclass(frozen=True)
class ImuParams:
    """Heading error model."""

    sigma_deg: float = tunable(1.5, "deg", 0.0, 30.0, "white noise of one NDOF heading sample")
    drift_deg_per_sqrt_s: float = tunable(
        0.3, "deg/sqrt(s)", 0.0, 10.0, "random-walk drift of the fused heading"
    )
    drift_max_deg: float = tunable(
        5.0, "deg", 0.0, 90.0, "the drift stays within ± this (magnetometer fusion)"
    )
    rate_hz: float = tunable(20.0, "Hz", 1.0, 100.0, "heading samples per second the driver reports")


class Imu:
    """Heading samples from the true body bearing."""

    def __init__(
        self, params: ImuParams, rng: np.random.Generator, *, heading_offset_deg: float = 0.0, t0: float = 0.0
    ) -> None:
        self.params = params
        self.rng = rng
        self.heading_offset_deg = heading_offset_deg
        self.drift_deg = float(rng.uniform(-0.5, 0.5) * params.drift_max_deg)
        self.next_t = t0 + float(rng.uniform(0.0, 1.0 / params.rate_hz))
        self._last_t = t0

    def measure(self, true_bearing_deg: float) -> Heading:
        """The sample due at :attr:`next_t`; advances the schedule."""
        p = self.params
        t = self.next_t
        dt = max(0.0, t - self._last_t)
        self._last_t = t
        if p.drift_deg_per_sqrt_s > 0.0:
            self.drift_deg += p.drift_deg_per_sqrt_s * math.sqrt(dt) * float(self.rng.standard_normal())
            self.drift_deg = max(-p.drift_max_deg, min(p.drift_max_deg, self.drift_deg))
        noisy = true_bearing_deg + self.drift_deg + p.sigma_deg * float(self.rng.standard_normal())
        self.next_t = t + 1.0 / p.rate_hz
        return Heading(t=t, yaw_deg=round(wrap360(noisy - self.heading_offset_deg), 3), calib=(3, 3, 3, 3))
