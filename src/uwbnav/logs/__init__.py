"""Range and session logs (JSON Lines, docs/formats.md): a tolerant reader and the session recorder."""

from uwbnav.logs.reader import LogReport, iter_log, iter_objects, read_log
from uwbnav.logs.recorder import SessionRecorder

__all__ = ["LogReport", "SessionRecorder", "iter_log", "iter_objects", "read_log"]
