"""The paper's deviation-to-command mapping (its Fig. 5), with hysteresis.

The signed deviation is ``uwbnav.frames.deviation_deg(target, heading)`` in (-180, 180]:
positive means the target lies to the user's right. Bands on ``|deviation|``:

* ``0 .. straight_deg`` (inclusive): ``go_straight``
* ``straight_deg .. slight_deg`` (inclusive), when ``slight_deg > 0``: ``slight_left`` /
  ``slight_right``, a small correction (people read it as 10–30°, NavCog's "slight" band)
* ``slight_deg .. rotate_deg`` (rotate_deg inclusive): ``turn_left`` / ``turn_right``
* beyond ``rotate_deg``: ``rotate_left`` / ``rotate_right`` (turn on the spot); exactly 180° is
  ``rotate_right`` unless the previous command was ``rotate_left``.

``slight_deg = 0`` gives the paper's table exactly (``straight_deg`` 15, ``rotate_deg`` 120).
A deviation exactly on a threshold belongs to the milder command. With hysteresis a previous
command is kept while the deviation stays inside its band widened by ``hysteresis_deg`` on every
side (closed interval, measured around the circle, so jitter across ±180° never flips
``rotate_left`` / ``rotate_right``).
"""

from __future__ import annotations

import math

from uwbnav.frames import wrap180
from uwbnav.guidance.params import GuidanceParams

GO_STRAIGHT = "go_straight"
SLIGHT_LEFT = "slight_left"
SLIGHT_RIGHT = "slight_right"
TURN_LEFT = "turn_left"
TURN_RIGHT = "turn_right"
ROTATE_LEFT = "rotate_left"
ROTATE_RIGHT = "rotate_right"

COMMANDS: tuple[str, ...] = (
    GO_STRAIGHT,
    SLIGHT_LEFT,
    SLIGHT_RIGHT,
    TURN_LEFT,
    TURN_RIGHT,
    ROTATE_LEFT,
    ROTATE_RIGHT,
)
"""The direction commands :func:`classify` returns (``arrived`` is decided by position, not angle)."""


def _slight_on(p: GuidanceParams) -> bool:
    return p.slight_deg > p.straight_deg


def _raw(dev: float, p: GuidanceParams) -> str:
    a = abs(dev)
    if a <= p.straight_deg:
        return GO_STRAIGHT
    if _slight_on(p) and a <= p.slight_deg:
        return SLIGHT_RIGHT if dev > 0 else SLIGHT_LEFT
    if a <= p.rotate_deg:
        return TURN_RIGHT if dev > 0 else TURN_LEFT
    if dev == 180.0:
        return ROTATE_RIGHT
    return ROTATE_RIGHT if dev > 0 else ROTATE_LEFT


def _band(command: str, p: GuidanceParams) -> tuple[float, float]:
    """The command's band as a signed arc (lo, hi) in degrees, lo < hi, possibly beyond ±180."""
    s, r = p.straight_deg, p.rotate_deg
    t = p.slight_deg if _slight_on(p) else s  # where the turn band begins
    return {
        GO_STRAIGHT: (-s, s),
        SLIGHT_RIGHT: (s, t),
        SLIGHT_LEFT: (-t, -s),
        TURN_RIGHT: (t, r),
        TURN_LEFT: (-r, -t),
        ROTATE_RIGHT: (r, 180.0),
        ROTATE_LEFT: (-180.0, -r),
    }[command]


def _in_arc(dev: float, lo: float, hi: float) -> bool:
    # Shift the deviation into the arc's own window so arcs that cross ±180 work.
    mid = (lo + hi) / 2.0
    d = mid + wrap180(dev - mid)
    return lo <= d <= hi


def direction_of(command: str) -> int:
    """+1 for a right command, -1 for a left one, 0 for go_straight or anything else."""
    if command in (SLIGHT_RIGHT, TURN_RIGHT, ROTATE_RIGHT):
        return 1
    if command in (SLIGHT_LEFT, TURN_LEFT, ROTATE_LEFT):
        return -1
    return 0


def classify(deviation_deg: float, previous: str | None, params: GuidanceParams) -> str:
    """Map a signed deviation (> 0 = target to the right) to a direction command.

    ``previous`` is the command currently standing (or ``None``); it is kept while the deviation
    stays within its band widened by ``params.hysteresis_deg``. Raises ``ValueError`` for a
    non-finite deviation: guidance must never guess a direction from NaN.
    """
    if not math.isfinite(deviation_deg):
        raise ValueError(f"deviation must be finite, got {deviation_deg!r}")
    dev = wrap180(deviation_deg)
    raw = _raw(dev, params)
    if previous is None or previous == raw or previous not in COMMANDS:
        return raw
    if previous in (SLIGHT_LEFT, SLIGHT_RIGHT) and not _slight_on(params):
        return raw
    lo, hi = _band(previous, params)
    h = params.hysteresis_deg
    if _in_arc(dev, lo - h, hi + h):
        return previous
    return raw
