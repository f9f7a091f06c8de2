"""Backends that plug into the daemon from above: found by name, never imported by the daemon."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from types import SimpleNamespace

import pytest

from uwbnav.daemon import wiring
from uwbnav.daemon.wiring import Backend, find_backend, register_backend
from uwbnav.errors import ConfigError
from uwbnav.records import Say


def _python(code: str) -> str:
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_the_daemon_finds_the_simulator_by_name_without_importing_it():
    out = _python(
        """
        import sys
        from uwbnav.daemon import wiring
        from uwbnav.daemon.config import config_from_dict
        print(any(m.startswith("uwbnav.sim") for m in sys.modules))
        cfg = config_from_dict({"map": {"path": "/m.yaml"}, "uwb": {"backend": "sim"}})
        f = wiring._factory(cfg, "uwb")
        from uwbnav.sim.backend import BACKEND
        print(wiring.find_backend("sim") is BACKEND, f is BACKEND.sources["uwb"])
        """
    )
    assert out.splitlines() == ["False", "True True"]


def test_the_sim_backend_taps_the_speaker_and_lends_its_clock_off_real_time(tmp_path):
    from uwbnav.daemon.config import config_from_dict
    from uwbnav.sim.trial import bundled_map

    said = []
    port = SimpleNamespace(say=said.append)
    for speed, own_clock in ((1.0, True), (20.0, False)):
        cfg = config_from_dict(
            {
                "map": {"path": str(bundled_map("lab"))},
                "uwb": {"backend": "sim"},
                "imu": {"backend": "sim"},
                "buttons": {"backend": "sim"},
                "speech": {"backend": "recording"},
                "sim": {"speed": speed},
            }
        )

        def wall() -> float:
            return 5.0

        tapped, clock = wiring.attach_backends(cfg, port, wall)
        assert tapped is not port and (clock is wall) == own_clock
        tapped.say(Say(5.0, "go_straight", "Go straight."))
        assert said[-1].command == "go_straight"


def test_a_registered_backend_serves_its_sections_and_an_unknown_name_is_a_config_error():
    made = []
    register_backend("test-echo", Backend(sources={"imu": lambda cfg, clock: made.append(cfg) or "src"}))
    cfg = SimpleNamespace(
        path="t.toml", sections={"imu": {"backend": "test-echo"}, "uwb": {"backend": "test-echo"}}
    )
    try:
        assert wiring._factory(cfg, "imu")(cfg, None) == "src" and made == [cfg]
        with pytest.raises(ConfigError, match=r"uwb\.backend = 'test-echo': no such backend"):
            wiring._factory(cfg, "uwb")  # registered, but not for this section
        cfg.sections["imu"]["backend"] = "no-such-thing"
        with pytest.raises(ConfigError, match=r"uwbnav\.backends"):
            wiring._factory(cfg, "imu")
        with pytest.raises(ValueError, match="speaker"):
            register_backend("bad", Backend(sources={"speaker": lambda cfg, clock: None}))
    finally:
        wiring._REGISTERED.pop("test-echo", None)
    assert find_backend("test-echo") is None
