"""Fixtures for the status-page tests (helpers live in web_support.py)."""

from __future__ import annotations

import pytest
from web_support import room_payload

from uwbnav.web import StatusHub, StatusServer


@pytest.fixture
def payload() -> dict:
    return room_payload()


@pytest.fixture
async def live_server(payload):
    """A real server on a free loopback port with a fast hub (20 Hz)."""
    hub = StatusHub(rate_hz=20.0, client_queue=8)
    server = StatusServer(hub, payload, port=0)
    await server.start()
    try:
        yield server
    finally:
        await server.stop()
