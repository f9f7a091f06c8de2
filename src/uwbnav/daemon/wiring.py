"""Turn a validated :class:`~uwbnav.daemon.config.Config` into running parts.

Backends are chosen by name from registry dicts (python-can's ``BACKENDS``, gpiozero's pin
factories): ``UWB_BACKENDS``, ``IMU_BACKENDS``, ``BUTTON_BACKENDS`` and ``SPEECH_BACKENDS`` map a
config name to a factory ``(cfg, clock) -> source`` (``(cfg) -> speaker``) that imports its
driver lazily, so a PC without smbus2/spidev/gpiozero pins still builds the simulated and replay
configs. A backend value of the form ``"package.module:factory"`` loads a third-party (or test)
factory with the same signature.

Backends that are not drivers plug in from above: a :class:`Backend` registered under its name
with :func:`register_backend`, or found through the ``uwbnav.backends`` entry-point group (the
simulator's ``sim`` is one: ``uwbnav.sim.backend:BACKEND``). The daemon never imports them.

This is the only place that reads the config for the pure layers: they get plain parameters.
"""

from __future__ import annotations

import datetime as dt
import importlib
import importlib.metadata
import logging
import time
from collections.abc import AsyncIterator, Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uwbnav import __version__
from uwbnav.daemon.app import App, AppClock, SourceSpec
from uwbnav.daemon.config import Config
from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.errors import ConfigError
from uwbnav.records import Record

log = logging.getLogger(__name__)

SourceFactory = Callable[[Config, Clock], RecordSource]


# ---------------------------------------------------------------------------- the core


def build_catalog(cfg: Config) -> Any:
    """The message catalog, with ``daemon.lang`` checked against its languages."""
    from uwbnav.guidance import Catalog

    catalog = Catalog.load()
    if cfg.daemon.lang not in catalog.languages:
        raise ConfigError(
            f"{cfg.path}: daemon.lang = {cfg.daemon.lang!r}: no such language in the phrase catalog "
            f"(available: {', '.join(catalog.languages)})"
        )
    return catalog


def build_anchors(cfg: Config, navmap: Any) -> list[Any]:
    """``map.anchors`` if set, else the anchors the map file carries."""
    from uwbnav.anchors import load_anchors, usable_anchors

    if cfg.map.anchors is not None:
        return load_anchors(cfg.map.anchors)
    if not navmap.anchors:
        raise ConfigError(
            f"{cfg.path}: map.anchors: the map {cfg.map.path} has no anchors; give an anchors.json here"
        )
    return usable_anchors(navmap.anchors, str(cfg.map.path))


def build_navigator(cfg: Config, *, navmap: Any = None, catalog: Any = None) -> Any:
    """The :class:`~uwbnav.daemon.navigator.Navigator` for ``cfg`` (map, anchors, tunables, language)."""
    from uwbnav.daemon.navigator import Navigator
    from uwbnav.guidance import Guide, Selector
    from uwbnav.planning import RoutePlanner, load_map
    from uwbnav.positioning import Positioner, load_calibration

    navmap = navmap if navmap is not None else load_map(cfg.map.path)
    catalog = catalog if catalog is not None else build_catalog(cfg)
    lang = cfg.daemon.lang
    anchors = build_anchors(cfg, navmap)
    calibration = load_calibration(cfg.uwb.calibration) if cfg.uwb.calibration is not None else None
    if calibration is not None:
        for problem in calibration.mismatches(a.id for a in anchors):
            log.warning("uwb.calibration %s: %s", cfg.uwb.calibration, problem)
    kw: dict[str, Any] = {}
    if "positioning" in cfg.params:
        kw["params"] = cfg.params["positioning"]
    from uwbnav.positioning.mapfit import free_space_for_map

    positioner = Positioner(
        anchors,
        method=cfg.uwb.method,
        tag_height_m=cfg.uwb.tag_height_m or None,
        calibration=calibration,
        free_space=free_space_for_map(navmap),  # fixes respect the map (docs/positioning.md)
        **kw,
    )
    pkw = {"params": cfg.params["planning"]} if "planning" in cfg.params else {}
    planner = RoutePlanner(navmap, **pkw)
    from uwbnav.guidance import GuidanceParams

    guide = Guide(cfg.params.get("guidance", GuidanceParams()), catalog, lang)
    selector = Selector(navmap.destinations, catalog, lang)
    return Navigator(
        navmap,
        positioner,
        planner,
        guide,
        selector,
        catalog=catalog,
        lang=lang,
        heading_offset_deg=cfg.imu.heading_offset_deg,
        tick_s=1.0 / cfg.daemon.tick_hz,
        speech=build_speech_channel(cfg),
    )


def build_speech_channel(cfg: Config) -> Any:
    """What the configured speaker does, on a clock of its own.

    The navigator keeps one as its mirror of the speaker (guidance knows when a prompt is
    heard); the simulator gives another to the simulated person as their ears. Same voice, rate,
    language and chime as the speaker (docs/devices.md "Speech timing").
    """
    from uwbnav.drivers.speech.channel import SpeechChannel
    from uwbnav.drivers.speech.durations import PhraseDurations, default_cache_dir

    s = cfg.speech
    lang = cfg.daemon.lang
    cache = cfg.cache_dir if s.backend == "aplay" else default_cache_dir()
    durations = PhraseDurations(lang, voice=s.voice or lang, rate_wpm=s.rate_wpm, cache_dir=cache)
    return SpeechChannel(durations.duration_s, lang, pre_tone=s.chime)


# ---------------------------------------------------------------------------- sources


class LoopingSource(RecordSource):
    """Plays a finite source again and again (``replay_loop = true``): soak tests and demos."""

    def __init__(self, make: Callable[[], RecordSource], *, clock: Clock = time.monotonic) -> None:
        super().__init__(clock=clock)
        self._make = make
        self._current: RecordSource | None = None
        self._closed = False
        self.backend = "replay"

    async def records(self) -> AsyncIterator[Record]:  # type: ignore[override]
        while not self._closed:
            self._current = self._make()
            self.health = self._current.health
            n = 0
            async for rec in self._current:
                n += 1
                yield rec
            if n == 0:  # an empty log must not spin
                raise ConfigError(f"replay log {getattr(self._current, 'path', '?')} has no usable records")

    async def close(self) -> None:
        self._closed = True
        if self._current is not None:
            await self._current.close()
        await super().close()


def _replay(section: str, kind: str) -> SourceFactory:
    def make(cfg: Config, clock: Clock) -> RecordSource:
        from uwbnav.drivers.replay import LogReplaySource

        sec = cfg.sections[section]
        path = sec["replay_path"]
        if not Path(path).is_file():
            raise ConfigError(f"{cfg.path}: {section}.replay_path = {str(path)!r}: no such file")

        def one() -> RecordSource:
            return LogReplaySource(path, speed=sec["replay_speed"], kinds={kind}, clock=clock)

        if sec.get("replay_loop"):
            return LoopingSource(one, clock=clock)
        return one()

    return make


def _uart(fmt: str) -> SourceFactory:
    def make(cfg: Config, clock: Clock) -> RecordSource:
        from uwbnav.drivers.uart import UartRangeSource

        u = cfg.uwb
        return UartRangeSource(
            u.port, fmt=fmt, baudrate=u.baud, anchor_map=dict(u.anchor_ids) or None, clock=clock
        )

    return make


def _spi(cfg: Config, clock: Clock) -> RecordSource:
    from uwbnav.drivers.spi import SpiRangeSource

    return SpiRangeSource(cfg.uwb.spi_bus, cfg.uwb.spi_device, clock=clock)


def _bno055(cfg: Config, clock: Clock) -> RecordSource:
    from uwbnav.drivers.bno055 import Bno055Source

    i = cfg.imu
    return Bno055Source(
        i.i2c_bus,
        i.address,
        state_dir=cfg.state_dir,
        calibration_file=i.calibration_file,
        axis_remap=i.axis_remap,
        mode=i.mode,
        rate_hz=i.rate_hz,
        clock=clock,
    )


def _gpio_buttons(cfg: Config, clock: Clock) -> RecordSource:
    from uwbnav.drivers.buttons import GpioButtonPanel

    b = cfg.buttons
    return GpioButtonPanel(
        {"select": b.select_pin, "start": b.start_pin, "cancel": b.cancel_pin},
        bounce_s=b.bounce_time_s,
        hold_s=b.hold_time_s,
        clock=clock,
    )


UWB_BACKENDS: dict[str, SourceFactory] = {
    "uart": _uart("arduino"),
    "dwm1001-shell": _uart("dwm1001-shell"),
    "dwm1001-tlv": _uart("dwm1001-tlv"),
    "spi": _spi,
    "replay": _replay("uwb", "range"),
}
IMU_BACKENDS: dict[str, SourceFactory] = {
    "bno055": _bno055,
    "replay": _replay("imu", "heading"),
}
BUTTON_BACKENDS: dict[str, SourceFactory | None] = {
    "gpio": _gpio_buttons,
    "replay": _replay("buttons", "button"),
    "none": None,
}
REGISTRIES: dict[str, dict[str, Any]] = {"uwb": UWB_BACKENDS, "imu": IMU_BACKENDS, "buttons": BUTTON_BACKENDS}
SOURCE_SECTIONS = ("uwb", "imu", "buttons")

#: Where installed packages announce backends: ``name = "package.module:BACKEND"``.
ENTRY_POINT_GROUP = "uwbnav.backends"


@dataclass(frozen=True)
class Backend:
    """A backend that plugs into the daemon from above, under one name for several sections.

    ``sources`` maps a section (``uwb``, ``imu``, ``buttons``) to its factory ``(cfg, clock) ->
    source``. ``attach(cfg, speaker_port, clock) -> (speaker_port, clock)``, when given, runs
    once in :func:`build_app` if any source of the config uses this backend: the simulator's
    world listens to the speaker through it and, off real time, lends the App its clock.
    """

    sources: Mapping[str, SourceFactory]
    attach: Callable[[Config, Any, Callable[[], float]], tuple[Any, Callable[[], float]]] | None = None
    description: str = field(default="", compare=False)


_REGISTERED: dict[str, Backend] = {}


def register_backend(name: str, backend: Backend) -> None:
    """Make ``name`` a backend value of the sections ``backend.sources`` names."""
    unknown = set(backend.sources) - set(SOURCE_SECTIONS)
    if unknown:
        raise ValueError(f"backend {name!r}: no such source section(s) {', '.join(sorted(unknown))}")
    _REGISTERED[name] = backend


def find_backend(name: str) -> Backend | None:
    """The registered backend ``name``, loading it from the ``uwbnav.backends`` entry points if needed."""
    if name not in _REGISTERED:
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP, name=name):
            got = ep.load()
            if not isinstance(got, Backend):
                raise ConfigError(f"entry point {ep.value!r} ({ENTRY_POINT_GROUP}) is not a Backend")
            register_backend(name, got)
            break
    return _REGISTERED.get(name)


def resolve_plugin(cfg: Config, section: str, value: str) -> Callable[..., Any]:
    """Import ``"package.module:factory"`` named by ``section.backend``."""
    modname, _, attr = value.partition(":")
    try:
        mod = importlib.import_module(modname)
        return getattr(mod, attr)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f"{cfg.path}: {section}.backend = {value!r}: cannot load it ({e})") from e


def _factory(cfg: Config, section: str) -> SourceFactory | None:
    name = cfg.sections[section]["backend"]
    if ":" in name:
        return resolve_plugin(cfg, section, name)
    if name in REGISTRIES[section]:
        return REGISTRIES[section][name]
    backend = find_backend(name)
    if backend is None or section not in backend.sources:
        raise ConfigError(
            f"{cfg.path}: {section}.backend = {name!r}: no such backend here (built in: "
            f"{', '.join(REGISTRIES[section])}; others come from packages installed with an "
            f"{ENTRY_POINT_GROUP!r} entry point)"
        )
    return backend.sources[section]


def source_specs(cfg: Config, clock: Clock) -> list[SourceSpec]:
    """How the App runs each configured source (factories, so a restart gets a fresh one)."""
    specs = []
    for section in SOURCE_SECTIONS:
        factory = _factory(cfg, section)
        if factory is None:
            continue
        sec = cfg.sections[section]
        backend = sec["backend"]
        replayed = backend == "replay"
        if replayed and not Path(sec["replay_path"]).is_file():
            # Checked here, at start, so a typo is exit 2 and not a source restarting forever.
            raise ConfigError(
                f"{cfg.path}: {section}.replay_path = {str(sec['replay_path'])!r}: no such file"
            )
        stale = sec.get("stale_after_s") if section != "buttons" else None
        specs.append(
            SourceSpec(
                name=section,
                make=(lambda f=factory: f(cfg, clock)),
                stale_after_s=stale,
                restamp=replayed,  # logs keep their own clock; the App re-times them
                finite=replayed and not sec.get("replay_loop", False),
                backend=backend,
            )
        )
    return specs


# ---------------------------------------------------------------------------- speech


def _aplay(cfg: Config) -> Any:
    from uwbnav.drivers.speech.aplay import AplaySpeaker

    s = cfg.speech
    voices = {"en": "en", "vi": "vi"}
    if s.voice:
        voices[cfg.daemon.lang] = s.voice
    return AplaySpeaker(
        cache_dir=cfg.cache_dir,
        voices=voices,
        device=s.device or None,
        rate_wpm=s.rate_wpm,
        pre_tone=s.chime,
    )


def _console(cfg: Config) -> Any:
    from uwbnav.drivers.speech.console import ConsoleSpeaker

    return ConsoleSpeaker(pre_tone=False)


def _recording(cfg: Config) -> Any:
    from uwbnav.drivers.speech.recording import RecordingSpeaker

    return RecordingSpeaker(pre_tone=cfg.speech.chime)


SPEECH_BACKENDS: dict[str, Callable[[Config], Any]] = {
    "aplay": _aplay,
    "console": _console,
    "recording": _recording,
}


def build_speaker(cfg: Config, catalog: Any = None) -> Any:
    """The configured speech sink, with the catalog's fixed phrases registered for pre-rendering."""
    name = cfg.speech.backend
    factory = resolve_plugin(cfg, "speech", name) if ":" in name else SPEECH_BACKENDS[name]
    speaker = factory(cfg)
    if catalog is not None and hasattr(speaker, "prerender"):
        speaker.prerender(catalog.fixed_phrases(cfg.daemon.lang), cfg.daemon.lang)
    return speaker


# ---------------------------------------------------------------------------- the App


def session_header(cfg: Config, navmap: Any = None) -> dict[str, Any]:
    """What the first line of each session-log part says about this run.

    ``map_sha256`` is the hash of the map's files as loaded (the same hash the ``map`` reload
    lines carry), so ``uwbnav replay`` can tell when the map changed since the run. Paths are
    absolute: ``view`` and ``replay`` find the files from any folder.
    """
    from uwbnav.daemon.mapwatch import content_hash, map_files

    return {
        "version": __version__,
        "config": str(Path(cfg.path).absolute()),
        "config_sha256": cfg.raw_sha256,
        "map": str(cfg.map.path),
        "map_sha256": content_hash(map_files(Path(cfg.map.path), navmap)),
        "lang": cfg.daemon.lang,
        "tick_hz": cfg.daemon.tick_hz,
        "backends": {s: cfg.sections[s]["backend"] for s in ("uwb", "imu", "buttons", "speech")},
    }


def attach_backends(cfg: Config, port: Any, clock: Callable[[], float]) -> tuple[Any, Callable[[], float]]:
    """Let each plugged-in backend the config uses wrap the speaker port and lend the App a clock."""
    seen: set[str] = set()
    for section in SOURCE_SECTIONS:
        name = cfg.sections[section]["backend"]
        if name in seen or name in REGISTRIES[section] or ":" in name:
            continue
        seen.add(name)
        backend = find_backend(name)
        if backend is not None and backend.attach is not None:
            port, clock = backend.attach(cfg, port, clock)
    return port, clock


def build_app(cfg: Config, *, clock: AppClock | None = None, notifier: Any = None) -> App:
    """Everything ``uwbnav run`` needs, built and validated before anything starts."""
    from uwbnav.daemon.mapwatch import MapWatcher
    from uwbnav.daemon.reload import Reloader
    from uwbnav.logs.recorder import SessionRecorder
    from uwbnav.planning import load_map

    app_clock: Callable[[], float] = clock or AppClock()
    navmap = load_map(cfg.map.path)
    catalog = build_catalog(cfg)
    nav = build_navigator(cfg, navmap=navmap, catalog=catalog)
    port: Any = SpeakerPort(build_speaker(cfg, catalog), cfg.daemon.lang)
    # A simulated person must hear what is said; off real time the App runs on simulated time.
    port, app_clock = attach_backends(cfg, port, app_clock)
    specs = source_specs(cfg, app_clock)
    # Built even without map.watch: SIGHUP re-reads the map through it.
    watcher = MapWatcher(cfg.map.path, load_map, navmap=navmap, interval_s=cfg.map.watch_interval_s)
    hub = server = None
    if cfg.status_page.enabled:
        hub, server = _status_page(cfg, navmap, getattr(nav.planner, "inflated", None))
    recorder = SessionRecorder(
        cfg.log_dir,
        max_file_bytes=int(cfg.log.max_file_mb * 1e6),
        max_total_bytes=int(cfg.log.max_total_mb * 1e6),
        fsync_interval_s=cfg.log.fsync_interval_s,
        started=dt.datetime.now(dt.UTC),
        header=session_header(cfg, navmap),
    )
    app = App(
        nav,
        specs,
        port,
        recorder,
        catalog=catalog,
        lang=cfg.daemon.lang,
        notifier=notifier,
        clock=app_clock,
        tick_hz=cfg.daemon.tick_hz,
        ready_tone=cfg.daemon.ready_tone,
        map_watcher=watcher,
        hub=hub,
        status_server=server,
        stop_timeout_s=cfg.daemon.stop_timeout_s,
        watch_map=cfg.map.watch,
        reloader=Reloader(cfg),
        request_anchors=getattr(cfg.uwb, "anchor_select", "bridge") == "map",
    )
    return app


def _status_page(cfg: Config, navmap: Any, inflated: Any) -> tuple[Any, Any]:
    from uwbnav.web import StatusHub, StatusServer, navmap_payload

    sp = cfg.status_page
    hub = StatusHub(rate_hz=sp.rate_hz)
    server = StatusServer(
        hub,
        navmap_payload(navmap, inflated, heading_offset_deg=cfg.imu.heading_offset_deg),
        host=sp.host,
        port=sp.port,
        token=sp.token or None,
        allow_remote=sp.allow_remote,
        names={k: f"{cfg.path}: status_page.{k}" for k in ("host", "port", "token", "allow_remote")},
    )
    return hub, server


class SpeakerPort:
    """Adapts a :class:`uwbnav.drivers.speech.Speaker` to what the App calls: ``say(Say)``.

    ``tone`` waits (briefly) until the tone has played, so ``READY=1`` follows the ready beep.
    """

    #: the ready tone is ~0.2 s; never hold start-up longer than this for it
    TONE_WAIT_S = 2.0

    def __init__(self, speaker: Any, lang: str) -> None:
        self.speaker = speaker
        self.lang = lang

    async def start(self) -> None:
        await self.speaker.start()

    def say(self, say: Any) -> None:
        self.speaker.say(say, self.lang)

    async def tone(self, name: str) -> None:
        import asyncio

        self.speaker.tone(name)
        deadline = time.monotonic() + self.TONE_WAIT_S
        await asyncio.sleep(0)
        while time.monotonic() < deadline and (self.speaker.playing is not None or self.speaker.pending):
            await asyncio.sleep(0.02)

    async def stop(self) -> None:
        await self.speaker.stop()

    async def close(self) -> None:
        await self.speaker.close()

    @property
    def health(self) -> Any:
        return self.speaker.health
