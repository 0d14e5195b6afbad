"""The battery of the hybrid scheme's averages: pair values within their two sides, and
the lake at rest and conservation with both reference schemes."""

from __future__ import annotations

from typing import Iterator

import numpy as np

from swebench.kit.checks.report import (REFERENCE_SCHEMES, Item, Measure, _at_most)
from swebench.kit.checks.runs import _well_balanced_and_conservative


def pair_average_range(average) -> Measure:
    """X_ij and H_ij between the pair's two values, for random pairs and both flux signs.

    The engine's X-bar range diagnostic reads the neighbours' X_j only when X-bar leaves the
    range of the pair values X_ij, which is the neighbour range when this holds."""
    rng = np.random.default_rng(7)
    worst, where = 0.0, ""
    for _ in range(200):
        x_l, x_r = rng.uniform(0.0, 1.0, 2)
        H_l, H_r = rng.uniform(0.1, 3.0, 2)
        for f_h in (-1.0, 0.0, 1.0):
            x_p, H_p = average(f_h, x_l, H_l, x_r, H_r)
            out = max(min(x_l, x_r) - x_p, x_p - max(x_l, x_r), min(H_l, H_r) - H_p, H_p - max(H_l, H_r))
            if out > worst:
                worst, where = out, f"f_h = {f_h:g}, X = ({x_l:.3g}, {x_r:.3g}), H = ({H_l:.3g}, {H_r:.3g})"
    return _at_most(worst, 1e-14, where)


def average_battery(entry, registry) -> Iterator[Item]:
    if entry.properties["role"] == "pair":  # both schemes upwind their interface values
        yield Item("pair-range", True, lambda: pair_average_range(entry.obj))
        yield from _well_balanced_and_conservative(entry, registry, REFERENCE_SCHEMES.values(), "pair_average")
    else:  # X-bar exists on particles only
        yield from _well_balanced_and_conservative(entry, registry, [REFERENCE_SCHEMES["particles"]],
                                                   "xbar_average")


