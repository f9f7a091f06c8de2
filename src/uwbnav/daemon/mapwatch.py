"""Notice when the map files change on disk and load the new map, keeping the old one if it is bad.

Furniture gets moved; the admin edits the map image or YAML on the Pi (or copies a new one over
it). Polling ``stat()`` every couple of seconds is cheap, works on every filesystem and needs no
inotify permissions under the hardened unit. A change is acted on only once the files have stayed
the same for one more poll (an editor or ``scp`` may still be writing), and only when the
contents really differ (SHA-256), so a ``touch`` does nothing. A new map that does not load is
rejected with a logged reason and the previous map stays in use; it is retried when the files
change again.
"""

from __future__ import annotations

import asyncio
import hashlib
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

Signature = tuple[tuple[str, int, int], ...]


@dataclass(frozen=True, slots=True)
class MapChange:
    """The outcome of a change on disk: a new map, or why it was rejected."""

    sha256: str
    navmap: Any | None  # None when rejected
    reason: str = ""

    @property
    def accepted(self) -> bool:
        """True when ``navmap`` is the new map to use."""
        return self.navmap is not None


def map_files(map_path: Path, navmap: Any = None) -> list[Path]:
    """The files a map is made of: the loader's own list if it keeps one, else its folder's files."""
    files = getattr(navmap, "files", None)
    if files:
        return sorted({Path(f) for f in files} | {map_path})
    folder = map_path.parent
    try:
        return sorted(p for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
    except OSError:
        return [map_path]


def signature(files: Iterable[Path]) -> Signature:
    """(name, mtime_ns, size) of each file; a missing file counts with size -1."""
    out = []
    for p in files:
        try:
            st = p.stat()
            out.append((str(p), st.st_mtime_ns, st.st_size))
        except OSError:
            out.append((str(p), 0, -1))
    return tuple(out)


def content_hash(files: Iterable[Path]) -> str:
    """SHA-256 over the names and contents of the files (missing files hash as absent)."""
    h = hashlib.sha256()
    for p in files:
        h.update(p.name.encode("utf-8") + b"\0")
        try:
            with p.open("rb") as fh:  # in pieces: a big stray file in the folder costs no memory
                for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                    h.update(block)
        except OSError:
            h.update(b"<missing>")
        h.update(b"\0")
    return h.hexdigest()


class MapWatcher:
    """Polls one map's files; :meth:`poll` returns a :class:`MapChange` when they really changed."""

    def __init__(
        self,
        map_path: str | Path,
        loader: Callable[[Path], Any],
        *,
        navmap: Any = None,
        interval_s: float = 2.0,
    ) -> None:
        self.map_path = Path(map_path)
        self.loader = loader
        self.interval_s = float(interval_s)
        self._navmap = navmap
        files = self._current_files()
        self._seen = signature(files)  # what the loaded map was read from
        self.sha256 = content_hash(files)
        self._pending: Signature | None = None
        self._rejected_sha: str | None = None

    def poll(self) -> MapChange | None:
        """Check once (blocking file I/O: run it off the event loop)."""
        sig = signature(self._current_files())
        if sig == self._seen:
            self._pending = None
            return None
        if sig != self._pending:  # changed since the last look: let the writer finish
            self._pending = sig
            return None
        self._pending = None
        self._seen = sig
        return self._load_if_changed(retry_rejected=False)

    def check_now(self) -> MapChange | None:
        """Re-read the files at once (SIGHUP): a change, or None when the contents are the same.

        Unlike :meth:`poll` there is no wait for the files to settle (the admin asked), and a map
        rejected before is tried again (it may depend on files the signature does not cover).
        Blocking file I/O: run it off the event loop.
        """
        self._pending = None
        self._seen = signature(self._current_files())
        return self._load_if_changed(retry_rejected=True)

    def _load_if_changed(self, *, retry_rejected: bool) -> MapChange | None:
        files = self._current_files()
        sha = content_hash(files)
        if sha == self.sha256 or (sha == self._rejected_sha and not retry_rejected):
            return None
        try:
            navmap = self.loader(self.map_path)
        except Exception as e:  # any failure of a new map keeps the old one
            self._rejected_sha = sha
            reason = str(e) or type(e).__name__
            log.error("map %s changed but was rejected, keeping the previous map: %s", self.map_path, reason)
            return MapChange(sha, None, reason)
        self.sha256 = sha
        self._rejected_sha = None
        self._navmap = navmap
        self._seen = signature(self._current_files())
        log.info("map %s reloaded (sha256 %s)", self.map_path, sha[:12])
        return MapChange(sha, navmap)

    def _current_files(self) -> list[Path]:
        # Listed afresh each time, so a newly added sidecar file counts too.
        return map_files(self.map_path, self._navmap)

    async def run(self, on_change: Callable[[MapChange], None]) -> None:
        """Poll forever, calling ``on_change`` in the event loop for each change."""
        while True:
            await asyncio.sleep(self.interval_s)
            change = await asyncio.to_thread(self.poll)
            if change is not None:
                on_change(change)
