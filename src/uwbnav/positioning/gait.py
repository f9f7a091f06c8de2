"""Standing or walking, from the IMU's linear acceleration (a head-worn BNO055).

Why (issue 13): on a building floor the particle filter's largest errors lie along the walking
direction, when the cloud walks on while the wearer stands or stays behind while the wearer
sets off; the ranges through walls cannot tell. The helmet feels the difference: a walking
head bounces once per step (~1.4–2 Hz, 0.2–3 m/s² peak, growing with speed), a standing head
shows sensor noise (0.02–0.1 m/s²) and now and then a nod or a look round.

The statistic is the **sustained motion energy** of the last :attr:`GaitParams.window_s`: the
acceleration minus its window median (the gravity removal's tilt bias goes with it), squared
magnitude (orientation-free: the axis preset does not matter), averaged in
:attr:`GaitParams.bins` equal time bins, and the *second-lowest* bin taken (its square root,
m/s²). Steps fill every bin; a nod or a bump fills one or two and is ignored. From it:

* :attr:`StandWalkDetector.state`: ``"walking"`` above :attr:`GaitParams.walk_on_mps2`,
  ``"standing"`` below :attr:`GaitParams.stand_on_mps2`, the previous state in between
  (hysteresis), ``"unknown"`` without enough recent samples;
* :meth:`StandWalkDetector.p_walking`: a soft belief in [0, 1] (logistic in the log of the
  statistic, 0.5 halfway between the thresholds), ``None`` when unknown. The positioner uses the
  belief, not the state, so a borderline reading (slow shuffling steps, stepping round on the
  spot) stays borderline instead of being forced to one side.

Not separable by acceleration alone: turning on the spot with small steps looks like very slow
walking. Pure computation: no driver, no clock; times are the records' own.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass

from uwbnav.tunables import tunable

STATES = ("unknown", "standing", "walking")


@dataclass(frozen=True)
class GaitParams:
    """Every threshold of the stand/walk detector, with its unit and reason."""

    window_s: float = tunable(
        0.8,
        "s",
        0.4,
        5.0,
        "how much acceleration one decision looks at: more than one step even at a slow 1.4 Hz "
        "cadence; a set-off shows after ~0.6 s, a stop after ~0.4 s (1.2 s: 1.0 s to see a "
        "set-off, and 40 clinic trips had 62 -> 53 fixes over 0.6 m instead of 62 -> 37)",
    )
    bins: int = tunable(
        4,
        "",
        3,
        20,
        "equal time bins of the window (0.2 s each): a nod (0.3-0.6 s) fills one or two, so the "
        "second-lowest bin ignores most of it while steps fill all of them",
    )
    min_samples: int = tunable(
        8,
        "",
        3,
        500,
        "fewest samples in the window for a decision (the BNO055 driver gives 16 at 20 Hz); fewer = unknown",
    )
    stale_s: float = tunable(
        0.5,
        "s",
        0.05,
        5.0,
        "the newest sample may be this old; older = unknown (a lost IMU, a gap in a log)",
    )
    walk_on_mps2: float = tunable(
        0.22,
        "m/s^2",
        0.01,
        5.0,
        "sustained energy above which the wearer walks: a head's step bounce at 0.4 m/s is "
        "~0.3-0.6 m/s^2 peak, its second-lowest bin ~0.5x that; shuffling 0.3 m/s steps sit near it",
    )
    stand_on_mps2: float = tunable(
        0.11,
        "m/s^2",
        0.005,
        5.0,
        "sustained energy below which the wearer stands: BNO055 linear-acceleration noise is "
        "0.02-0.1 m/s^2 per axis (x1.7 for the 3-D magnitude), head sway adds a little",
    )
    belief_width: float = tunable(
        0.25,
        "",
        0.02,
        2.0,
        "softness of the belief: the logistic's scale in ln(energy); 0.25 puts the thresholds "
        "(a factor 2 apart) at about 0.2 and 0.8",
    )


class StandWalkDetector:
    """Feed linear-acceleration samples with :meth:`add`; read :attr:`state` / :meth:`p_walking`."""

    def __init__(self, params: GaitParams | None = None) -> None:
        self.params = params or GaitParams()
        p = self.params
        if not 0.0 < p.stand_on_mps2 < p.walk_on_mps2:
            raise ValueError("stand_on_mps2 must be positive and below walk_on_mps2")
        self._mid = math.sqrt(p.stand_on_mps2 * p.walk_on_mps2)
        self._buf: deque[tuple[float, float, float, float]] = deque()
        self.state = "unknown"
        #: the latest sustained energy (m/s²), None while unknown
        self.energy_mps2: float | None = None
        self._t_last: float | None = None

    def reset(self) -> None:
        """Forget every sample (time went backwards, a new log)."""
        self._buf.clear()
        self.state = "unknown"
        self.energy_mps2 = None
        self._t_last = None

    def add(self, t: float, lin_acc_mps2: tuple[float, float, float] | None) -> None:
        """One IMU sample at ``t``; ``None`` (no acceleration in this record) is skipped."""
        if lin_acc_mps2 is None:
            return
        try:
            t = float(t)
            ax, ay, az = (float(c) for c in lin_acc_mps2)
        except (TypeError, ValueError):
            return
        if not all(math.isfinite(v) for v in (t, ax, ay, az)):
            return
        if self._t_last is not None and t < self._t_last:
            self.reset()  # a replay restarted or the clock jumped back: old samples mean nothing
        self._t_last = t
        buf = self._buf
        buf.append((t, ax, ay, az))
        lo = t - self.params.window_s
        while buf and buf[0][0] <= lo:
            buf.popleft()
        self._decide(t)

    def _decide(self, t: float) -> None:
        p = self.params
        buf = self._buf
        n = len(buf)
        if n < p.min_samples:
            self.state, self.energy_mps2 = "unknown", None
            return
        # Centred on the window's median, not its mean: a nod inside the window shifts the
        # mean and would put its energy into every bin; the median stays with the quiet part.
        mx = statistics.median(s[1] for s in buf)
        my = statistics.median(s[2] for s in buf)
        mz = statistics.median(s[3] for s in buf)
        sums = [0.0] * p.bins
        counts = [0] * p.bins
        t0 = t - p.window_s
        per = p.window_s / p.bins
        for ts, ax, ay, az in buf:
            k = min(p.bins - 1, int((ts - t0) / per))
            dx, dy, dz = ax - mx, ay - my, az - mz
            sums[k] += dx * dx + dy * dy + dz * dz
            counts[k] += 1
        energies = sorted(sums[k] / counts[k] for k in range(p.bins) if counts[k])
        if len(energies) < 2:
            self.state, self.energy_mps2 = "unknown", None
            return
        e = math.sqrt(energies[1])
        self.energy_mps2 = e
        if e >= p.walk_on_mps2:
            self.state = "walking"
        elif e <= p.stand_on_mps2:
            self.state = "standing"
        elif self.state == "unknown":
            self.state = "walking" if e >= self._mid else "standing"

    def current(self, t: float) -> str:
        """:attr:`state` if the newest sample is at most ``stale_s`` from ``t``, else ``"unknown"``."""
        if self._t_last is None or abs(t - self._t_last) > self.params.stale_s:
            return "unknown"
        return self.state

    def p_walking(self, t: float) -> float | None:
        """Belief that the wearer walks at ``t`` (0..1), or ``None`` when unknown (no recent
        acceleration: an old log, a recording, a lost IMU)."""
        e = self.energy_mps2
        if e is None or self.current(t) == "unknown":
            return None
        z = math.log(max(e, 1e-6) / self._mid) / self.params.belief_width
        if z > 30.0:
            return 1.0
        if z < -30.0:
            return 0.0
        return 1.0 / (1.0 + math.exp(-z))
