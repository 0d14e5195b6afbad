"""Run one configuration: resolve it, build the scene's discretisation, return the result."""

from __future__ import annotations

from swebench.core.config import RunConfig
from swebench.core.result import RunResult


def run(config: RunConfig, registry, where: str = "run") -> RunResult:
    """Run ``config``. Bad configuration raises ConfigError/PluginError; numerical
    failure (NaN, negative depth, ...) returns a result with status ``"failed"``."""
    resolved = config.resolve(registry, where)
    scheme = registry.get("scheme", resolved.scheme).obj
    scene = registry.get("scene", resolved.scene).obj
    result = scheme.simulate(resolved, scene, registry)
    result.scene = scene  # for the exact solution on the final fields (RunResult.exact_h)
    return result
