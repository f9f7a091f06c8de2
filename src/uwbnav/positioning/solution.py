"""The result of one position solve (eq. 7 or the robust fix), before it becomes a :class:`~uwbnav.records.Fix`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Solution:
    """A solved position.

    ``residual_m`` is the RMS of (distance to anchor − measured range) over ``anchors``;
    ``planar`` means z was not solved but taken from the configured tag height (or estimated
    below the anchor plane when none is configured, see ``note``); ``offset_m`` is the common
    range offset the robust solver estimated (0 when it did not); ``rejected`` lists anchors
    whose ranges were dropped as outliers.
    A fix with ``ambiguous`` set must not guide anyone.
    """

    x_m: float
    y_m: float
    z_m: float
    anchors: tuple[str, ...]
    residual_m: float
    planar: bool
    error_m: float = 0.0
    offset_m: float = 0.0
    rejected: tuple[str, ...] = ()
    note: str = ""
    ambiguous: bool = False  # the outlier rejection had more than one consistent answer

    @property
    def xyz(self) -> np.ndarray:
        """The position as a float array (3,)."""
        return np.array([self.x_m, self.y_m, self.z_m])
