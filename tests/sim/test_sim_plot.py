"""``simulate --plot`` / ``demo --plot`` figures: every instruction listed, no label written over another."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from uwbnav.sim.plot import clusters, draw_trial, place_labels, plot_trial
from uwbnav.sim.trial import TrialSpec, bundled_map, run_trial


def _boxes(fig, gid):
    from matplotlib.text import Text

    renderer = fig.canvas.get_renderer()
    # the words only: an annotation's own extent also covers its thin leader line
    return [Text.get_window_extent(t, renderer) for ax in fig.axes for t in ax.texts if t.get_gid() == gid]


def _overlapping(boxes):
    return [(a, b) for a, b in itertools.combinations(boxes, 2) if a.overlaps(b)]


@pytest.fixture(scope="module")
def trip():
    return run_trial(TrialSpec(0, str(bundled_map("lab"))))  # several instructions at the start


def test_trip_labels_do_not_collide_and_every_instruction_is_listed(trip, tmp_path):
    import matplotlib.pyplot as plt

    fig = draw_trial(trip)
    try:
        fig.canvas.draw()
        labels = _boxes(fig, "say-label")
        assert len(labels) == len(clusters([s.true_xy for s in trip.says])) < len(trip.says)
        assert _overlapping(labels) == []
        listed = [t.get_text() for ax in fig.axes for t in ax.texts if t.get_gid() == "say-list"]
        assert len(listed) == len(trip.says)
        assert all(s.command.replace("_", " ") in line for s, line in zip(trip.says, listed, strict=True))
    finally:
        plt.close(fig)
    png = plot_trial(trip, tmp_path / "t.png")
    assert Path(png).read_bytes()[:4] == b"\x89PNG"


def test_labels_at_one_spot_are_spread_out():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4, 4), dpi=100)
    try:
        ax.set_xlim(0, 4)
        ax.set_ylim(0, 4)
        fig.canvas.draw()
        pts = [(2.0, 2.0)] * 10 + [(2.05, 2.02)] * 6  # a trip going back and forth at one spot
        place_labels(ax, pts, [f"{i}-{i + 2}" for i in range(len(pts))], ["black"] * len(pts))
        fig.canvas.draw()
        assert _overlapping(_boxes(fig, "say-label")) == []
    finally:
        plt.close(fig)


def test_clusters_group_consecutive_nearby_points_only():
    pts = [(0, 0), (0.1, 0), (0.2, 0.1), (2, 2), (2.1, 2), (0, 0)]
    assert clusters(pts, 0.3) == [[0, 1, 2], [3, 4], [5]]
