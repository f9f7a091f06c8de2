"""The daemon's TOML configuration: one schema, validated once at start (docs/config.md).

Every key is declared once below with its type, default, unit and the reason for the default;
the tunables sections ``[positioning]``, ``[planning]`` and ``[guidance]`` are the fields of
``PositioningParams`` / ``PlanningParams`` / ``GuidanceParams`` by name, checked against each
field's ``metadata`` (``unit``, ``min``, ``max``, ``doc``). A problem is a :class:`ConfigError`
whose message names the file, ``section.key`` and the offending value, so an admin can fix the
file from the one line ``uwbnav`` prints. Core functions never see this object: the wiring turns
it into plain parameters.

Relative paths are resolved against the config file's directory. Empty directory keys fall back
to systemd's ``$STATE_DIRECTORY`` / ``$LOGS_DIRECTORY`` / ``$CACHE_DIRECTORY`` and then to
``~/.local/state/uwbnav``.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import importlib
import math
import os
import tomllib
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uwbnav.errors import ConfigError

#: Where `uwbnav run` looks when no --config is given (the install script writes it).
DEFAULT_CONFIG_PATH = "/etc/uwbnav/config.toml"

UWB_BACKENDS = ("uart", "dwm1001-shell", "dwm1001-tlv", "spi", "replay", "sim")
IMU_BACKENDS = ("bno055", "replay", "sim")
BUTTON_BACKENDS = ("gpio", "replay", "sim", "none")
SPEECH_BACKENDS = ("aplay", "console", "recording")

#: The tunables sections and the dataclass each maps onto, field by field.
PARAM_SECTIONS: dict[str, tuple[str, str]] = {
    "positioning": ("uwbnav.positioning.params", "PositioningParams"),
    "planning": ("uwbnav.planning.params", "PlanningParams"),
    "guidance": ("uwbnav.guidance.params", "GuidanceParams"),
}


@dataclass(frozen=True, slots=True)
class Key:
    """One config key: ``kind`` is bool | int | float | str | path | table (str → str)."""

    name: str
    kind: str
    default: Any
    unit: str = ""
    doc: str = ""
    choices: tuple[str, ...] = ()
    min: float | None = None
    max: float | None = None
    plugin: bool = False  # a backend key: also accepts "package.module:factory"


def _k(name: str, kind: str, default: Any, unit: str = "", doc: str = "", **kw: Any) -> Key:
    return Key(name, kind, default, unit, doc, **kw)


# One key per line reads as a table, so the formatter keeps out.
# fmt: off
SCHEMA: dict[str, tuple[Key, ...]] = {
    "daemon": (
        _k("lang", "str", "en", "", "language of everything spoken (a code the phrase catalog has: en, vi)"),
        _k("state_dir", "path", "", "", "persistent state (IMU calibration); empty: $STATE_DIRECTORY, else ~/.local/state/uwbnav"),
        _k("tick_hz", "float", 10.0, "Hz", "rate of Navigator.tick: staleness and repeat timers need ~10 Hz, a Pi 4 idles at it", min=1.0, max=50.0),
        _k("ready_tone", "bool", True, "", "play a beep when start-up is done, so the wearer knows the helmet is ready"),
        _k("stop_timeout_s", "float", 1.5, "s", "SIGTERM/SIGINT: budget for the whole shutdown (speech cut, tasks, sources) before the log is closed; 1.5 s keeps the exit under 2 s, the unit's TimeoutStopSec is 5 s", min=0.1, max=4.0),
    ),
    "map": (
        _k("path", "path", "", "", "the map YAML (ROS map_server) with destinations and anchors; required"),
        _k("anchors", "path", "", "", "an anchors.json that overrides the map's anchors; empty: use the map's"),
        _k("watch", "bool", True, "", "reload the map when its files change on disk (furniture moved)"),
        _k("watch_interval_s", "float", 2.0, "s", "how often the map files are checked; a stat() every 2 s costs nothing", min=0.1, max=300.0),
    ),
    "uwb": (
        _k("backend", "str", "uart", "", "range source", choices=UWB_BACKENDS, plugin=True),
        _k("port", "str", "/dev/serial0", "", "serial port or pyserial URL (socket://, loop://); prefer /dev/serial/by-id/... for USB"),
        _k("baud", "int", 115200, "baud", "the arduino-dw1000 and DWM1001 default", min=1200, max=4_000_000),
        _k("anchor_ids", "table", {}, "", 'uart: short address (hex as printed) → anchor id, e.g. {"1786" = "A1"}; empty: the address is the id'),
        _k("calibration", "path", "", "", "per-anchor range offsets from `uwbnav calibrate`; empty: none"),
        _k("tag_height_m", "float", 0.0, "m", "height of the tag above the floor for 2-D solves (coplanar anchors); 0: estimated below the anchor plane from the ranges", min=0.0, max=3.0),
        _k("method", "str", "filter", "", "positioning method", choices=("filter", "robust", "ls")),
        _k("anchor_select", "str", "map", "", "map: tell the bridge which anchors to range with (nearby, in line of sight on the map; docs/positioning.md; firmware without the option ignores it); bridge: leave the choice to the tag firmware (DWM1001 PANS always chooses itself)", choices=("map", "bridge")),
        _k("spi_bus", "int", 0, "", "spi: bus of the DWM1000 probe", min=0, max=6),
        _k("spi_device", "int", 0, "", "spi: chip select", min=0, max=3),
        _k("replay_path", "path", "", "", "replay: the range or session log to play"),
        _k("replay_speed", "float", 1.0, "×", "replay: 1 = recorded pace", min=0.01, max=1000.0),
        _k("replay_loop", "bool", False, "", "replay: start the log again when it ends (soak tests, demos)"),
        _k("stale_after_s", "float", 2.0, "s", "no range for this long: announced once and the source reopened (5+ ranging rounds)", min=0.2, max=60.0),
    ),
    "imu": (
        _k("backend", "str", "bno055", "", "heading source", choices=IMU_BACKENDS, plugin=True),
        _k("i2c_bus", "int", 1, "", "bno055: /dev/i2c-N (3 for the i2c-gpio overlay, docs/devices.md)", min=0, max=20),
        _k("address", "int", 0x28, "", "bno055: I2C address (0x28 with ADR low, 0x29 high)", min=0x08, max=0x77),
        _k("mode", "str", "ndof", "", "bno055 fusion mode: ndof (absolute), imu (no magnetometer, drifts), compass", choices=("ndof", "imu", "compass")),
        _k("rate_hz", "float", 20.0, "Hz", "bno055: heading samples per second (fusion runs at 100 Hz)", min=1.0, max=100.0),
        _k("axis_remap", "str", "P1", "", "bno055: axis-remap placement preset P0..P7 (datasheet §3.4; P1 is the chip default): pick the one that makes remapped Z point up and X forward on the helmet (docs/devices.md)", choices=("P0", "P1", "P2", "P3", "P4", "P5", "P6", "P7")),
        _k("heading_offset_deg", "float", 0.0, "°", "raw sensor heading + this = map bearing (measure once per building)", min=-360.0, max=360.0),
        _k("calibration_file", "path", "", "", "bno055: saved calibration profile; empty: <state_dir>/bno055-calibration.json"),
        _k("replay_path", "path", "", "", "replay: a session log with heading lines"),
        _k("replay_speed", "float", 1.0, "×", "replay: 1 = recorded pace", min=0.01, max=1000.0),
        _k("replay_loop", "bool", False, "", "replay: start again when the log ends"),
        _k("stale_after_s", "float", 2.0, "s", "no heading for this long: announced once and the source reopened", min=0.2, max=60.0),
    ),
    "buttons": (
        _k("backend", "str", "gpio", "", "button source", choices=BUTTON_BACKENDS, plugin=True),
        _k("select_pin", "int", 17, "BCM", "gpio: the select button, wired to GND (pull-up)", min=0, max=27),
        _k("start_pin", "int", 27, "BCM", "gpio: the start button", min=0, max=27),
        _k("cancel_pin", "int", 22, "BCM", "gpio: the cancel button", min=0, max=27),
        _k("bounce_time_s", "float", 0.05, "s", "gpio: debounce; gpiozero's default is none at all", min=0.0, max=1.0),
        _k("hold_time_s", "float", 1.5, "s", "gpio: a press this long is a hold (long press: repeat, where am I, help)", min=0.2, max=10.0),
        _k("replay_path", "path", "", "", "replay: a session log with button lines"),
        _k("replay_speed", "float", 1.0, "×", "replay: 1 = recorded pace", min=0.01, max=1000.0),
    ),
    "speech": (
        _k("backend", "str", "aplay", "", "speech sink", choices=SPEECH_BACKENDS, plugin=True),
        _k("device", "str", "", "", "aplay: ALSA device, e.g. plughw:CARD=Headphones,DEV=0; empty: default"),
        _k("voice", "str", "", "", "espeak-ng voice; empty: the one for daemon.lang"),
        _k("rate_wpm", "int", 160, "wpm", "speaking rate; a little slower than espeak's 175 for instructions on the move", min=80, max=400),
        _k("cache_dir", "path", "", "", "pre-rendered prompt WAVs; empty: $CACHE_DIRECTORY, else <state_dir>/cache"),
        _k("chime", "bool", True, "", "a short tone before each instruction (Wayfindr sound design)"),
        _k("recording_path", "path", "", "", "recording: also write the spoken lines to this JSON Lines file; empty: keep in memory"),
    ),
    "log": (
        _k("dir", "path", "", "", "session logs; empty: $LOGS_DIRECTORY, else <state_dir>/logs"),
        _k("max_file_mb", "float", 20.0, "MB", "rotate a session file at this size (~1 h of walking)", min=0.1, max=2000.0),
        _k("max_total_mb", "float", 500.0, "MB", "delete the oldest session files above this total (~a day of walking)", min=1.0, max=100_000.0),
        _k("fsync_interval_s", "float", 1.0, "s", "fsync at least this often: a power cut loses at most this much", min=0.05, max=1.0),
    ),
    "status_page": (
        _k("enabled", "bool", False, "", "serve the read-only status page (the unit then needs AF_INET in RestrictAddressFamilies)"),
        _k("host", "str", "127.0.0.1", "", "listen address; loopback keeps it on the Pi (reach it with ssh -L)"),
        _k("port", "int", 8765, "", "TCP port", min=1, max=65535),
        _k("token", "str", "", "", "access token (>= 16 characters), required with allow_remote"),
        _k("allow_remote", "bool", False, "", "allow a non-loopback host (then a token is required)"),
        _k("rate_hz", "float", 5.0, "Hz", "frames per second sent to each browser: smooth enough to watch a walker, ~nothing for the Pi", min=0.2, max=50.0),
    ),
    "sim": (
        _k("seed", "int", 0, "", "random seed of the simulated walker and radio", min=0, max=2**31 - 1),
        _k("speed", "float", 1.0, "×", "simulated time per real second: 1 = real time, like the helmet", min=0.1, max=100.0),
        _k("pause_s", "float", 3.0, "s", "buttons sim: wait between arriving and choosing the next destination", min=0.0, max=600.0),
        _k("trips", "int", 0, "", "buttons sim: stop starting trips after this many; 0 = until stopped", min=0, max=1_000_000),
        _k("person", "str", "default", "", "who walks: a simulated person preset (docs/simulation.md \"People\")", choices=("default", "stress", "quarter", "slow")),
    ),
}
# fmt: on


class Section(Mapping[str, Any]):
    """The validated values of one section; keys are also attributes (``cfg.uwb.port``)."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: dict[str, Any]) -> None:
        self._name = name
        self._values = dict(values)

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"config section [{self._name}] has no key {key!r}") from None

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Section({self._name!r}, {self._values!r})"


@dataclass(frozen=True)
class Config:
    """A validated configuration. ``params`` holds the three ``*Params`` instances by section."""

    path: Path
    sections: dict[str, Section]
    params: dict[str, Any]
    raw_sha256: str = ""

    def __getattr__(self, name: str) -> Section:
        sections = object.__getattribute__(self, "sections")
        if name in sections:
            return sections[name]
        raise AttributeError(name)

    @property
    def base_dir(self) -> Path:
        """Directory relative paths were resolved against."""
        return self.path.parent

    @property
    def state_dir(self) -> Path:
        """Resolved state directory."""
        return _dir_or_default(self.sections["daemon"]["state_dir"], "STATE_DIRECTORY", None)

    @property
    def log_dir(self) -> Path:
        """Resolved session-log directory."""
        return _dir_or_default(self.sections["log"]["dir"], "LOGS_DIRECTORY", self.state_dir / "logs")

    @property
    def cache_dir(self) -> Path:
        """Resolved cache directory (pre-rendered speech)."""
        return _dir_or_default(
            self.sections["speech"]["cache_dir"], "CACHE_DIRECTORY", self.state_dir / "cache"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values of every section (paths as strings), for logs and ``check``."""
        out: dict[str, Any] = {}
        for name, sec in self.sections.items():
            out[name] = {k: (str(v) if isinstance(v, Path) else v) for k, v in sec.items()}
        for name, p in self.params.items():
            out[name] = dataclasses.asdict(p)
        return out


def _dir_or_default(value: Path | None, env: str, fallback: Path | None) -> Path:
    if value:
        return Path(value)
    if os.environ.get(env):
        return Path(os.environ[env].split(":")[0])
    if fallback is not None:
        return fallback
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "uwbnav"


def params_class(section: str) -> type | None:
    """The ``*Params`` dataclass a tunables section maps onto, or None if that layer is absent."""
    modname, clsname = PARAM_SECTIONS[section]
    try:
        mod = importlib.import_module(modname)
    except ImportError:
        return None
    return getattr(mod, clsname, None)


def param_keys(section: str) -> tuple[Key, ...]:
    """The tunables of a section as schema keys, from the dataclass fields and their metadata."""
    cls = params_class(section)
    if cls is None:
        return ()
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        md = f.metadata or {}
        kind = _kind_of(hints.get(f.name))
        default = f.default if f.default is not dataclasses.MISSING else None
        if default is None and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        out.append(
            Key(
                f.name,
                kind,
                default,
                str(md.get("unit", "")),
                str(md.get("doc", "")),
                tuple(md.get("choices", ())),
                md.get("min"),
                md.get("max"),
            )
        )
    return tuple(out)


def _kind_of(tp: Any) -> str:
    if tp is bool:
        return "bool"
    if tp is int:
        return "int"
    if tp is float:
        return "float"
    if tp is str:
        return "str"
    origin = typing.get_origin(tp)
    if origin in (tuple, list):
        return "list"
    return "any"


def _type_name(kind: str) -> str:
    return {
        "bool": "true or false",
        "int": "an integer",
        "float": "a number",
        "str": "a string",
        "path": "a path string",
        "table": "a table of strings",
        "list": "an array",
    }.get(kind, kind)


def _check(where: str, key: Key, value: Any, base_dir: Path) -> Any:
    """Validate and convert one value; raises ConfigError naming ``where`` (file: section.key)."""
    shown = f"{where} = {value!r}"
    kind = key.kind
    if kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{shown}: expected {_type_name(kind)}")
        return value
    if kind in ("int", "float"):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(
                f"{shown}: expected {_type_name(kind)}" + (f" ({key.unit})" if key.unit else "")
            )
        if kind == "int" and not isinstance(value, int):
            raise ConfigError(f"{shown}: expected {_type_name(kind)}")
        if not math.isfinite(value):
            raise ConfigError(f"{shown}: must be a finite number")
        unit = f" {key.unit}" if key.unit else ""
        if key.min is not None and value < key.min:
            raise ConfigError(f"{shown}: must be at least {key.min}{unit}")
        if key.max is not None and value > key.max:
            raise ConfigError(f"{shown}: must be at most {key.max}{unit}")
        return float(value) if kind == "float" else int(value)
    if kind in ("str", "path"):
        if not isinstance(value, str):
            raise ConfigError(f"{shown}: expected {_type_name(kind)}")
        if key.choices and value not in key.choices and not (key.plugin and ":" in value):
            raise ConfigError(f"{shown}: must be one of {', '.join(key.choices)}")
        if kind == "path":
            if not value:
                return None
            p = Path(os.path.expandvars(os.path.expanduser(value)))
            return Path(os.path.normpath(p if p.is_absolute() else base_dir / p))
        return value
    if kind == "table":
        if not isinstance(value, dict) or not all(isinstance(v, str | int) for v in value.values()):
            raise ConfigError(f"{shown}: expected {_type_name(kind)}")
        return {str(k): str(v) for k, v in value.items()}
    if kind == "list":
        if not isinstance(value, list):
            raise ConfigError(f"{shown}: expected {_type_name(kind)}")
        # The tunables' lists are lists of numbers in the field's unit, bounded like a scalar.
        element = dataclasses.replace(key, kind="float")
        return tuple(_check(f"{where}[{i}]", element, v, base_dir) for i, v in enumerate(value))
    return value


def _unknown(where: str, name: str, known: list[str]) -> ConfigError:
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
    return ConfigError(f"{where}: unknown key{hint}")


def load_config(path: str | Path) -> Config:
    """Read and validate a config file; raises :class:`ConfigError` with one actionable line."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError as e:
        raise ConfigError(f"{p}: no such config file") from e
    except IsADirectoryError as e:
        raise ConfigError(f"{p}: is a directory, expected a .toml config file") from e
    except OSError as e:
        raise ConfigError(f"{p}: cannot read ({e.strerror or e})") from e
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ConfigError(f"{p}: not UTF-8 text ({e.reason} at byte {e.start})") from e
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML ({e})") from e
    return config_from_dict(doc, p, raw_sha256=hashlib.sha256(raw).hexdigest())


def config_from_dict(doc: dict[str, Any], path: str | Path = "<config>", *, raw_sha256: str = "") -> Config:
    """Validate an already parsed TOML document (tests and tools build configs this way)."""
    p = Path(path)
    base_dir = p.parent.resolve() if str(path) != "<config>" else Path.cwd()
    known_sections = list(SCHEMA) + list(PARAM_SECTIONS)
    for name, body in doc.items():
        if name not in known_sections:
            close = difflib.get_close_matches(name, known_sections, n=1)
            hint = f"did you mean [{close[0]}]?" if close else f"known: {', '.join(known_sections)}"
            raise ConfigError(f"{p}: [{name}]: unknown section ({hint})")
        if not isinstance(body, dict):
            raise ConfigError(f"{p}: {name} = {body!r}: expected a [{name}] table")
    sections: dict[str, Section] = {}
    for name, keys in SCHEMA.items():
        body = doc.get(name, {})
        by_name = {k.name: k for k in keys}
        for k in body:
            if k not in by_name:
                raise _unknown(f"{p}: {name}.{k}", k, list(by_name))
        values = {}
        for key in keys:
            v = body.get(key.name, key.default)
            values[key.name] = _check(f"{p}: {name}.{key.name}", key, v, base_dir)
        sections[name] = Section(name, values)
    params: dict[str, Any] = {}
    for name in PARAM_SECTIONS:
        params_obj = _build_params(name, doc.get(name, {}), p)
        if params_obj is not None:
            params[name] = params_obj
    _one_body_radius(params, doc, p)
    cfg = Config(p, sections, params, raw_sha256)
    _cross_check(cfg)
    return cfg


def _build_params(section: str, body: dict[str, Any], p: Path) -> Any:
    cls = params_class(section)
    if cls is None:
        if body:
            raise ConfigError(f"{p}: [{section}]: this build has no {PARAM_SECTIONS[section][1]}")
        return None
    keys = {k.name: k for k in param_keys(section)}
    kwargs = {}
    for k, v in body.items():
        if k not in keys:
            raise _unknown(f"{p}: {section}.{k}", k, list(keys))
        kwargs[k] = _check(f"{p}: {section}.{k}", keys[k], v, p.parent)
    try:
        return cls(**kwargs)
    except ConfigError as e:
        raise ConfigError(f"{p}: {e}") from e
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{p}: [{section}]: {e}") from e


def _one_body_radius(params: dict[str, Any], doc: Mapping[str, Any], p: Path) -> None:
    """The walker's body has one radius: ``planning.body_radius_m``; guidance gets the same value.

    ``guidance.body_radius_m`` may be left out (it follows planning) or repeat planning's value;
    a different one is an error rather than a route and a safety check sized for two bodies.
    """
    plan, guide = params.get("planning"), params.get("guidance")
    if plan is None or guide is None or not hasattr(guide, "body_radius_m"):
        return
    given = doc.get("guidance", {}).get("body_radius_m")
    if given is not None and given != plan.body_radius_m:
        raise ConfigError(
            f"{p}: guidance.body_radius_m = {given!r} differs from planning.body_radius_m = "
            f"{plan.body_radius_m!r}: the body has one radius; set it as planning.body_radius_m"
        )
    if guide.body_radius_m != plan.body_radius_m:
        try:
            params["guidance"] = dataclasses.replace(guide, body_radius_m=plan.body_radius_m)
        except ValueError as e:  # ConfigError: outside the range guidance can work with
            raise ConfigError(f"{p}: planning.body_radius_m = {plan.body_radius_m!r}: {e}") from e


def _cross_check(cfg: Config) -> None:
    p = cfg.path
    if cfg.map.path is None:
        raise ConfigError(f"{p}: map.path: required (the map YAML with destinations and anchors)")
    for section in ("uwb", "imu", "buttons"):
        sec = cfg.sections[section]
        if sec["backend"] == "replay" and sec["replay_path"] is None:
            raise ConfigError(f'{p}: {section}.replay_path: required when {section}.backend = "replay"')
    if cfg.log.max_total_mb < 2 * cfg.log.max_file_mb:
        raise ConfigError(
            f"{p}: log.max_total_mb = {cfg.log.max_total_mb}: must be at least twice "
            f"log.max_file_mb ({cfg.log.max_file_mb}) so rotation keeps the previous part"
        )
    pins = {cfg.buttons.select_pin, cfg.buttons.start_pin, cfg.buttons.cancel_pin}
    if cfg.buttons.backend == "gpio" and len(pins) != 3:
        raise ConfigError(
            f"{p}: buttons.select_pin/start_pin/cancel_pin: the three buttons need three different pins"
        )


def all_keys() -> dict[str, tuple[Key, ...]]:
    """Every key of every section, tunables included (for docs/config.md and `check`)."""
    out = dict(SCHEMA)
    for name in PARAM_SECTIONS:
        out[name] = param_keys(name)
    return out


def render_markdown() -> str:
    """The key reference of docs/config.md, generated from the schema so it cannot drift."""
    lines = []
    for name, keys in all_keys().items():
        lines.append(f"### [{name}]\n")
        lines.append("| key | type | default | unit | range / choices | meaning |")
        lines.append("|---|---|---|---|---|---|")
        for k in keys:
            rng = ", ".join(k.choices) if k.choices else ""
            if k.min is not None or k.max is not None:
                rng = f"{_fmt(k.min)} … {_fmt(k.max)}"
            lines.append(
                f"| `{k.name}` | {k.kind} | `{_fmt(k.default)}` | {k.unit} | {rng} | {k.doc.replace('|', '/')} |"
            )
        lines.append("")
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    """A value as it is written in TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_fmt(str(k))} = {_fmt(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if v is None:
        return ""
    return str(v)


#: docs/config.md holds :func:`render_markdown` verbatim between these two lines.
DOC_BEGIN = "<!-- BEGIN: generated by uwbnav.daemon.config.render_markdown(); do not edit by hand -->"
DOC_END = "<!-- END: generated -->"


def update_markdown(path: str | Path) -> bool:
    """Replace the generated key reference in ``path`` (docs/config.md); True if it changed.

    Run ``python -m uwbnav.daemon.config docs/config.md`` after changing a key or a tunable.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    head, sep, rest = text.partition(DOC_BEGIN)
    _old, sep2, tail = rest.partition(DOC_END)
    if not sep or not sep2:
        raise ConfigError(f"{p}: the markers {DOC_BEGIN!r} and {DOC_END!r} are missing")
    new = f"{head}{DOC_BEGIN}\n\n{render_markdown()}\n{DOC_END}{tail}"
    if new == text:
        return False
    p.write_text(new, encoding="utf-8")
    return True


if __name__ == "__main__":
    import sys

    for doc in sys.argv[1:] or ["docs/config.md"]:
        print(f"{doc}: {'updated' if update_markdown(doc) else 'up to date'}")
