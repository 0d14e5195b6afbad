"""Run one configuration: resolve it, build the scene's discretisation, return the result."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from functools import partial

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError, PluginError, SwebenchError
from swebench.core.result import RunResult


def run(config: RunConfig, registry, where: str = "run") -> RunResult:
    """Run ``config``. Bad configuration raises ConfigError/PluginError (so do a run that
    cannot fit in memory and a plugin that raises while the run is set up); numerical
    failure (NaN, negative depth, ...) returns a result with status ``"failed"``."""
    resolved = resolve_run(config, registry, where)
    scheme = registry.get("scheme", resolved.scheme).obj
    scene = registry.get("scene", resolved.scene).obj
    if resolved.datum:
        scene = raised_by(scene, resolved.datum)
    result = scheme.simulate(resolved, scene, registry)
    result.scene = scene  # for the exact solution on the final fields (RunResult.exact_h)
    return result


def raised_by(scene, datum: float):
    """``scene`` with ``datum`` added to its topography, Z(x) or Z(x, y); the initial depth and
    discharges, the boundary data and the exact (h, q) or (h, hu, hv) are the scene's own (a
    scene gives depths, not surface levels), so the physical problem is unchanged."""
    topography = scene.topography
    return replace(scene, topography=lambda *coords: np.asarray(topography(*coords), dtype=float) + datum,
                   z_shift=scene.z_shift + datum)


def resolve_run(config: RunConfig, registry, where: str = "run") -> RunConfig:
    """``config.resolve``, which evaluates the scene at the run's n points, after the memory
    check, and with an exception raised by a plugin turned into one PluginError naming it."""
    check_memory(config, registry, where)
    try:
        return config.resolve(registry, where)
    except SwebenchError:
        raise
    except Exception as exc:
        raise plugin_error(exc, registry, where) from exc


# -- memory ---------------------------------------------------------------------------------

def check_memory(config: RunConfig, registry, where: str = "run") -> None:
    """Refuse, before anything is allocated, a run whose time loop alone needs more memory
    than the system has available (names are checked later, by resolve)."""
    from swebench.engine import memory

    loop = estimate_loop_bytes(config, registry)
    available = memory.available_bytes()
    if loop is None or available is None or memory.PEAK_FACTOR * loop <= available:
        return
    raise ConfigError(f"{where}: n = {config.n} needs about {memory.PEAK_FACTOR * loop / 2**20:,.0f} MB "
                      f"({loop / 2**20:,.0f} MB of arrays in the time loop of scheme {config.scheme!r}, "
                      f"{memory.PEAK_FACTOR:g}x that while it is set up), more than the "
                      f"{available / 2**20:,.0f} MB of memory available (MemAvailable); use a smaller n")


def estimate_loop_bytes(config: RunConfig, registry) -> int | None:
    """The bytes of the arrays the run's time loop will be given (``memory.loop_bytes``: the
    scheme's discretisation, the scene's box, the integrator's stages, second order), or
    None if a name is unknown (resolve reports it) or the scheme is a third party's."""
    from swebench.engine import memory

    try:
        scheme = registry.get("scheme", config.scheme).obj
        kernel = config.kernel or scheme.defaults.get("kernel")
        support = getattr(registry.get("kernel", kernel).obj, "support", None) if kernel else 0.0
    except SwebenchError:  # an unknown name: resolve() reports it
        return None
    if support is None:
        return None

    def chosen(key, default):  # the run's value, or its scheme's default
        value = getattr(config, key)
        return scheme.defaults.get(key, default) if value is None else value

    layout = chosen("layout", "uniform")
    jitter = chosen("jitter", 0.0) if layout in ("jittered", "hexagonal") else 0.0
    try:
        stages = registry.get("integrator", chosen("integrator", "euler")).obj.stages
        reconstruct = registry.get("reconstruction", chosen("reconstruction", "none")).properties["order"] > 1
        extent = registry.get("scene", config.scene).obj.domain.extent
    except SwebenchError:
        return None
    return memory.loop_bytes(scheme.discretisation, config.n, support, chosen("h_ratio", 1.0), jitter or 0.0,
                             stages=stages, reconstruct=reconstruct, extent=extent,
                             layout="hexagonal" if layout == "hexagonal" else "square")


# -- plugins that raise ---------------------------------------------------------------------

def plugin_error(exc: Exception, registry, where: str) -> SwebenchError:
    """One error for an exception raised while a run was set up: it names the registered
    plugin whose function raised and its origin."""
    what = f"{type(exc).__name__}: {exc}"
    culprit = blame(exc, registry)
    if not culprit:
        return SwebenchError(f"{where}: setting up the run raised {what}")
    return PluginError(f"{where}: {what} (raised by {culprit})")


def blame(exc: BaseException, registry) -> str:
    """The registered plugin whose function raised ``exc`` (the innermost one on its
    traceback), as "scene 'x' (file x.py), in f()"; "" when no plugin's code raised it."""
    owners = _function_owners(registry)
    found = ""
    tb = exc.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        if code in owners:
            entry = owners[code]
            found = f"{entry.kind} {entry.name!r} ({entry.origin}), in {code.co_name}()"
        tb = tb.tb_next
    return found


def _function_owners(registry) -> dict:
    """The code object of every function a registered plugin provides, and its entry."""
    owners = {}
    for entry in registry.entries():
        obj = entry.obj
        for func in (obj, *(getattr(obj, role, None) for role in _FUNCTION_ROLES)):
            code = _code_of(func)
            if code is not None:
                owners.setdefault(code, entry)
    return owners


_FUNCTION_ROLES = ("initial", "topography", "exact", "simulate", "theta", "dtheta")


def _code_of(func):
    while isinstance(func, partial):
        func = func.func
    func = getattr(func, "py_func", func)  # a Numba dispatcher
    return getattr(func, "__code__", None)
