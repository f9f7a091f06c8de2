"""``uwbnav run --config PATH``: the navigation daemon (what ``uwbnav.service`` starts).

Exit codes: 0 after a clean stop (SIGTERM/SIGINT), 2 for a bad config/map (one line naming the
file and key), 1 for anything else. Logs go to stderr; under systemd (``$JOURNAL_STREAM`` set)
each line carries a ``<N>`` syslog priority prefix so ``journalctl -p warning`` works.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import signal
import sys
import threading

from uwbnav.daemon.config import DEFAULT_CONFIG_PATH, load_config

#: After a stop, worker threads stuck in a device read get this long before the process exits anyway.
THREAD_GRACE_S = 0.3
#: Tasks still pending after the App's own shutdown (a stuck driver) get this long to cancel.
#: With ``daemon.stop_timeout_s`` (1.5 s) and the thread grace this keeps a stop under 2 s.
CANCEL_GRACE_S = 0.2

_PRIORITY = {logging.DEBUG: 7, logging.INFO: 6, logging.WARNING: 4, logging.ERROR: 3, logging.CRITICAL: 2}


class JournalFormatter(logging.Formatter):
    """``<prio>name: message``: journald reads the prefix as the level and adds its own time."""

    def format(self, record: logging.LogRecord) -> str:
        prio = _PRIORITY.get(record.levelno, 6)
        text = super().format(record)
        return "\n".join(f"<{prio}>{line}" for line in text.splitlines())


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "run",
        description="Run the daemon: sources, positioning, planning, guidance, speech, session log.",
    )
    p.add_argument(
        "--config",
        default=os.environ.get("UWBNAV_CONFIG", DEFAULT_CONFIG_PATH),
        help=f"TOML config (default: $UWBNAV_CONFIG or {DEFAULT_CONFIG_PATH})",
    )
    p.set_defaults(func=run)


def setup_daemon_logging(verbose: int) -> None:
    """INFO by default (a daemon should say what it does), DEBUG with -vv; journal prefixes under systemd."""
    root = logging.getLogger()
    root.setLevel(logging.DEBUG if verbose >= 2 else logging.INFO)
    fmt = (
        "%(name)s: %(message)s" if os.environ.get("JOURNAL_STREAM") else "%(levelname)s %(name)s: %(message)s"
    )
    formatter = JournalFormatter(fmt) if os.environ.get("JOURNAL_STREAM") else logging.Formatter(fmt)
    for h in root.handlers:
        h.setFormatter(formatter)
    # Library warnings (gpiozero's PinFactoryFallback, ...) get a priority too, not bare stderr text.
    logging.captureWarnings(True)


def run(args: argparse.Namespace) -> int:
    """Load the config, build everything (failing early on bad input), then run until stopped."""
    # Until the App's own handler is installed, a SIGHUP (reload) must not kill a starting
    # daemon: its default action is to terminate.
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    cfg = load_config(args.config)
    setup_daemon_logging(args.verbose)
    from uwbnav.daemon.wiring import build_app

    app = build_app(cfg)
    log = logging.getLogger("uwbnav.run")
    if app.recorder.path is None:
        log.error("log.dir = %s: cannot write session logs there; guidance runs without them", cfg.log_dir)
    log.info("config %s, map %s, session log %s", cfg.path, cfg.map.path, app.recorder.path)
    loop = asyncio.new_event_loop()
    try:
        rc = loop.run_until_complete(app.run())
    finally:
        _close_loop(loop)
    _exit_if_threads_stuck(rc)
    return rc


def _close_loop(loop: asyncio.AbstractEventLoop) -> None:
    pending = [t for t in asyncio.all_tasks(loop) if not t.done()]
    for t in pending:
        t.cancel()
    if pending:
        loop.run_until_complete(asyncio.wait(pending, timeout=CANCEL_GRACE_S))
    loop.run_until_complete(loop.shutdown_asyncgens())
    loop.close()  # shuts the default executor down without waiting for stuck reads


def _exit_if_threads_stuck(rc: int) -> None:
    """A driver thread blocked in a read must not hold the process past the 2 s stop budget."""
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    for t in others:
        t.join(THREAD_GRACE_S / max(1, len(others)))
    if any(t.is_alive() for t in others):
        logging.getLogger("uwbnav.run").warning(
            "exiting with %d worker thread(s) still blocked", sum(t.is_alive() for t in others)
        )
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
