"""Angle conventions shared by every layer (see docs/formats.md "Frames and units").

Bearings are compass style: degrees clockwise from map +y, 0 = +y ("up the plan"), 90 = +x.
A signed deviation is ``wrap180(target - heading)``: positive means the target lies to the
user's right (the BNO055 heading grows clockwise).
"""

from __future__ import annotations

import math


def bearing_deg(dx_m: float, dy_m: float) -> float:
    """Compass bearing in [0, 360) of the map-frame vector (dx, dy)."""
    b = math.degrees(math.atan2(dx_m, dy_m)) % 360.0
    return 0.0 if b >= 360.0 else b


def wrap360(angle_deg: float) -> float:
    """Wrap an angle into [0, 360)."""
    a = angle_deg % 360.0
    return 0.0 if a >= 360.0 else a


def wrap180(angle_deg: float) -> float:
    """Wrap an angle into (-180, 180]."""
    a = (angle_deg + 180.0) % 360.0 - 180.0
    return 180.0 if a == -180.0 else a


def deviation_deg(target_bearing_deg: float, heading_deg: float) -> float:
    """Signed turn from ``heading`` to ``target``: > 0 turn right, < 0 turn left, in (-180, 180]."""
    return wrap180(target_bearing_deg - heading_deg)


def heading_vector(bearing: float) -> tuple[float, float]:
    """Unit map-frame vector (dx, dy) of a compass bearing in degrees."""
    r = math.radians(bearing)
    return math.sin(r), math.cos(r)
