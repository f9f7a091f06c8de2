"""Typed records that flow between the stages, one JSON line each in a session log.

Every record is a frozen, slotted dataclass with SI units in its field names. ``to_dict`` gives
the session-log form (docs/formats.md): a ``"type"`` key plus the fields, with the contract's key
names (``range_m``, ``yaw_deg``, ``x``/``y``/``z`` for fixes). ``record_from_dict`` is the
inverse; it returns ``None`` for a ``type`` it does not know, so logs written by a newer version
still replay.

Times ``t`` are seconds: the daemon's monotonic clock live, the log's own clock on replay.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from uwbnav.errors import LogFormatError


class Priority(enum.IntEnum):
    """Speech priority: lower value is more urgent and pre-empts higher values."""

    SAFETY = 0
    ARRIVAL = 1
    TURN = 2
    INFO = 3


BUTTONS = ("select", "start", "cancel")
BUTTON_ACTIONS = ("press", "hold")


@dataclass(frozen=True, slots=True)
class Range:
    """One two-way range from the tag to one anchor."""

    TYPE: ClassVar[str] = "range"
    t: float
    anchor: str
    range_m: float
    rssi_dbm: float | None = None
    fp_power_dbm: float | None = None  # first-path power, for the NLOS power-gap test
    quality: float | None = None  # vendor quality factor 0-100 where the source gives one

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"t": self.t, "type": "range", "anchor": self.anchor, "range_m": self.range_m}
        if self.rssi_dbm is not None:
            d["rssi_dbm"] = self.rssi_dbm
        if self.fp_power_dbm is not None:
            d["rssi_fp_dbm"] = self.fp_power_dbm
        if self.quality is not None:
            d["quality"] = self.quality
        return d

    @property
    def is_plausible(self) -> bool:
        """True when the value is finite and inside what any indoor UWB link can read."""
        return math.isfinite(self.range_m) and -0.5 <= self.range_m <= 150.0


@dataclass(frozen=True, slots=True)
class Heading:
    """One IMU heading sample: the raw sensor yaw (not yet rotated into the map frame)."""

    TYPE: ClassVar[str] = "heading"
    t: float
    yaw_deg: float
    calib: tuple[int, int, int, int] | None = None  # BNO055 (sys, gyro, accel, mag), 0..3 each
    #: gravity-removed linear acceleration in the sensor's (remapped) axes, m/s² (BNO055
    #: LIA_Data); None when the source has none (older logs, recordings, other IMUs)
    lin_acc_mps2: tuple[float, float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"t": self.t, "type": "heading", "yaw_deg": self.yaw_deg}
        if self.calib is not None:
            d["calib"] = list(self.calib)
        if self.lin_acc_mps2 is not None:
            d["lin_acc_mps2"] = list(self.lin_acc_mps2)
        return d


@dataclass(frozen=True, slots=True)
class ButtonEvent:
    """A debounced button event from the helmet."""

    TYPE: ClassVar[str] = "button"
    t: float
    button: str  # "select" | "start" | "cancel"
    action: str = "press"  # "press" | "hold"

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t, "type": "button", "button": self.button, "action": self.action}


@dataclass(frozen=True, slots=True)
class Fix:
    """A position estimate in the map frame.

    ``valid`` is the honest quality flag guidance relies on: a fix that is not valid must never
    steer the user. ``error_m`` is a 1-sigma horizontal error estimate.
    """

    TYPE: ClassVar[str] = "fix"
    t: float
    x_m: float
    y_m: float
    z_m: float
    method: str  # "ls" | "robust" | "filter"
    anchors: tuple[str, ...] = ()
    residual_m: float = 0.0  # RMS range residual of the anchors used
    error_m: float = 0.0
    valid: bool = True
    planar: bool = False  # solved in 2-D with the configured tag height
    note: str = ""  # why degraded, which anchor was rejected, ...

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "type": "fix",
            "x": self.x_m,
            "y": self.y_m,
            "z": self.z_m,
            "method": self.method,
            "anchors": list(self.anchors),
            "residual_m": self.residual_m,
            "error_m": self.error_m,
            "valid": self.valid,
            "planar": self.planar,
            "note": self.note,
        }


@dataclass(frozen=True, slots=True)
class Route:
    """A planned route: simplified waypoints in the map frame, start first, goal last."""

    TYPE: ClassVar[str] = "plan"
    t: float
    goal: str
    waypoints: tuple[tuple[float, float], ...]
    length_m: float
    expanded: int = 0
    reason: str = "initial"  # "initial" | "map_change" | "off_route" | "restart" | "unreachable"
    path: tuple[tuple[float, float], ...] = field(default=(), compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "type": "plan",
            "goal": self.goal,
            "waypoints": [list(w) for w in self.waypoints],
            "length_m": self.length_m,
            "expanded": self.expanded,
            "reason": self.reason,
        }


@dataclass(frozen=True, slots=True)
class Say:
    """An instruction to speak. ``command`` is the stable id (``go_straight``, ``arrived``, ...)."""

    TYPE: ClassVar[str] = "say"
    t: float
    command: str
    text: str
    priority: Priority = Priority.INFO
    #: played as this earcon instead of the words (the chime that ends a turn); ``text`` says
    #: what it means, for logs and the console
    tone: str | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "t": self.t,
            "type": "say",
            "command": self.command,
            "text": self.text,
            "priority": int(self.priority),
        }
        if self.tone is not None:
            d["tone"] = self.tone
        return d


@dataclass(frozen=True, slots=True)
class Status:
    """A state change of a source or subsystem (``uwb``, ``imu``, ``speech``, ``map``, ...)."""

    TYPE: ClassVar[str] = "status"
    t: float
    source: str
    state: str  # "ok" | "degraded" | "lost" | "error" | free text for subsystems
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "type": "status",
            "source": self.source,
            "state": self.state,
            "detail": self.detail,
        }


Record = Range | Heading | ButtonEvent | Fix | Route | Say | Status


def _num(d: dict[str, Any], key: str, optional: bool = False) -> float | None:
    if key not in d or d[key] is None:
        if optional:
            return None
        raise LogFormatError(f"missing key {key!r}")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise LogFormatError(f"key {key!r} must be a number, got {_short(v)}")
    try:
        return float(v)
    except OverflowError:  # an integer with hundreds of digits
        raise LogFormatError(f"key {key!r} is too large a number") from None


def _short(v: Any) -> str:
    """``repr`` cut to a readable length: a message must stay one line for a damaged log."""
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def _calib(v: Any) -> tuple[int, int, int, int] | None:
    if v is None:
        return None
    if isinstance(v, int):  # a single system-calibration level
        return (v, v, v, v)
    if isinstance(v, list | tuple) and len(v) == 4 and all(isinstance(x, int) for x in v):
        return (int(v[0]), int(v[1]), int(v[2]), int(v[3]))
    raise LogFormatError(f"key 'calib' must be [sys, gyro, accel, mag], got {_short(v)}")


#: Largest linear-acceleration component a heading line may carry (m/s²): the BNO055's int16
#: register at 100 LSB per m/s² cannot hold more than 327.68, so anything beyond is damage.
LIN_ACC_MAX_MPS2 = 400.0


def _lin_acc(v: Any) -> tuple[float, float, float] | None:
    if v is None:
        return None
    if (
        isinstance(v, list | tuple)
        and len(v) == 3
        and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
    ):
        try:
            xyz = (float(v[0]), float(v[1]), float(v[2]))
        except OverflowError:
            xyz = (math.inf, 0.0, 0.0)
        if all(math.isfinite(c) and abs(c) <= LIN_ACC_MAX_MPS2 for c in xyz):
            return xyz
    raise LogFormatError(
        f"key 'lin_acc_mps2' must be [x, y, z], finite numbers within ±{LIN_ACC_MAX_MPS2:g} m/s², "
        f"got {_short(v)}"
    )


def record_from_dict(d: dict[str, Any]) -> Record | None:
    """Build a record from one parsed log line; ``None`` for a type this version does not use.

    Raises :class:`LogFormatError` naming the key when a known type is malformed (and for any
    other shape a damaged or hand-edited line can have: never a bare TypeError).
    """
    try:
        return _record_from_dict(d)
    except LogFormatError:
        raise
    except (TypeError, ValueError, IndexError, KeyError, OverflowError) as e:
        kind = d.get("type", "range") if isinstance(d, dict) else "?"
        raise LogFormatError(f"malformed {_short(kind)} line ({type(e).__name__}: {e})") from None


def _record_from_dict(d: dict[str, Any]) -> Record | None:
    if not isinstance(d, dict):
        raise LogFormatError(f"a log line must be a JSON object, got {type(d).__name__}")
    kind = d.get("type", "range")
    t = _num(d, "t")
    assert t is not None
    if kind == "range":
        anchor = d.get("anchor")
        if not isinstance(anchor, str | int) or isinstance(anchor, bool):
            raise LogFormatError(f"key 'anchor' must be a string id, got {_short(anchor)}")
        rng = _num(d, "range_m")
        assert rng is not None
        fp = d.get("rssi_fp_dbm", d.get("fp_power_dbm"))
        return Range(
            t=t,
            anchor=str(anchor),
            range_m=rng,
            rssi_dbm=_num(d, "rssi_dbm", optional=True),
            fp_power_dbm=float(fp) if isinstance(fp, int | float) and not isinstance(fp, bool) else None,
            quality=_num(d, "quality", optional=True),
        )
    if kind == "heading":
        yaw = _num(d, "yaw_deg")
        assert yaw is not None
        return Heading(
            t=t, yaw_deg=yaw, calib=_calib(d.get("calib")), lin_acc_mps2=_lin_acc(d.get("lin_acc_mps2"))
        )
    if kind == "button":
        button = d.get("button")
        action = d.get("action", "press")
        if button not in BUTTONS:
            raise LogFormatError(f"key 'button' must be one of {', '.join(BUTTONS)}, got {_short(button)}")
        if action not in BUTTON_ACTIONS:
            raise LogFormatError(f"key 'action' must be 'press' or 'hold', got {_short(action)}")
        return ButtonEvent(t=t, button=button, action=action)
    if kind == "fix":
        return Fix(
            t=t,
            x_m=_num(d, "x") or 0.0,
            y_m=_num(d, "y") or 0.0,
            z_m=_num(d, "z", optional=True) or 0.0,
            method=str(d.get("method", "")),
            anchors=tuple(str(a) for a in d.get("anchors", ())),
            residual_m=_num(d, "residual_m", optional=True) or 0.0,
            error_m=_num(d, "error_m", optional=True) or 0.0,
            valid=bool(d.get("valid", True)),
            planar=bool(d.get("planar", False)),
            note=str(d.get("note", "")),
        )
    if kind == "plan":
        wps = tuple((float(p[0]), float(p[1])) for p in d.get("waypoints", ()))
        return Route(
            t=t,
            goal=str(d.get("goal", "")),
            waypoints=wps,
            length_m=_num(d, "length_m", optional=True) or 0.0,
            expanded=int(d.get("expanded", 0)),
            reason=str(d.get("reason", "")),
        )
    if kind == "say":
        return Say(
            t=t,
            command=str(d.get("command", "")),
            text=str(d.get("text", "")),
            priority=Priority(int(d.get("priority", Priority.INFO))),
            tone=str(d["tone"]) if isinstance(d.get("tone"), str) else None,
        )
    if kind == "status":
        return Status(
            t=t,
            source=str(d.get("source", "")),
            state=str(d.get("state", "")),
            detail=str(d.get("detail", "")),
        )
    return None
