"""The read-only status page (the paper's Fig. 7): map, anchors, route, track, last instruction.

``StatusHub`` takes the daemon's records (cheap, never blocks); ``StatusServer`` serves the page
and its Server-Sent Events stream with aiohttp; ``map_payload`` turns a map into what the page
draws. ``uwbnav view`` serves a recorded session in the same page. See docs/status-page.md.
"""

from uwbnav.web.hub import StatusHub
from uwbnav.web.payload import map_payload, navmap_payload
from uwbnav.web.server import StatusServer

__all__ = ["StatusHub", "StatusServer", "map_payload", "navmap_payload"]
