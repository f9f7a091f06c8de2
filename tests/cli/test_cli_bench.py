"""``uwbnav bench startup``: it runs and prints its figures (their values are never asserted)."""

from __future__ import annotations

import json

import pytest

from uwbnav.bench import AREAS
from uwbnav.bench.startup import help_command, sim_config, spread
from uwbnav.cli.main import main


def test_spread_is_median_and_range():
    assert spread([0.3, 0.1, 0.2]) == {"median": 0.2, "min": 0.1, "max": 0.3, "runs": 3}


def test_the_bench_config_is_a_valid_sim_config(tmp_path):
    from uwbnav.daemon.config import load_config

    cfg = load_config(sim_config(tmp_path))
    assert {cfg.sections[s]["backend"] for s in ("uwb", "imu", "buttons")} == {"sim"}
    assert str(cfg.log_dir).startswith(str(tmp_path))
    assert help_command()[-1] == "--help"


@pytest.mark.slow
def test_bench_startup_prints_its_figures(capsys):
    assert "startup" in AREAS
    assert main(["bench", "startup", "--quick", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)["startup"]
    assert set(figures) == {"machine", "python_s", "help_s", "imports_s", "ready_s", "stop_s"}
    for name in ("python_s", "help_s", "imports_s", "ready_s", "stop_s"):
        assert set(figures[name]) == {"median", "min", "max", "runs"}
