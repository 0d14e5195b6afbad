"""The battery of scenes: the exact solution, and a short run with each reference scheme."""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from swebench.kit.checks.report import (REFERENCE_SCHEMES, Item, Measure)
from swebench.kit.checks.runs import _bind, smoke_run


def exact_solution_finite(scene) -> Measure:
    """The exact solution at t_end is finite with h >= 0 on 200 points."""
    a, b = scene.domain
    x = a + (np.arange(200) + 0.5) * (b - a) / 200
    h, q = (np.asarray(v, dtype=float) * np.ones_like(x) for v in scene.exact(x, scene.t_end))
    ok = bool(np.all(np.isfinite(h)) and np.all(np.isfinite(q)) and np.all(h >= 0.0))
    return Measure(float(np.min(h)) if np.all(np.isfinite(h)) else math.nan, ok, "finite, min h >= 0")


def scene_battery(entry, registry) -> Iterator[Item]:
    if entry.obj.exact is not None:
        yield Item("exact-solution", True, lambda: exact_solution_finite(entry.obj))
    for scheme in REFERENCE_SCHEMES.values():
        yield Item(f"smoke[{scheme}]", True, _bind(smoke_run, registry, scene=entry.name, scheme=scheme))


