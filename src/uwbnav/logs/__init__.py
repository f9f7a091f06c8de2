"""Range and session logs (JSON Lines, CONTRACTS.md): a tolerant reader and the session recorder."""

from uwbnav.logs.reader import LogReport, iter_log, read_log

__all__ = ["LogReport", "iter_log", "read_log"]
