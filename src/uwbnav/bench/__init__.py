"""Benchmarks behind ``uwbnav bench``: one module per area, each with ``run(quick=False) -> dict``.

Figures are printed, never asserted in tests: CI machines are noisy.
"""

AREAS = ("planning", "positioning", "sim", "web", "startup")
