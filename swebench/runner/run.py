"""Run one configuration: resolve it, build the scene's discretisation, return the result."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from swebench.core.config import RunConfig
from swebench.core.result import RunResult


def run(config: RunConfig, registry, where: str = "run") -> RunResult:
    """Run ``config``. Bad configuration raises ConfigError/PluginError; numerical
    failure (NaN, negative depth, ...) returns a result with status ``"failed"``."""
    resolved = config.resolve(registry, where)
    scheme = registry.get("scheme", resolved.scheme).obj
    scene = registry.get("scene", resolved.scene).obj
    if resolved.datum:
        scene = raised_by(scene, resolved.datum)
    result = scheme.simulate(resolved, scene, registry)
    result.scene = scene  # for the exact solution on the final fields (RunResult.exact_h)
    return result


def raised_by(scene, datum: float):
    """``scene`` with ``datum`` added to its topography; the initial depth, the boundary data and
    the exact (h, q) are the scene's own, so the physical problem is unchanged."""
    topography = scene.topography
    return replace(scene, topography=lambda x: np.asarray(topography(x), dtype=float) + datum,
                   z_shift=scene.z_shift + datum)
