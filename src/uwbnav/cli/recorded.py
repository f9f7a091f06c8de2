"""The config and map a session log was recorded with, for ``uwbnav view`` and ``uwbnav replay``.

The daemon starts every part of a session log with a header line (``{"type": "session", ...}``)
naming its config and map with the SHA-256 of their contents (``config_sha256``: the config
file's bytes; ``map_sha256``: the map's files, names and contents). Without ``--config`` /
``--map`` both commands use those files, so a log is all they need on the machine that recorded it.

Where a recorded file is looked for, first hit wins: the path as recorded (the daemon writes
absolute paths; a relative one is taken from the current folder), the same relative path from the
log's folder, then the file's name in the log's folder (a log copied together with its config
and map).

Every file used, recorded or given by a flag, must be the one the session was recorded with:
one whose hash differs is refused (exit 2, naming the file and both hashes) unless
``--allow-changed`` is given, because a replay or a drawing on other files shows something that
did not happen. A recorded file that is not there is exit 2 too, naming the file and the flag to
give instead. A log without a header (a plain range log) names nothing: then the flags are all
there is.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uwbnav.errors import ConfigError, LogFormatError, MapError

#: Said in ``--help`` of ``view`` and ``replay``.
ALLOW_CHANGED_HELP = (
    "use a config or map whose contents differ from the ones the session header recorded "
    "(refused otherwise, exit 2)"
)


def read_header(log: str | Path) -> dict[str, Any] | None:
    """The session header of ``log`` (its first good line, when that is ``"type": "session"``), or None."""
    from uwbnav.logs.reader import iter_objects

    try:
        for _lineno, obj in iter_objects(log, warn=lambda _m: None):
            return obj if obj.get("type") == "session" else None
    except LogFormatError:
        return None  # the command's own reading of the log reports what is wrong with it
    return None


def find_recorded(recorded: str, log: str | Path) -> Path | None:
    """Where the file a header names is now (see the module docstring), or None."""
    p = Path(os.path.expanduser(recorded))
    here = Path(log).parent
    candidates = [p] if p.is_absolute() else [p, here / p]
    candidates.append(here / p.name)
    return next((c for c in candidates if c.is_file()), None)


def recorded_path(header: dict[str, Any] | None, key: str, log: str | Path, flag: str) -> Path | None:
    """The file the header records under ``key`` (``config``/``map``), found; None if it records none.

    :raises ConfigError: / :raises MapError: (exit 2) when it names one that is not there.
    """
    if not header or not isinstance(header.get(key), str) or not header[key]:
        return None
    found = find_recorded(header[key], log)
    if found is None:
        err = ConfigError if key == "config" else MapError
        raise err(
            f"{log}: the session was recorded with {key} {header[key]}, which is not there "
            f"(nor beside the log); give {flag}"
        )
    return found


def map_sha256(path: str | Path, navmap: Any = None) -> str:
    """The hash the daemon records for a map (the files it is made of, names and contents)."""
    from uwbnav.daemon.mapwatch import content_hash, map_files

    if navmap is None:
        from uwbnav.planning import load_map

        navmap = load_map(path)
    return content_hash(map_files(Path(path), navmap))


def config_sha256(path: str | Path) -> str:
    """The hash the daemon records for a config (its bytes)."""
    import hashlib

    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as e:
        raise ConfigError(f"{path}: cannot read the config ({e.strerror or e})") from None


def check_same(
    header: dict[str, Any] | None,
    key: str,
    path: str | Path,
    sha256_now: str,
    log: str | Path,
    *,
    allow_changed: bool,
    warn: Callable[[str], None] | None = None,
) -> None:
    """Refuse ``path`` unless its hash is the ``<key>_sha256`` the header recorded (or ``allow_changed``).

    A header without that hash (an older daemon, a range log) cannot be checked and passes.
    """
    then = (header or {}).get(f"{key}_sha256")
    if not isinstance(then, str) or not then or then == sha256_now:
        return
    what = f"{log}: {key} {path} is not the one the session was recorded with (sha256 {then[:12]} then, {sha256_now[:12]} now)"
    if not allow_changed:
        err = ConfigError if key == "config" else MapError
        raise err(f"{what}; give --allow-changed to use it anyway")
    if warn is not None:
        warn(f"{what}; used anyway (--allow-changed), so what is shown may differ from the run")
