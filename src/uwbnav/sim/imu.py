"""Simulated BNO055 heading: the true head bearing plus noise and slow drift, in the sensor's frame.

The daemon adds the config's ``heading_offset_deg`` to the raw yaw to get a map bearing
(docs/formats.md), so the simulated sensor reports ``true − offset (+ errors)``: the daemon's
offset maps it back. Errors: white noise ``sigma_deg`` per sample, plus a drift that is a slow
random walk (``drift_deg_per_sqrt_s``) bounded to ``drift_max_deg``: the magnetometer-fused NDOF
heading wanders by a few degrees indoors near steel furniture but does not run away.
The calibration tuple reports a fully calibrated sensor (3, 3, 3, 3).

**Linear acceleration** (what the BNO055's LIA_Data gives: gravity removed, sensor axes, m/s²,
quantised to its 0.01 m/s² LSB), from what the person's body does (:class:`Motion`):

* walking: a vertical head bounce at the step frequency, which grows with speed
  (``step_hz_at_rest`` + ``step_hz_per_mps`` · speed, e.g. 1.48 Hz at 0.4 m/s, 1.75 Hz at 1 m/s),
  of peak ``bounce_mps2_at_1mps`` · speed^1.5 (a personal factor, drawn per trip in
  ``bounce_min/max``): shuffling 0.3 m/s steps bounce only ~0.2-0.4 m/s², a brisk 1 m/s walk
  1.2-2.5; a forward surge at the step frequency and a sideways sway at half of it; every step
  ±``step_jitter`` in size. The bounce follows the speed with ``bounce_tau_s`` (the first step
  and the last are smaller);
* turning on the spot: small steps round (``on_spot_bounce_share`` of a 0.4 m/s walk's bounce,
  at ``on_spot_step_hz``): the confuser a detector cannot tell from very slow walking;
* always: white sensor noise (``noise_min/max_mps2`` per axis, drawn per trip), a slowly
  wandering bias (imperfect gravity removal as the head tilts), and head movements (nods, a
  look round) as single biphasic bumps at ``head_bump_rate_hz``, standing or not.

The acceleration draws from its own stream (spawned from the IMU's generator without
advancing it), so the heading samples of a seed are the same as before the acceleration
existed. Not modelled: the axis remap (the detector uses the magnitude only), stairs, being
pushed in a crowd.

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
    lin_acc: bool = True  # report linear acceleration (False: headings as before, no key)
    step_hz_at_rest: float = tunable(
        1.3, "Hz", 0.5, 3.0, "step frequency extrapolated to zero speed (cadence grows with speed)"
    )
    step_hz_per_mps: float = tunable(
        0.45, "Hz/(m/s)", 0.0, 2.0, "cadence gain: ~1.75 Hz at 1 m/s, ~1.85 Hz at 1.2 m/s"
    )
    bounce_min_mps2: float = tunable(
        1.2, "m/s^2", 0.0, 10.0, "smallest personal vertical head bounce (peak) at 1 m/s"
    )
    bounce_max_mps2: float = tunable(2.5, "m/s^2", 0.0, 10.0, "largest such bounce")
    bounce_tau_s: float = tunable(
        0.3, "s", 0.01, 5.0, "the bounce follows the speed this fast (a first step is smaller)"
    )
    step_jitter: float = tunable(0.25, "", 0.0, 1.0, "step-to-step spread of the bounce (share)")
    on_spot_bounce_share: float = tunable(
        0.8, "", 0.0, 2.0, "turning on the spot: bounce as a share of a 0.4 m/s walk's (small steps)"
    )
    on_spot_step_hz: float = tunable(1.2, "Hz", 0.3, 3.0, "step rate of turning on the spot")
    noise_min_mps2: float = tunable(
        0.02, "m/s^2", 0.0, 1.0, "smallest per-axis white noise of the linear acceleration"
    )
    noise_max_mps2: float = tunable(0.06, "m/s^2", 0.0, 1.0, "largest such noise (drawn per trip)")
    bias_mps2: float = tunable(
        0.1, "m/s^2", 0.0, 2.0, "rms of the slowly wandering per-axis bias (gravity removal under tilt)"
    )
    head_bump_rate_hz: float = tunable(
        0.12, "1/s", 0.0, 5.0, "head movements (nod, look round) per second, standing or walking"
    )
    head_bump_mps2: tuple[float, float] = (0.3, 1.2)  # peak of one head movement, uniform
    head_bump_s: tuple[float, float] = (0.3, 0.6)  # its duration, uniform


@dataclass(frozen=True, slots=True)
class Motion:
    """What the body does at a sample: the feet's speed over the floor and whether the person
    turns on the spot (stepping round without going anywhere)."""

    speed_mps: float = 0.0
    on_spot: bool = False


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
        self._acc = _GaitAccel(params, rng.spawn(1)[0], t0) if params.lin_acc else None

    def measure(self, true_bearing_deg: float, motion: Motion | None = None) -> Heading:
        """The sample due at :attr:`next_t` (``motion``: what the body does then, standing if
        omitted); advances the schedule."""
        p = self.params
        t = self.next_t
        dt = max(0.0, t - self._last_t)
        self._last_t = t
        if p.drift_deg_per_sqrt_s > 0.0:
            self.drift_deg += p.drift_deg_per_sqrt_s * math.sqrt(dt) * float(self.rng.standard_normal())
            self.drift_deg = max(-p.drift_max_deg, min(p.drift_max_deg, self.drift_deg))
        noisy = true_bearing_deg + self.drift_deg + p.sigma_deg * float(self.rng.standard_normal())
        self.next_t = t + 1.0 / p.rate_hz
        acc = self._acc.sample(t, motion or Motion()) if self._acc is not None else None
        return Heading(
            t=t,
            yaw_deg=round(wrap360(noisy - self.heading_offset_deg), 3),
            calib=(3, 3, 3, 3),
            lin_acc_mps2=acc,
        )


class _GaitAccel:
    """The linear-acceleration part of :class:`Imu` (see the module docstring)."""

    def __init__(self, params: ImuParams, rng: np.random.Generator, t0: float) -> None:
        p = params
        self.p = p
        self.rng = rng
        lo, hi = sorted((p.bounce_min_mps2, p.bounce_max_mps2))
        self.bounce_at_1 = float(rng.uniform(lo, hi))  # a personal trait
        n_lo, n_hi = sorted((p.noise_min_mps2, p.noise_max_mps2))
        self.noise = float(rng.uniform(n_lo, n_hi))
        self.bias = p.bias_mps2 * rng.standard_normal(3)
        self.phase = float(rng.uniform(0.0, 2.0 * math.pi))  # of the step cycle (2π per step)
        self.amp = 0.0  # the bounce's current peak (follows the speed)
        self.step_gain = 1.0  # this step's size relative to the mean
        self.t = t0
        self.bumps: list[tuple[float, float, np.ndarray]] = []  # (start, duration, peak vector)
        self.next_bump_t = t0 + self._gap()

    def _gap(self) -> float:
        r = self.p.head_bump_rate_hz
        return float(self.rng.exponential(1.0 / r)) if r > 0 else math.inf

    def sample(self, t: float, m: Motion) -> tuple[float, float, float]:
        p = self.p
        rng = self.rng
        dt = max(0.0, t - self.t)
        self.t = t
        if m.on_spot:
            hz = p.on_spot_step_hz
            target = p.on_spot_bounce_share * self.bounce_at_1 * 0.4**1.5
        elif m.speed_mps > 0.02:
            hz = p.step_hz_at_rest + p.step_hz_per_mps * m.speed_mps
            target = self.bounce_at_1 * m.speed_mps**1.5
        else:
            hz, target = 0.0, 0.0
        self.amp += (target - self.amp) * (1.0 - math.exp(-dt / p.bounce_tau_s))
        before = self.phase
        self.phase += 2.0 * math.pi * hz * dt
        if int(self.phase / (2.0 * math.pi)) != int(before / (2.0 * math.pi)):
            # A new step: its own size.
            self.step_gain = max(0.0, 1.0 + p.step_jitter * float(rng.standard_normal()))
        a = self.amp * self.step_gain
        ph = self.phase
        # Head frame, roughly: vertical bounce once per step, forward surge once per step
        # (out of phase), sideways sway once per stride (two steps).
        vec = np.array([0.25 * a * math.sin(0.5 * ph), 0.4 * a * math.sin(ph + 1.2), a * math.sin(ph)])
        # The gravity removal's bias wanders slowly (tilt errors of the fusion), ~10 s.
        self.bias += -self.bias * min(1.0, dt / 10.0) + p.bias_mps2 * math.sqrt(
            2.0 * min(1.0, dt / 10.0)
        ) * rng.standard_normal(3)
        vec += self.bias
        vec += self.noise * rng.standard_normal(3)
        while t >= self.next_bump_t:
            lo, hi = p.head_bump_mps2
            d_lo, d_hi = p.head_bump_s
            direction = rng.standard_normal(3)
            direction /= max(float(np.linalg.norm(direction)), 1e-9)
            peak = float(rng.uniform(lo, hi)) * direction
            self.bumps.append((self.next_bump_t, float(rng.uniform(d_lo, d_hi)), peak))
            self.next_bump_t += self._gap()
        keep = []
        for start, dur, peak in self.bumps:
            u = (t - start) / dur
            if u < 1.0:
                keep.append((start, dur, peak))
                if u >= 0.0:
                    vec += peak * math.sin(2.0 * math.pi * u)  # speed up, slow down: biphasic
        self.bumps = keep
        return (round(float(vec[0]), 2), round(float(vec[1]), 2), round(float(vec[2]), 2))
