"""``uwbnav check --config PATH [--seconds S] [--json]``: probe every configured device.

Opens each source the config names and listens for ``--seconds`` (ranges per anchor, headings
and their calibration, button events), identifies chips where the driver can (BNO055 chip id and
self-test, DW1000 DEV_ID over SPI), checks the speech player and the state/log directories, and
prints one line per item as soon as that item is checked (a slow or silent device shows
where the check is). Exit 0 only if every item is ok; 1 otherwise (2 for a bad config).
Run it on the Pi before enabling the service, and whenever something seems wrong.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import re
import shutil
import sys
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from uwbnav.daemon.config import DEFAULT_CONFIG_PATH, Config, load_config
from uwbnav.records import ButtonEvent, Heading, Range


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("check")
    p.add_argument(
        "--config",
        default=os.environ.get("UWBNAV_CONFIG", DEFAULT_CONFIG_PATH),
        help=f"the daemon config whose devices to probe (default: $UWBNAV_CONFIG or {DEFAULT_CONFIG_PATH})",
    )
    p.add_argument(
        "--seconds",
        type=float,
        default=3.0,
        metavar="S",
        help="how long to listen to each source, 0.1 .. 600 (default 3)",
    )
    p.add_argument(
        "--json", action="store_true", help="one JSON object on stdout at the end instead of a line per item"
    )
    p.set_defaults(func=run)


def _item(name: str, ok: bool, detail: str, **extra: Any) -> dict[str, Any]:
    return {"item": name, "ok": bool(ok), "detail": detail, **extra}


def check_map(cfg: Config) -> tuple[dict[str, Any], Any, list[Any]]:
    """Load the map and its anchors the way the daemon does."""
    from uwbnav.daemon.wiring import build_anchors
    from uwbnav.planning import load_map

    try:
        navmap = load_map(cfg.map.path)
        anchors = build_anchors(cfg, navmap)
    except (ValueError, OSError) as e:
        return _item("map", False, str(e)), None, []
    names = ", ".join(d.name for d in navmap.destinations) or "none"
    detail = (
        f"{cfg.map.path}: {navmap.grid.shape[1]}x{navmap.grid.shape[0]} cells at {navmap.resolution_m} m, "
        f"{len(anchors)} anchors ({', '.join(a.id for a in anchors)}), destinations: {names}"
    )
    return _item("map", bool(navmap.destinations), detail), navmap, anchors


async def _listen(source: Any, seconds: float) -> tuple[list[Any], str]:
    got: list[Any] = []
    error = ""

    async def consume() -> None:
        async for rec in source:
            got.append(rec)

    try:
        await asyncio.wait_for(consume(), seconds)
    except TimeoutError:
        pass
    except Exception as e:  # the probe reports; it never raises
        error = f"{type(e).__name__}: {e}"
    finally:
        with contextlib.suppress(Exception):
            await asyncio.wait_for(source.close(), 2.0)
    return got, error


def check_source(
    cfg: Config, section: str, factory: Any, anchors: list[Any], seconds: float
) -> dict[str, Any]:
    """Open one source, listen, and judge what came."""
    backend = cfg.sections[section]["backend"]
    try:
        src = factory(cfg, time.monotonic)
    except (ValueError, OSError, ImportError) as e:
        return _item(section, False, f"{backend}: cannot open: {e}")
    recs, error = asyncio.run(_listen(src, seconds))
    where = {
        "uart": cfg.uwb.port,
        "dwm1001-shell": cfg.uwb.port,
        "dwm1001-tlv": cfg.uwb.port,
        "bno055": f"i2c-{cfg.imu.i2c_bus} 0x{cfg.imu.address:02x}",
    }.get(backend, "")
    label = f"{backend} {where}".strip()
    health = getattr(src, "health", None)
    hdetail = f"; {health.detail}" if health is not None and health.detail else ""
    if section == "uwb":
        per = Counter(r.anchor for r in recs if isinstance(r, Range))
        known = {a.id for a in anchors}
        seen = ", ".join(f"{a} {n}" for a, n in sorted(per.items()))
        missing = sorted(known - set(per))
        unknown = sorted(set(per) - known)
        ok = len(set(per) & known) >= 3 and not error
        detail = f"{label}: ranges in {seconds:.0f} s: {seen or 'none'}"
        if missing:
            detail += f"; no ranges from {', '.join(missing)}"
        if unknown:
            detail += f"; ids not in the map: {', '.join(unknown)} (set uwb.anchor_ids)"
        return _item(section, ok, detail + (f"; {error}" if error else "") + hdetail, ranges=dict(per))
    if section == "imu":
        hs = [r for r in recs if isinstance(r, Heading)]
        if not hs:
            return _item(
                section,
                False,
                f"{label}: no heading in {seconds:.0f} s{'; ' + error if error else ''}{hdetail}",
            )
        last = hs[-1]
        calib = "unknown" if last.calib is None else "/".join(str(c) for c in last.calib)
        detail = f"{label}: {len(hs)} headings, last {last.yaw_deg:.1f}° raw, calibration sys/gyro/accel/mag {calib}"
        if last.calib is not None and min(last.calib) < 2:
            detail += " (move the head in a figure of eight to calibrate)"
        return _item(section, not error, detail + hdetail, calib=list(last.calib) if last.calib else None)
    evs = [r for r in recs if isinstance(r, ButtonEvent)]
    if backend == "gpio":
        b = cfg.buttons
        label = f"gpio select={b.select_pin} start={b.start_pin} cancel={b.cancel_pin}"
    if error:
        return _item(section, False, f"{label}: cannot open: {error}{hdetail}")
    pressed = ", ".join(f"{e.button} {e.action}" for e in evs[:6])
    detail = f"{label}: opened, {len(evs)} events in {seconds:.0f} s" + (
        f" ({pressed})" if pressed else " (press one while check runs to see it)"
    )
    return _item(section, True, detail + hdetail)


def check_chips(cfg: Config) -> list[dict[str, Any]]:
    """Chip identities the drivers can read directly."""
    out = []
    if cfg.imu.backend == "bno055":
        from uwbnav.drivers.bno055 import probe_bno055

        info = probe_bno055(cfg.imu.i2c_bus, cfg.imu.address)
        detail = ", ".join(f"{k}={v}" for k, v in info.items() if k not in ("ok",))
        out.append(_item("bno055", info.get("ok", False), detail, probe=info))
    if cfg.uwb.backend == "spi":
        from uwbnav.drivers.spi import probe_dw1000

        try:
            found = probe_dw1000(cfg.uwb.spi_bus, cfg.uwb.spi_device)
            out.append(_item("dw1000", "DECA" in found.upper(), found))
        except (OSError, ValueError) as e:
            out.append(_item("dw1000", False, str(e)))
    return out


def check_speech(cfg: Config) -> dict[str, Any]:
    """The player and TTS engine the speech backend needs."""
    backend = cfg.speech.backend
    if backend != "aplay":
        return _item("speech", True, f"{backend}: no audio device needed")
    missing = [p for p in ("aplay", "espeak-ng") if shutil.which(p) is None]
    if missing:
        return _item(
            "speech", False, f"aplay: {', '.join(missing)} not installed (apt install alsa-utils espeak-ng)"
        )
    import subprocess

    try:
        r = subprocess.run(["aplay", "-L"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired) as e:
        return _item("speech", False, f"aplay -L failed: {e}")
    # `aplay -L` prints each PCM name unindented, its description indented below it.
    devices = [ln.strip() for ln in r.stdout.splitlines() if ln.strip() and not ln[0].isspace()]
    real = [d for d in devices if d != "null"]
    dev = cfg.speech.device
    if dev:
        card = re.search(r"CARD=([^,\s]+)", dev)
        ok = dev in devices or (card is not None and any(f"CARD={card.group(1)}," in d for d in real))
    else:
        ok = bool(real)
    if r.returncode == 0 and ok:
        return _item("speech", True, f"aplay device {dev or 'default'}: present ({len(real)} ALSA PCMs)")
    listed = ", ".join(real[:6]) or "no sound card at all"
    fix = "set speech.device to one of them" if real else "check the card is enabled (dtparam=audio=on)"
    return _item(
        "speech",
        False,
        f"aplay device {dev or 'default'}: not found (aplay -L lists: {listed}); {fix}"
        + (f"; {r.stderr.strip()}" if r.stderr.strip() else ""),
    )


def check_calibration(cfg: Config, anchors: list[Any]) -> list[dict[str, Any]]:
    """The UWB range calibration the Positioner will use, if one is configured."""
    if cfg.uwb.calibration is None:
        return []
    from uwbnav.positioning import load_calibration

    try:
        cal = load_calibration(cfg.uwb.calibration)
    except (ValueError, OSError) as e:
        return [_item("uwb_calib", False, f"uwb.calibration: {e}")]
    shown = ", ".join(f"{k} {v * 100:+.1f} cm" for k, v in sorted(cal.offsets_m.items())) or "no offsets"
    problems = cal.mismatches(a.id for a in anchors)
    detail = f"{cfg.uwb.calibration}: {shown}" + "".join(f"; {p}" for p in problems)
    return [_item("uwb_calib", not problems, detail)]


def check_dirs(cfg: Config) -> list[dict[str, Any]]:
    """The state and log directories must be writable by this user."""
    out = []
    for name, d in (("state_dir", cfg.state_dir), ("log_dir", cfg.log_dir)):
        try:
            Path(d).mkdir(parents=True, exist_ok=True)
            probe = Path(d) / f".uwbnav-check-{os.getpid()}"
            probe.write_text("x")
            probe.unlink()
            out.append(_item(name, True, f"{d}: writable"))
        except OSError as e:
            out.append(_item(name, False, f"{d}: not writable ({e.strerror or e})"))
    return out


def probe_all(cfg: Config, seconds: float) -> Iterator[dict[str, Any]]:
    """Every item, each yielded as soon as it has been checked (a source takes ``seconds``)."""
    from uwbnav.daemon import wiring

    map_item, _navmap, anchors = check_map(cfg)
    yield map_item
    yield from check_calibration(cfg, anchors)
    yield from check_chips(cfg)
    for section in ("uwb", "imu", "buttons"):
        factory = wiring._factory(cfg, section)
        if factory is None:
            yield _item(section, True, "none configured")
            continue
        yield check_source(cfg, section, factory, anchors, seconds)
    yield check_speech(cfg)
    yield from check_dirs(cfg)


def run(args: argparse.Namespace) -> int:
    """Probe everything, printing each item's line as soon as it is known; exit 0 only if all is well."""
    from uwbnav.cli.checks import in_range

    in_range("--seconds", args.seconds, 0.1, 600.0, "s")
    cfg = load_config(args.config)
    if not args.json:
        print(
            f"checking {cfg.path} (listening {args.seconds:g} s to each source)", file=sys.stderr, flush=True
        )
    items = []
    for i in probe_all(cfg, args.seconds):
        items.append(i)
        if not args.json:
            print(f"{'ok  ' if i['ok'] else 'FAIL'}  {i['item']:<9} {i['detail']}", flush=True)
    all_ok = all(i["ok"] for i in items)
    if args.json:
        print(json.dumps({"ok": all_ok, "items": items}, ensure_ascii=False, default=str))
    else:
        print("all ok" if all_ok else "problems found", file=sys.stderr)
    return 0 if all_ok else 1
