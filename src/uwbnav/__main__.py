"""``python -m uwbnav`` is the same as the ``uwbnav`` command (the systemd unit uses it)."""

from uwbnav.cli.main import main

raise SystemExit(main())
