"""One simulated trip: the world and the real daemon core stepped in lockstep on a simulated clock.

The :class:`~uwbnav.daemon.navigator.Navigator` is built by the daemon's own wiring from a
config (``examples/sim.toml`` when present, else the same keys built here), so what runs is the
daemon's positioning, planning and guidance code. Each control step (:data:`STEP_S`):

1. the world advances (walker moves, sensors sample) and its records are fed to the navigator
   in time order, exactly as the drivers would deliver them;
2. the navigator's clock ticks;
3. every ``Say`` it returns reaches the walker's ears (and the trial's log, with the true and
   estimated positions at that instant).

Where a trip starts, where it goes, its timeout and how it ends are the rules of
:mod:`uwbnav.sim.trip`, the same for the live ``sim`` backend: the user stands still for
:data:`~uwbnav.sim.trip.SETTLE_S` (the filter converges, as on the helmet after the ready beep),
then the trip starts (``navigate_to``: the batch does not model choosing with the buttons). It
ends when the walker is told "arrived", when the body touches an obstacle, when the daemon finds
no route, or at the timeout.

Success (the issue's definition): "arrived" said, the true position then within the arrival
radius (plus :data:`~uwbnav.sim.trip.ARRIVAL_SLACK_M` for the tag's own error), before the
timeout, no collision.
"""

from __future__ import annotations

import math
import random
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbnav.planning.mapfile import bundled_map  # noqa: F401  (re-exported: sim and bench name maps by it)
from uwbnav.records import Fix, Route, Say, Status
from uwbnav.sim.collision import Occupancy
from uwbnav.sim.trip import (
    SETTLE_S,
    Trip,
    optimal_walk,
    sample_trip,
    start_bearing_deg,
    trip_timeout_s,
    world_params,
)
from uwbnav.sim.walker import Walker
from uwbnav.sim.world import SimWorld, make_rngs

#: Control step: the navigator is fed and ticked this often (its own grid is 0.1 s).
STEP_S = 0.05
#: Rearranged "during": the map file changes, at the latest, when the walker gets this close (plus
#: the map watcher's latency in walking) to a cell the rearrangement changed. The premise of the
#: scenario is that the system learns of the change while the user walks, in time; furniture
#: that moves onto the user's path before the system can know is not a guidance failure.
CHANGE_NOTICE_M = 1.5


@dataclass(frozen=True, slots=True)
class Spoken:
    """An instruction as the user heard it, with where they really were and where the daemon thought."""

    t: float
    command: str
    text: str
    true_xy: tuple[float, float]
    est_xy: tuple[float, float] | None
    tone: str | None = None  # played as this earcon instead of the words (records.Say.tone)


@dataclass
class TrialSpec:
    """Everything that defines one trip (all randomness flows from ``seed``)."""

    seed: int
    map_path: str
    scenario: str = "static"  # "static" | "rearranged"
    map_update: str = (
        "none"  # rearranged: "before" (daemon gets the new map) | "during" (file changes mid-trip)
    )
    config_path: str | None = None
    #: the installation was calibrated (sim/install.py): the product's install step, on by default
    calibrated: bool = True
    #: who walks: a preset of :mod:`uwbnav.sim.person`
    person: str = "default"
    #: None: the product's fixes; a number: ideal ones, the walker's true position that many
    #: seconds late (sim/ideal_fixes.py)
    ideal_fixes_lag_s: float | None = None


@dataclass
class TrialResult:
    """What happened on one trip."""

    seed: int
    scenario: str
    map_update: str
    destination: str
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    success: bool
    outcome: str  # "arrived" | "collision" | "timeout" | "arrived_far" | "no_route"
    collision: bool
    time_s: float
    walked_m: float
    optimal_m: float
    path_ratio: float
    arrival_error_m: float | None
    says: list[Spoken] = field(default_factory=list)
    track: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, bearing
    #: t, x, y, valid, error_m (the fix's own 1σ estimate)
    fixes: list[tuple[float, float, float, bool, float]] = field(default_factory=list)
    routes: list[Route] = field(default_factory=list)
    statuses: list[Status] = field(default_factory=list)
    map_changed_t: float | None = None
    collision_xy: tuple[float, float] | None = None
    #: the installation's calibration was made (False: not asked for, or refused by the product)
    calibrated: bool = False
    counters: dict[str, int] = field(default_factory=dict)
    world: Occupancy | None = None  # the true room
    map_occ: Occupancy | None = None  # what the daemon's map said at the start
    anchors: list[tuple[str, float, float]] = field(default_factory=list)
    person: str = "default"
    speed_mps: float = 0.0  # the walker's own cruising speed
    heard: int = 0  # phrases the person heard to the end (the rest were cut or not taken in)

    @property
    def prompts(self) -> int:
        """Everything said during the trip (what the wearer sat through)."""
        return len(self.says)

    @property
    def stops(self) -> int:
        """How often the trip said a plain "Stop." (danger)."""
        return sum(1 for s in self.says if s.command == "stop")

    @property
    def prompts_per_m(self) -> float:
        """Prompts per metre walked."""
        return self.prompts / self.walked_m if self.walked_m > 0.1 else math.nan

    @property
    def time_ratio(self) -> float:
        """Trip time over the person's own walking time of the optimal path."""
        own = self.optimal_m / self.speed_mps if self.speed_mps > 0 else math.nan
        return self.time_s / own if own and own > 0 else math.nan

    def summary(self) -> dict[str, Any]:
        """JSON-able figures of the trip (no tracks)."""
        return {
            "seed": self.seed,
            "scenario": self.scenario,
            "map_update": self.map_update,
            "destination": self.destination,
            "start": list(self.start_xy),
            "goal": list(self.goal_xy),
            "success": self.success,
            "outcome": self.outcome,
            "collision": self.collision,
            "time_s": round(self.time_s, 2),
            "walked_m": round(self.walked_m, 3),
            "optimal_m": round(self.optimal_m, 3),
            "path_ratio": round(self.path_ratio, 3),
            "arrival_error_m": None if self.arrival_error_m is None else round(self.arrival_error_m, 3),
            "says": len(self.says),
            "person": self.person,
            "stops": self.stops,
            "heard": self.heard,
            "prompts_per_m": None if math.isnan(self.prompts_per_m) else round(self.prompts_per_m, 3),
            "time_ratio": None if math.isnan(self.time_ratio) else round(self.time_ratio, 3),
            "map_changed_t": self.map_changed_t,
        }


# ---------------------------------------------------------------------- the daemon side


def _sim_config(map_path: str, config_path: str | None) -> Any:
    """The daemon config the trial runs: ``config_path`` (or examples/sim.toml) with the map swapped in."""
    import tomllib

    from uwbnav.daemon.config import config_from_dict

    doc: dict[str, Any] = {}
    base = Path(config_path) if config_path else default_sim_config()
    if base is not None and base.is_file():
        doc = tomllib.loads(base.read_text(encoding="utf-8"))
        # Paths in the file are relative to it; make them absolute before moving the map.
        for sec in ("uwb", "imu", "buttons"):
            doc.get(sec, {}).pop("replay_path", None)
    doc.setdefault("map", {})["path"] = str(Path(map_path).resolve())
    doc["map"].pop("anchors", None)
    doc.setdefault("uwb", {})["backend"] = "sim"
    doc.setdefault("imu", {})["backend"] = "sim"
    doc.setdefault("buttons", {})["backend"] = "sim"
    doc.setdefault("speech", {})["backend"] = "recording"
    doc["speech"].pop("recording_path", None)
    return config_from_dict(doc, str(base) if base is not None and base.is_file() else "<config>")


def default_sim_config() -> Path | None:
    """``examples/sim.toml`` of a source checkout, if there is one."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "examples" / "sim.toml"
        if cand.is_file():
            return cand
    return None


def build_daemon(cfg: Any) -> Any:
    """The Navigator the daemon itself would build from ``cfg``."""
    from uwbnav.daemon.wiring import build_navigator

    nav = build_navigator(cfg)
    return nav[0] if isinstance(nav, tuple) else nav


def room_occupancy(navmap: Any, layout: Any = None) -> Occupancy:
    """The true room of a map: its obstacles, with furniture heights when a layout is known.

    ``layout`` is a :class:`uwbnav.planning.Layout` or the map YAML path, whose folder's
    ``layout.yaml`` is used when it renders to exactly this map.
    """
    occ = Occupancy.from_navmap(navmap)
    if isinstance(layout, str | Path):
        lp = Path(layout).parent / "layout.yaml"
        if not lp.is_file():
            return occ
        from uwbnav.planning import Layout

        try:
            layout = Layout.load(lp)
        except (OSError, ValueError):
            return occ
    return occ.with_layout_heights(layout) if layout is not None else occ


# ---------------------------------------------------------------------- the trip


def run_trial(spec: TrialSpec, *, timeout_s: float | None = None) -> TrialResult:
    """Run one seeded trip and return what happened (deterministic for a given spec)."""
    from uwbnav.daemon.wiring import build_speech_channel
    from uwbnav.planning import RoutePlanner, load_map

    # a fifth stream for the install survey leaves the first four as they were without one
    rng_world, rng_radio, rng_imu, rng_walker, rng_survey = make_rngs(spec.seed, 5)
    base_cfg = _sim_config(spec.map_path, spec.config_path)
    planning = base_cfg.params["planning"]
    params = world_params(base_cfg, spec.person)

    with tempfile.TemporaryDirectory(prefix="uwbnav-sim-") as tmp:
        world_map = load_map(spec.map_path)
        daemon_path = Path(spec.map_path)
        moved: Any = None
        if spec.scenario == "rearranged":
            moved, world_path = _rearrange(spec, rng_world, Path(tmp) / "world")
            world_map = load_map(world_path)
            if spec.map_update == "before":
                daemon_path = world_path
            else:
                # The daemon watches its own copy of the original map; mid-trip the copy is
                # overwritten with the new layout, as an admin would save an edited map.
                shutil.copytree(Path(spec.map_path).parent, Path(tmp) / "daemon")
                daemon_path = Path(tmp) / "daemon" / Path(spec.map_path).name
        cfg = (
            base_cfg
            if daemon_path == Path(spec.map_path)
            else _sim_config(str(daemon_path), spec.config_path)
        )
        nav = build_daemon(cfg)
        world_occ = room_occupancy(world_map, moved if moved is not None else Path(spec.map_path))
        map_occ = Occupancy.from_navmap(nav.navmap)
        arrival_radius_m = float(nav.guide.params.arrival_radius_m)
        optimal = optimal_walk(RoutePlanner(world_map, params=planning), arrival_radius_m)
        start, dest, optimal_m = sample_trip(
            rng_world, world_occ, map_occ, nav.navmap, optimal, params.body_radius_m
        )
        walker = Walker(start[0], start[1], start_bearing_deg(rng_walker), params.walker, rng_walker)
        anchors = list(world_map.anchors)
        world = SimWorld(
            world_occ,
            anchors,
            walker,
            params,
            radio_rng=rng_radio,
            imu_rng=rng_imu,
            speech=build_speech_channel(cfg),
        )
        trip = Trip(
            dest,
            optimal_m,
            arrival_radius_m,
            limit_s=timeout_s if timeout_s is not None else trip_timeout_s(optimal_m),
        )
        installed = False
        if spec.calibrated:
            nav.positioner.calibration = _install_calibration(
                world, nav.navmap, params.tag_height_m, rng_survey
            )
            installed = nav.positioner.calibration is not None
        if getattr(cfg.uwb, "anchor_select", "bridge") == "map":  # the bridge option (docs/positioning.md)
            world.anchor_request = lambda: nav.positioner.preferred_anchors()
        if spec.ideal_fixes_lag_s is not None:
            from uwbnav.sim.ideal_fixes import IdealFixes

            nav.positioner = IdealFixes(nav.positioner, lambda: walker.xy, spec.ideal_fixes_lag_s)
        change: _MapChangePlan | None = None
        if spec.map_update == "during" and moved is not None:
            from uwbnav.daemon.mapwatch import MapWatcher

            watch_s = float(cfg.map.watch_interval_s)
            changed = np.argwhere(np.asarray(world_map.grid, bool) != np.asarray(nav.navmap.grid, bool))
            change = _MapChangePlan(
                at_walked_m=float(rng_world.uniform(0.1, 0.35)) * optimal_m,
                write=lambda: moved.save(daemon_path.parent, daemon_path.stem),
                watcher=MapWatcher(daemon_path, load_map, navmap=nav.navmap, interval_s=watch_s),
                changed_xy=np.array([world_occ.cell_centre(int(r), int(c)) for r, c in changed])
                if len(changed)
                else np.zeros((0, 2)),
                # the watcher needs up to two polls (change seen, then settled) before it reloads
                notice_m=CHANGE_NOTICE_M + walker.speed_mps * 2.0 * watch_s,
            )
        result = _run(spec, nav, world, trip, change)
        result.map_occ = map_occ
        result.calibrated = installed
        return result


def _install_calibration(world: SimWorld, navmap: Any, tag_height_m: float, rng: np.random.Generator) -> Any:
    """The installer's survey (sim/install.py) at a point that sees every anchor.

    ``None`` when ``uwbnav calibrate`` refuses the survey (its plausibility checks: offsets that
    contradict each other, an anchor with too few ranges): the installation then runs
    uncalibrated, as a real one does until the installer sorts it out, and the trip says so
    (:attr:`TrialResult.calibrated`) instead of ending the whole batch.
    """
    from uwbnav.errors import CalibrationError
    from uwbnav.sim.install import survey_calibration, survey_point

    xs = [a.x_m for a in world.anchors]
    ys = [a.y_m for a in world.anchors]
    centre = (sum(xs) / len(xs), sum(ys) / len(ys))
    cands = [centre, *((float(d.x_m), float(d.y_m)) for d in navmap.destinations)]
    cands = [c for c in cands if world.occupancy.clearance_m(*c) >= 0.5] or cands
    at = survey_point(world.radio, cands, tag_height_m)
    try:
        return survey_calibration(world.radio, at, tag_height_m, rng)
    except CalibrationError:
        return None


@dataclass
class _MapChangePlan:
    at_walked_m: float
    write: Callable[[], Any]
    watcher: Any
    changed_xy: Any = None  # (n, 2) centres of the cells the rearrangement changed
    notice_m: float = 0.0
    written_t: float | None = None
    next_poll_t: float = 0.0

    def due(self, walked_m: float, xy: tuple[float, float]) -> bool:
        """Write the new map now: the walked share is reached, or a changed cell is getting close."""
        return walked_m >= self.at_walked_m or self.near(xy)

    def near(self, xy: tuple[float, float]) -> bool:
        """A changed cell is within the notice distance of ``xy``.

        Before the trip starts this is checked at the start point: a walker who starts that
        close cannot learn of a change made once they walk in time, so it is written while
        they wait at the start and the watcher's reload lands as the trip begins.
        """
        pts = self.changed_xy
        if pts is None or not len(pts):
            return False
        d2 = (pts[:, 0] - xy[0]) ** 2 + (pts[:, 1] - xy[1]) ** 2
        return bool(d2.min() <= self.notice_m**2)


def _rearrange(spec: TrialSpec, rng: np.random.Generator, out_dir: Path) -> tuple[Any, Path]:
    """Move the furniture of the map's layout; returns the moved layout and its saved map YAML."""
    from uwbnav.errors import MapError
    from uwbnav.planning import Layout

    layout_path = Path(spec.map_path).parent / "layout.yaml"
    if not layout_path.is_file():
        raise MapError(f"{spec.map_path}: the rearranged scenario needs a layout.yaml beside the map")
    # Layout.rearranged takes a random.Random; seed one from the trial's world stream.
    moved = Layout.load(layout_path).rearranged(random.Random(int(rng.integers(2**62))))
    name = Path(spec.map_path).stem
    out_dir.mkdir(parents=True, exist_ok=True)
    saved = moved.save(out_dir, name)
    return moved, Path(saved) if saved else out_dir / f"{name}.yaml"


def _run(
    spec: TrialSpec, nav: Any, world: SimWorld, trip: Trip, change: _MapChangePlan | None
) -> TrialResult:
    walker = world.walker
    dest = trip.destination
    says: list[Spoken] = []
    fixes: list[tuple[float, float, float, bool, float]] = []
    routes: list[Route] = []
    statuses: list[Status] = []
    est: list[tuple[float, float] | None] = [None]

    def handle(outs: list[Any]) -> None:
        for o in outs:
            if isinstance(o, Fix):
                fixes.append((o.t, o.x_m, o.y_m, o.valid, o.error_m))
                if o.valid:
                    est[0] = (o.x_m, o.y_m)
            elif isinstance(o, Say):
                says.append(Spoken(o.t, o.command, o.text, walker.xy, est[0], o.tone))
                world.hear(o)
            elif isinstance(o, Route):
                routes.append(o)
            elif isinstance(o, Status):
                statuses.append(o)

    t = 0.0
    map_changed_t: float | None = None
    while True:
        t = round(t + STEP_S, 6)
        for rec in world.advance(t):
            handle(nav.feed(rec))
        handle(nav.tick(t))
        if trip.started_t is None and t >= SETTLE_S:
            trip.start(t, world)
            handle(nav.navigate_to(t, dest.name))
        if world.collision is not None:
            outcome = "collision"
            break
        if change is not None and map_changed_t is None:
            if change.written_t is None and (
                change.near(walker.xy)
                if trip.started_t is None
                else change.due(trip.walked_m(world), walker.xy)
            ):
                change.write()
                change.written_t = t
            if t >= change.next_poll_t:
                # The daemon's map watcher: poll every interval, reload on a settled change.
                change.next_poll_t = t + change.watcher.interval_s
                got = change.watcher.poll()
                if got is not None and got.accepted:
                    map_changed_t = t
                    handle(nav.reload_map(t, got.navmap))
        ended = trip.ended(t, world, no_route=any(r.reason == "unreachable" for r in routes[-1:]))
        if ended is not None:
            outcome = ended
            break
    walked = trip.walked_m(world)
    optimal_m = trip.optimal_m
    col = world.collision
    return TrialResult(
        seed=spec.seed,
        scenario=spec.scenario,
        map_update=spec.map_update,
        destination=dest.name,
        start_xy=(world.track[0][1], world.track[0][2]),
        goal_xy=(float(dest.x_m), float(dest.y_m)),
        success=outcome == "arrived",
        outcome=outcome,
        collision=col is not None,
        time_s=trip.elapsed_s(t),
        walked_m=walked,
        optimal_m=optimal_m,
        path_ratio=walked / optimal_m if optimal_m > 0 else math.nan,
        arrival_error_m=trip.arrival_error_m,
        says=says,
        track=list(world.track),
        fixes=fixes,
        routes=routes,
        statuses=statuses,
        map_changed_t=map_changed_t,
        collision_xy=(col.x_m, col.y_m) if col else None,
        counters=dict(world.radio.counters),
        person=spec.person,
        speed_mps=walker.speed_mps,
        heard=sum(1 for h in world.heard if h.t >= (trip.started_t if trip.started_t is not None else 0.0)),
        world=world.occupancy,
        anchors=[(a.id, a.x_m, a.y_m) for a in world.anchors],
    )
