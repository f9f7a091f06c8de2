"""The walker's body has one radius, planning.body_radius_m: the planner, guidance, the simulator."""

from __future__ import annotations

import pytest

from uwbnav.daemon.config import config_from_dict
from uwbnav.errors import ConfigError
from uwbnav.guidance import GuidanceParams
from uwbnav.planning import PlanningParams
from uwbnav.sim.trip import world_params
from uwbnav.sim.world import WorldParams


def _cfg(**sections):
    return config_from_dict({"map": {"path": "/m.yaml"}, **sections})


def test_the_defaults_are_one_value():
    assert PlanningParams().body_radius_m == GuidanceParams().body_radius_m == WorldParams().body_radius_m


def test_planning_body_radius_reaches_guidance_and_the_simulated_body():
    cfg = _cfg(planning={"body_radius_m": 0.35})
    assert cfg.params["planning"].body_radius_m == 0.35
    assert cfg.params["guidance"].body_radius_m == 0.35
    assert world_params(cfg).body_radius_m == 0.35
    # repeating the same value in [guidance] is allowed
    same = _cfg(planning={"body_radius_m": 0.35}, guidance={"body_radius_m": 0.35})
    assert same.params["guidance"].body_radius_m == 0.35


def test_a_second_body_radius_fails_loudly():
    with pytest.raises(
        ConfigError, match=r"guidance\.body_radius_m = 0\.3 differs from planning\.body_radius_m = 0\.25"
    ):
        _cfg(guidance={"body_radius_m": 0.3})
    with pytest.raises(ConfigError, match=r"planning\.body_radius_m = 0\.05"):
        _cfg(planning={"body_radius_m": 0.05})  # below what guidance can steer with
