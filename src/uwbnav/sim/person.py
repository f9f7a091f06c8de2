"""The family of simulated people: named presets of :class:`~uwbnav.sim.walker.WalkerParams`.

Guidance is measured against more than one person, because real users differ (Ohn-Bar et al.
2018: significant between-user differences in reaction time and speed at turns and obstacles).
Each preset draws its traits per person (per trip) from the ranges below; every trait and its
source is listed in docs/simulation.md ("People").

* ``default``: the walker the project was first measured with (a personal reaction delay of
  0.5–1.5 s ± 0.15 s, turns of 30–90°, nudges of 10–30°, rotations of 120–180°, 0.4–1.0 m/s,
  heading wobble, no drift). It hears every phrase, when the phrase has been said.
* ``stress``: everything at once, each drawn per person: a reaction delay of 0.5–2.0 s with
  ± 0.3 s per prompt; veering (a constant drift of up to ±3°/s on top of the wobble); turns read
  loosely (a "turn" anywhere from 40° to 110°, a "slight" 5–35°, rotations 90–220°); a simple
  "stop" (or the chime that ends a turn) reacted to 40 % faster than a left/right choice;
  0.2–0.5 s to come to a halt; 3 % of prompts not taken in; 2 % of left/right prompts carried
  out the wrong way round; 0.3–1.2 m/s.
* ``quarter``: the default person, except that "rotate" is a quarter turn (80–100°, a fixed amount
  of their own, as orientation-and-mobility training teaches quarter and half turns), so a turn
  on the spot can be stopped by the chime only when it is shorter than that.
* ``slow``: the default person reacting late (a personal delay of 1.2–2.0 s) and walking slowly
  (0.3–0.8 m/s): reaction times rise with age, and older walkers are slower.
"""

from __future__ import annotations

from dataclasses import replace

from uwbnav.errors import ConfigError
from uwbnav.sim.walker import WalkerParams

PERSONS: dict[str, WalkerParams] = {
    "default": WalkerParams(),
    "stress": replace(
        WalkerParams(),
        speed_min_mps=0.3,
        speed_max_mps=1.2,
        reaction_min_s=0.5,
        reaction_max_s=2.0,
        reaction_jitter_s=0.3,
        turn_min_deg=40.0,
        turn_max_deg=110.0,
        slight_min_deg=5.0,
        slight_max_deg=35.0,
        rotate_min_deg=90.0,
        rotate_max_deg=220.0,
        veer_max_dps=3.0,
        stop_reaction_factor=0.6,
        stop_min_s=0.2,
        stop_max_s=0.5,
        miss_p=0.03,
        mirror_p=0.02,
    ),
    "quarter": replace(WalkerParams(), rotate_min_deg=80.0, rotate_max_deg=100.0),
    "slow": replace(
        WalkerParams(), reaction_min_s=1.2, reaction_max_s=2.0, speed_min_mps=0.3, speed_max_mps=0.8
    ),
}

PERSON_NAMES = tuple(PERSONS)


def person(name: str) -> WalkerParams:
    """The preset called ``name``; :class:`ConfigError` naming the known ones otherwise."""
    try:
        return PERSONS[name]
    except KeyError:
        raise ConfigError(f"unknown person preset {name!r}; known: {', '.join(PERSON_NAMES)}") from None
