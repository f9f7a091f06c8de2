"""A person who follows spoken instructions: knows nothing of the map or the path, only what they hear.

Behaviour, per command (each acted on after a reaction delay, in the order heard). Reaction time
is a trait of the person: each trip draws a personal base delay in ``reaction_min_s``–
``reaction_max_s``, and each command's delay is that base ± ``reaction_jitter_s`` (uniform, kept
inside the range). A jitter of at least the range's width (1.0 s) gives the old model, an
independent U(``reaction_min_s``, ``reaction_max_s``) per command: the stress case.

* ``go_straight``: stop turning, walk ahead (start walking if standing).
* ``turn_left`` / ``turn_right``: keep walking, slowed to ``turn_walk_factor``, and turn that way
  at ``turn_rate_deg_s`` by a personal amount (``turn_amount_deg`` range: "turn left" means
  something between a bend and a right angle); a ``go_straight`` heard meanwhile ends the turn
  early (after the reaction delay, so the person overshoots as people do). When the turn amount
  is used up they walk straight on. Someone standing when told to turn turns on the spot at the
  rotation rate first, then sets off.
* ``slight_left`` / ``slight_right`` (or ``bear_…``), should guidance add them: the same, by
  10–30°.
* ``rotate_left`` / ``rotate_right``: stop and turn on the spot at ``rotate_rate_deg_s`` by
  ``rotate_amount_deg``; then stand waiting for ``go_straight``, walking on anyway after
  ``patience_s`` of silence.
* ``arrived``: stop; the trip is over.
* ``position_lost``, ``stop`` and anything else containing "stop" or "lost": stand still until
  the next directional command.
* everything else (route changed, destination names, "starting"): no change of motion.

While walking the body heading wobbles (an Ornstein–Uhlenbeck process, ``wobble_deg`` rms with
time constant ``wobble_tau_s``) and the walker moves along it at a speed fixed per trip in
``speed_min_mps``–``speed_max_mps``. The walker never avoids obstacles by itself: a collision
is the navigation system's failure.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from uwbnav.frames import heading_vector, wrap360
from uwbnav.records import Say
from uwbnav.tunables import tunable

DIRECTIONAL = ("go_straight", "turn_left", "turn_right", "rotate_left", "rotate_right")


@dataclass(frozen=True)
class WalkerParams:
    """How the simulated person walks and reacts."""

    speed_min_mps: float = tunable(0.4, "m/s", 0.05, 3.0, "slowest walking speed (cautious first trip)")
    speed_max_mps: float = tunable(1.0, "m/s", 0.05, 3.0, "fastest walking speed indoors")
    reaction_min_s: float = tunable(
        0.5, "s", 0.0, 5.0, "shortest delay from hearing a command to acting on it"
    )
    reaction_max_s: float = tunable(1.5, "s", 0.0, 5.0, "longest such delay")
    reaction_jitter_s: float = tunable(
        0.15,
        "s",
        0.0,
        5.0,
        "per-command spread around the person's own base delay (drawn per trip in "
        "reaction_min_s..reaction_max_s); >= the range width = independent delays per command",
    )
    turn_rate_deg_s: float = tunable(45.0, "deg/s", 1.0, 720.0, "turning rate while walking on")
    rotate_rate_deg_s: float = tunable(70.0, "deg/s", 1.0, 720.0, "turning rate on the spot")
    turn_min_deg: float = tunable(30.0, "deg", 0.0, 180.0, "smallest turn a person makes for 'turn left'")
    turn_max_deg: float = tunable(90.0, "deg", 0.0, 180.0, "largest turn a person makes for 'turn left'")
    rotate_min_deg: float = tunable(120.0, "deg", 0.0, 360.0, "smallest rotation for 'rotate left'")
    rotate_max_deg: float = tunable(180.0, "deg", 0.0, 360.0, "largest rotation for 'rotate left'")
    turn_walk_factor: float = tunable(0.5, "", 0.0, 1.0, "speed factor while turning and walking")
    wobble_deg: float = tunable(4.0, "deg", 0.0, 45.0, "rms heading wobble of a walker without sight")
    wobble_tau_s: float = tunable(2.0, "s", 0.1, 60.0, "time constant of the wobble")
    patience_s: float = tunable(4.0, "s", 0.0, 60.0, "after rotating, walk on after this long without a word")
    slight_min_deg: float = tunable(10.0, "deg", 0.0, 90.0, "smallest turn a person makes for 'slight left'")
    slight_max_deg: float = tunable(30.0, "deg", 0.0, 90.0, "largest turn a person makes for 'slight left'")
    veer_max_dps: float = tunable(
        0.0,
        "deg/s",
        0.0,
        20.0,
        "a personal constant drift of the walking direction, drawn per person in ±this (veering "
        "without sight: a consistent bias in step direction, Kallie et al. 2007); 0 = none",
    )
    stop_reaction_factor: float = tunable(
        1.0,
        "",
        0.1,
        1.0,
        "a simple 'stop' (or the chime that ends a turn) is reacted to this much faster than a "
        "left/right choice (simple vs. choice reaction time)",
    )
    stop_min_s: float = tunable(0.0, "s", 0.0, 3.0, "shortest time a walking person takes to come to a halt")
    stop_max_s: float = tunable(0.0, "s", 0.0, 3.0, "longest such time (drawn per person)")
    miss_p: float = tunable(0.0, "", 0.0, 0.5, "share of heard prompts the person does not take in at all")
    mirror_p: float = tunable(
        0.0, "", 0.0, 0.5, "share of left/right prompts the person carries out the wrong way round"
    )


@dataclass(frozen=True, slots=True)
class Heard:
    """A command the walker heard and when they act on it."""

    t_heard: float
    t_act: float
    command: str


class Walker:
    """The simulated person's true state (x, y, bearing) and their reaction to speech."""

    def __init__(
        self,
        x_m: float,
        y_m: float,
        bearing_deg: float,
        params: WalkerParams,
        rng: np.random.Generator,
        *,
        speed_mps: float | None = None,
    ) -> None:
        self.params = params
        self.rng = rng
        self.x_m = x_m
        self.y_m = y_m
        self.intent_deg = wrap360(bearing_deg)
        self.wobble = 0.0
        lo, hi = sorted((params.speed_min_mps, params.speed_max_mps))
        self.speed_mps = float(speed_mps) if speed_mps is not None else float(rng.uniform(lo, hi))
        r_lo, r_hi = params.reaction_min_s, max(params.reaction_min_s, params.reaction_max_s)
        #: this person's typical reaction delay (a trait: within-person spread is small)
        self.reaction_base_s = float(rng.uniform(r_lo, r_hi))
        self.mode = "standing"  # standing | walking | turning | rotating | waiting | stopped | done
        self.turn_sign = 0  # +1 right (clockwise), -1 left
        self.turn_left_deg = 0.0
        self._walk_after_rotate = False
        self.wait_until = math.inf
        self.queue: deque[Heard] = deque()
        self.acted: list[Heard] = []
        self.walked_m = 0.0
        #: the feet's speed over the floor in the latest step (m/s; 0 standing or turning on the spot)
        self.speed_now_mps = 0.0
        self._last_act_t = -math.inf
        # Traits beyond the default person draw from the stream only when switched on, so the
        # default person's trips stay what they were.
        self.veer_dps = (
            float(rng.uniform(-params.veer_max_dps, params.veer_max_dps)) if params.veer_max_dps > 0 else 0.0
        )
        s_lo, s_hi = sorted((params.stop_min_s, params.stop_max_s))
        self.stop_s = float(rng.uniform(s_lo, s_hi)) if s_hi > 0 else 0.0
        self._stop_left_s = 0.0
        self._after_stop = "stopped"
        self.missed: list[Say] = []
        self.mirrored = 0

    # ------------------------------------------------------------------ state

    @property
    def bearing_deg(self) -> float:
        """The true body (and head) bearing, wobble included."""
        return wrap360(self.intent_deg + self.wobble)

    @property
    def xy(self) -> tuple[float, float]:
        """True position."""
        return (self.x_m, self.y_m)

    @property
    def moving(self) -> bool:
        """True while the feet move."""
        return self.mode in ("walking", "turning", "stopping")

    @property
    def done(self) -> bool:
        """True once told the trip is over."""
        return self.mode == "done"

    # ------------------------------------------------------------------ hearing

    def hear(self, say: Say) -> None:
        """A spoken instruction reached the user's ears at ``say.t`` (the end of the phrase)."""
        p = self.params
        if p.miss_p > 0 and self.rng.random() < p.miss_p:
            self.missed.append(say)  # not taken in: a noisy corridor, a word lost to a cough
            return
        r_lo, r_hi = p.reaction_min_s, max(p.reaction_min_s, p.reaction_max_s)
        j = p.reaction_jitter_s
        lo, hi = max(r_lo, self.reaction_base_s - j), min(r_hi, self.reaction_base_s + j)
        delay = float(self.rng.uniform(lo, hi)) if hi > lo else lo
        cmd = say.command
        if _is_stop(cmd) or getattr(say, "tone", None):
            delay *= p.stop_reaction_factor  # a simple reaction, no left/right choice to make
        if p.mirror_p > 0 and cmd.endswith(("_left", "_right")) and self.rng.random() < p.mirror_p:
            cmd = (
                cmd[: -len("_left")] + "_right" if cmd.endswith("_left") else cmd[: -len("_right")] + "_left"
            )
            self.mirrored += 1
        # One thing at a time: a command heard right after another is acted on after it.
        t_act = max(say.t + delay, self._last_act_t)
        self._last_act_t = t_act
        self.queue.append(Heard(say.t, t_act, cmd))

    def _act(self, h: Heard) -> None:
        p = self.params
        cmd = h.command
        self.acted.append(h)
        if self.mode == "done":
            return
        if cmd == "arrived":
            self.mode = "done"
            return
        if _is_stop(cmd):
            self._halt("stopped")
            return
        if cmd == "go_straight":
            self.mode = "walking"
            self.turn_sign = 0
            return
        if cmd in ("turn_left", "turn_right") or (
            cmd.startswith(("slight_", "bear_")) and cmd.endswith(("left", "right"))
        ):
            sign = 1 if cmd.endswith("right") else -1
            if cmd.startswith(("slight_", "bear_")):
                # "Slight left": a small correction, NavCog's 22.5–60° band read by a person.
                amount = float(self.rng.uniform(p.slight_min_deg, max(p.slight_min_deg, p.slight_max_deg)))
            else:
                amount = float(self.rng.uniform(p.turn_min_deg, p.turn_max_deg))
            if self.mode in ("turning", "rotating") and self.turn_sign == sign:
                self.turn_left_deg = max(self.turn_left_deg, amount)
            else:
                self.turn_left_deg = amount
            self.turn_sign = sign
            # Someone standing turns where they stand, then sets off; someone walking turns as
            # they go.
            if self.mode in ("standing", "stopped", "waiting", "rotating", "stopping"):
                self.mode = "rotating"
                self._walk_after_rotate = True
            else:
                self.mode = "turning"
            return
        if cmd in ("rotate_left", "rotate_right"):
            sign = 1 if cmd.endswith("right") else -1
            amount = float(self.rng.uniform(p.rotate_min_deg, p.rotate_max_deg))
            if self.mode == "rotating" and self.turn_sign == sign:
                self.turn_left_deg = max(self.turn_left_deg, amount)
            else:
                self.turn_left_deg = amount
            self.turn_sign = sign
            self._walk_after_rotate = False
            self._halt("rotating")
            return
        # Anything else is information, not a motion command.

    # ------------------------------------------------------------------ motion

    def step(self, t: float, dt: float) -> None:
        """Advance the body by ``dt`` seconds ending at ``t``: act on due commands, turn, walk."""
        while self.queue and self.queue[0].t_act <= t:
            self._act(self.queue.popleft())
        p = self.params
        if self.mode == "stopping":
            self._stop_left_s -= dt
            if self._stop_left_s <= 0.0:
                self.mode = self._after_stop
                if self.mode == "waiting":
                    self.wait_until = t + p.patience_s
        if self.mode in ("turning", "rotating"):
            rate = p.turn_rate_deg_s if self.mode == "turning" else p.rotate_rate_deg_s
            turn = min(self.turn_left_deg, rate * dt)
            self.intent_deg = wrap360(self.intent_deg + self.turn_sign * turn)
            self.turn_left_deg -= turn
            if self.turn_left_deg <= 1e-9:
                if self.mode == "turning" or self._walk_after_rotate:
                    self.mode = "walking"
                else:
                    self.mode = "waiting"
                    self.wait_until = t + p.patience_s
                self.turn_sign = 0
        elif self.mode == "waiting" and t >= self.wait_until:
            self.mode = "walking"
        self.speed_now_mps = 0.0
        if self.moving:
            # Ornstein-Uhlenbeck wobble: exact discretisation, stationary rms = wobble_deg.
            a = math.exp(-dt / p.wobble_tau_s)
            self.wobble = a * self.wobble + p.wobble_deg * math.sqrt(1.0 - a * a) * float(
                self.rng.standard_normal()
            )
            if self.mode == "walking" and self.veer_dps:
                self.intent_deg = wrap360(self.intent_deg + self.veer_dps * dt)
            v = self.speed_mps * (p.turn_walk_factor if self.mode == "turning" else 1.0)
            if self.mode == "stopping" and self.stop_s > 0:
                v *= max(0.0, self._stop_left_s / self.stop_s)  # slowing down to a halt
            self.speed_now_mps = v
            ux, uy = heading_vector(self.bearing_deg)
            self.x_m += ux * v * dt
            self.y_m += uy * v * dt
            self.walked_m += v * dt

    def _halt(self, then: str) -> None:
        """Come to a halt (over the person's stopping time when walking), then ``then``."""
        if self.stop_s > 0 and self.mode in ("walking", "turning"):
            self.mode = "stopping"
            self._stop_left_s = self.stop_s
            self._after_stop = then
        elif self.mode == "stopping":
            self._after_stop = then
        else:
            self.mode = then


def _is_stop(cmd: str) -> bool:
    """ "Stop", "position lost" and the like: stand still until the next direction."""
    return "stop" in cmd or "lost" in cmd
