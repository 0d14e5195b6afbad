"""The configuration of one run: which scene, scheme, plugins and resolution.

A :class:`RunConfig` holds names and numbers only. :meth:`RunConfig.resolve` fills the
scheme's defaults and checks every name against the registry and every number against
its range, so that a bad configuration fails before anything is computed, with a message
naming the key and the allowed values.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, fields, replace

from swebench.core.errors import ConfigError

LAYOUTS = ("uniform", "jittered", "hexagonal")  # hexagonal: 2D particles only
PLUGIN_KEYS = {"flux": "flux", "kernel": "kernel", "pair_average": "average",
               "xbar_average": "average", "source": "source", "integrator": "integrator",
               "operator": "operator", "reconstruction": "reconstruction"}
# Plugin keys every scheme takes, with a default of their own instead of the scheme's.
RUN_PLUGIN_KEYS = ("integrator",)
# Keys that only make sense on particles.
PARTICLE_KEYS = ("kernel", "h_ratio", "xbar_average", "layout", "jitter", "renormalise", "operator")
# Keys only the schemes that list them in their defaults take (the PyClaw peers).
SCHEME_KEYS = ("order", "limiter")
LIMITERS = ("minmod", "superbee", "vanleer", "mc")
# renormalise = true is the older spelling of this operator (both are kept consistent).
RENORMALISED = "renormalised"


@dataclass(frozen=True)
class RunConfig:
    """One run. ``None`` means: the scheme's (or scene's) default."""

    scene: str
    scheme: str
    n: int
    cfl: float = 0.45
    t_end: float | None = None
    flux: str | None = None
    kernel: str | None = None
    h_ratio: float | None = None
    pair_average: str | None = None
    xbar_average: str | None = None
    source: str | None = None
    integrator: str = "euler"
    layout: str | None = None
    jitter: float | None = None
    renormalise: bool | None = None
    order: int | None = None
    limiter: str | None = None
    operator: str | None = None
    reconstruction: str | None = None
    seed: int = 0
    compiled: bool = True
    # Threads of the run's time loop (docs/architecture.md, "Threads"): 1 compiles the serial
    # loop; more compiles the threaded one, for schemes registered with threads=True.
    threads: int = 1
    max_steps: int = 50_000_000
    # Halving dt on a negative depth changes the scheme: opt-in (None: no limit).
    max_dt_halvings: int | None = 0
    # A constant added to the topography everywhere, the initial depth kept: the same
    # physical problem, so any change of the results is the scheme's datum dependence.
    datum: float = 0.0
    steady_tol: float | None = None
    steps: int | None = None
    save_fields: bool = False
    label: str | None = None

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_dict(cls, values: dict, where: str = "run") -> "RunConfig":
        unknown = sorted(set(values) - set(cls.keys()))
        if unknown:
            raise ConfigError(f"{where}: unknown key {unknown[0]!r}; allowed keys: {', '.join(cls.keys())}")
        for required in ("scene", "scheme", "n"):
            if required not in values:
                raise ConfigError(f"{where}: missing key {required!r}")
        config = cls(**values)
        config.check_numbers(where)
        return config

    def as_dict(self) -> dict:
        return asdict(self)

    def check_numbers(self, where: str = "run") -> None:
        def bad(key, allowed):
            raise ConfigError(f"{where}: {key} = {getattr(self, key)!r} is invalid; {key} must be {allowed}")

        if not isinstance(self.n, int) or isinstance(self.n, bool) or self.n <= 0:
            bad("n", "a positive integer")
        # Up to 2: the spec's bound is 1/2; larger values are for stress and stability studies.
        if not _is_number(self.cfl) or not (0 < self.cfl <= 2):
            bad("cfl", "a number in (0, 2]")
        if self.t_end is not None and (not _is_number(self.t_end) or self.t_end <= 0):
            bad("t_end", "a positive number")
        if self.h_ratio is not None and (not _is_number(self.h_ratio) or self.h_ratio <= 0):
            bad("h_ratio", "a positive number (kernel h over particle spacing)")
        if self.jitter is not None and (not _is_number(self.jitter) or not (0 <= self.jitter < 0.5)):
            bad("jitter", "a number in [0, 0.5) (fraction of the spacing)")
        if self.layout is not None and self.layout not in LAYOUTS:
            bad("layout", f"one of {', '.join(LAYOUTS)}")
        if self.steady_tol is not None and (not _is_number(self.steady_tol) or self.steady_tol <= 0):
            bad("steady_tol", "a positive number (stop when max|dU|/dt falls below it)")
        if self.renormalise is not None and not isinstance(self.renormalise, bool):
            bad("renormalise", "true or false (divide each particle's kernel weights by B_i)")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            bad("seed", "an integer")
        if self.steps is not None and (not isinstance(self.steps, int) or isinstance(self.steps, bool)
                                       or self.steps <= 0):
            bad("steps", "a positive integer (run exactly this many steps, ignoring t_end)")
        if not _is_number(self.datum):
            bad("datum", "a finite number (added to the topography, the initial depth kept)")
        if not isinstance(self.threads, int) or isinstance(self.threads, bool) or self.threads < 1:
            bad("threads", "a positive integer (the threads of the run's time loop; 1: the serial loop)")
        if not isinstance(self.max_steps, int) or self.max_steps <= 0:
            bad("max_steps", "a positive integer")
        if self.max_dt_halvings is not None and (not isinstance(self.max_dt_halvings, int)
                                                 or isinstance(self.max_dt_halvings, bool) or self.max_dt_halvings < 0):
            bad("max_dt_halvings", "a non-negative integer (how often a run may halve the time step to avoid a "
                                   "negative depth; 0: a negative depth fails the run)")
        if self.order is not None and (not isinstance(self.order, int) or isinstance(self.order, bool)
                                       or self.order not in (1, 2)):
            bad("order", "1 or 2 (first order, or second order with a limiter)")
        if self.limiter is not None and self.limiter not in LIMITERS:
            bad("limiter", f"one of {', '.join(LIMITERS)}")
        for key in ("scene", "scheme", *PLUGIN_KEYS):
            value = getattr(self, key)
            if value is not None and not isinstance(value, str):
                bad(key, "a plugin name (a string)")
        for key in RUN_PLUGIN_KEYS:
            if not isinstance(getattr(self, key), str):
                bad(key, "a plugin name (a string)")

    def resolve(self, registry, where: str = "run") -> "RunConfig":
        """This configuration with every default filled in and every name checked."""
        scheme = registry.get("scheme", self.scheme, where).obj
        scene = registry.get("scene", self.scene, where).obj
        _check_dimension(registry, self.scheme, scene, where)
        _check_threads(registry, self.scheme, self.threads, where)
        values = {}
        if scheme.discretisation == "cells":
            given = [k for k in PARTICLE_KEYS if getattr(self, k) is not None]
            if given:
                raise ConfigError(f"{where}: {given[0]} is set, but scheme {self.scheme!r} works on cells, "
                                  f"not particles; remove {', '.join(given)} or choose a particle scheme")
        for key in PLUGIN_KEYS:
            if getattr(self, key) is not None and key not in scheme.defaults and key not in RUN_PLUGIN_KEYS:
                raise ConfigError(f"{where}: {key} is set, but scheme {self.scheme!r} takes no {key} "
                                  f"(it takes: {', '.join(sorted(k for k in scheme.defaults if k in PLUGIN_KEYS)) or 'none'})")
        for key in SCHEME_KEYS:
            if getattr(self, key) is not None and key not in scheme.defaults:
                raise ConfigError(f"{where}: {key} is set, but scheme {self.scheme!r} takes no {key}; remove it")
        values.update(self._operator_alias(where))
        for key, default in scheme.defaults.items():
            if getattr(self, key) is None and key not in values:
                values[key] = default
        if values.get("order", self.order) == 1 and "limiter" in scheme.defaults:
            if self.limiter is not None:
                raise ConfigError(f"{where}: limiter = {self.limiter!r} is set with order = 1; "
                                  "a limiter applies to order 2 only")
            values["limiter"] = None  # first order has no limiter
        if self.t_end is None:
            values["t_end"] = scene.t_end
        resolved = replace(self, **values)
        for key, kind in PLUGIN_KEYS.items():
            name = getattr(resolved, key)
            if name is None:
                continue
            entry = registry.get(kind, name, f"{where}: {key}")
            _check_role(entry, key, scheme, where)
        # Without a source plugin the scheme works on (h, hu) (the hydrostatic reconstruction).
        hx_variables = (resolved.source is not None
                        and registry.get("source", resolved.source).properties["variables"] == "HX")
        _check_initial_state(scene, resolved.n, hx_variables, where, resolved.datum)
        return resolved


    def _operator_alias(self, where: str) -> dict:
        """``renormalise = true`` is ``operator = "renormalised"``: the resolved configuration has
        both, consistent (renormalise is true exactly when the operator is renormalised)."""
        if self.renormalise and self.operator not in (None, RENORMALISED):
            raise ConfigError(f"{where}: renormalise = true is operator = {RENORMALISED!r}, but operator = "
                              f"{self.operator!r} is set; keep one of them")
        if self.renormalise is False and self.operator == RENORMALISED:
            raise ConfigError(f"{where}: operator = {RENORMALISED!r} is renormalise = true, but renormalise = false "
                              "is set; keep one of them")
        if self.renormalise:
            return {"operator": RENORMALISED}
        if self.operator is not None:
            return {"renormalise": self.operator == RENORMALISED}
        return {}


def _check_role(entry, key, scheme, where):
    props = entry.properties
    if key == "pair_average" and props["role"] != "pair":
        raise ConfigError(f"{where}: pair_average = {entry.name!r} is an average of role {props['role']!r}, "
                          "a pair average is needed")
    if key == "xbar_average" and props["role"] != "xbar":
        raise ConfigError(f"{where}: xbar_average = {entry.name!r} is an average of role {props['role']!r}, "
                          "an xbar average is needed")
    if key == "source" and props["discretisation"] != scheme.discretisation:
        raise ConfigError(f"{where}: source = {entry.name!r} is written for {props['discretisation']}, "
                          f"but scheme {scheme.name!r} works on {scheme.discretisation}")


def _check_threads(registry, scheme_name, threads, where):
    """More than one thread only for a scheme whose loops take them (registry property
    ``threads``), and no more threads than the machine has cores."""
    if threads == 1:
        return
    if not registry.get("scheme", scheme_name).properties.get("threads", False):
        able = sorted(e.name for e in registry.entries("scheme") if e.properties.get("threads", False))
        raise ConfigError(f"{where}: threads = {threads}, but scheme {scheme_name!r} runs on one thread; "
                          f"use threads = 1, or one of the threaded schemes: {', '.join(able) or 'none'}")
    cores = os.cpu_count() or 1
    if threads > cores:
        raise ConfigError(f"{where}: threads = {threads} is more than the {cores} cores of this machine; "
                          f"threads must be between 1 and {cores}")


def _check_dimension(registry, scheme_name, scene, where):
    """The scheme runs in the scene's dimension (registry property ``dimensions``, 1D only
    when a scheme does not declare it)."""
    dimensions = registry.get("scheme", scheme_name).properties.get("dimensions", (1,))
    if scene.dimension not in dimensions:
        able = sorted(e.name for e in registry.entries("scheme")
                      if scene.dimension in e.properties.get("dimensions", (1,)))
        raise ConfigError(f"{where}: scheme {scheme_name!r} runs in dimension {', '.join(map(str, dimensions))} only, "
                          f"but scene {scene.name!r} is {scene.dimension}D; schemes for {scene.dimension}D scenes: "
                          f"{', '.join(able) or 'none'}")


def _check_initial_state(scene, n, hx_variables, where, datum=0.0):
    """The scene's initial state at the run's cell centres (n cells in 1D; in 2D n along the
    longest side, :func:`~swebench.core.scene.cell_grid`): finite, h >= 0, and Z > 0 where
    h = 0 for the (H, X) schemes (X = h / H needs H > 0), with the run's datum added to Z."""
    import numpy as np

    from swebench.core.geometry import point_label

    if scene.dimension == 1:
        a, b = scene.domain
        blocks = [(a + (np.arange(n) + 0.5) * (b - a) / n,)]
    else:
        blocks = _cell_blocks(scene.domain, n)
    for coords in blocks:
        try:
            state = scene.initial_state(*coords)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        h, z = state[0], state[-1]
        dry_and_low = (h <= 0) & (z + datum <= 0)
        if hx_variables and dry_and_low.any():
            raised = f" (with datum = {datum:g})" if datum else ""
            raise ConfigError(f"{where}: scene {scene.name!r} is dry with Z <= 0{raised} at "
                              f"{point_label(coords, int(np.argmax(dry_and_low)))}; "
                              "the (H, X) schemes need Z > 0 wherever h can vanish (shift the topography)")


#: Cells per block when a 2D initial state is checked: the check needs no more memory than
#: this, whatever the run's size (the run's own memory is checked before it allocates).
CHECK_BLOCK = 1_000_000


def _cell_blocks(domain, n):
    """The 2D cell centres of a run, as coordinate arrays of blocks of whole x-columns."""
    import numpy as np

    from swebench.core.scene import cell_grid

    (nx, ny), _, (xc, yc) = cell_grid(domain, n)
    step = max(1, CHECK_BLOCK // ny)
    for start in range(0, nx, step):
        yield tuple(c.ravel() for c in np.meshgrid(xc[start:start + step], yc, indexing="ij"))


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
