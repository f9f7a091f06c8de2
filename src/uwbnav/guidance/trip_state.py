"""The states of a guided trip and how one leads to the next.

=========  ==========================================================  =========================
state      what the user is doing                                      leaves to
=========  ==========================================================  =========================
IDLE       no trip                                                     ORIENT (a route)
ORIENT     standing; guidance picks a clear way and says how to face   WALK ("Go straight."),
           it: "Go straight." or a clock-face turn                     TURN (a turn prompt)
TURN       carrying out a turn (on the spot, or walking at a corner);  WALK (the chime), ORIENT
           watched on the heading, ended by the chime                  (settled short/past, not
                                                                       heard, wrong way)
WALK       walking; quiet unless drifting off, a corner comes, or      TURN (a corner or a big
           something is ahead                                          correction), HALT, ORIENT
                                                                       (stood still)
HALT       "Stop." was said (danger ahead); waiting to stand           ORIENT (a route from here)
LOST       position or heading lost ("Stop. Position lost.")           ORIENT (back, confirmed)
ARRIVED    "Arrived at goal" said                                      IDLE (next trip)
=========  ==========================================================  =========================

Safety first in every state: a valid fresh position and heading are needed for any direction
prompt, "Stop." is only said for danger (something ahead) and, with its reason, for position
or direction loss.
"""

from __future__ import annotations

import enum


class TripState(enum.Enum):
    """Where a trip is (see the module table)."""

    IDLE = "idle"
    ORIENT = "orient"
    TURN = "turn"
    WALK = "walk"
    HALT = "halt"
    LOST = "lost"
    ARRIVED = "arrived"

    @property
    def navigating(self) -> bool:
        """A trip is under way (guidance speaks)."""
        return self in (TripState.ORIENT, TripState.TURN, TripState.WALK, TripState.HALT)
