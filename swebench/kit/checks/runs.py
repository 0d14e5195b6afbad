"""Checks that run the engine, shared by the batteries of every kind: the lake at rest,
mass and momentum conservation, a dam break, a smoke run."""

from __future__ import annotations

from typing import Callable, Iterator

import numpy as np

from swebench.kit.checks.report import (REFERENCE_SCHEMES, LAKES, ROUND_OFF, JITTERED, CheckFailed, CheckSkipped, Item, Measure, _at_most)


def _require(registry, kind, name):
    if name not in registry.names(kind):
        raise CheckSkipped(f"{kind} {name!r} is not registered")


def _run(registry, **config):
    from swebench.core.config import RunConfig
    from swebench.runner.run import run

    _require(registry, "scene", config["scene"])
    _require(registry, "scheme", config["scheme"])
    result = run(RunConfig(**config), registry)
    if not result.ok:
        where = f" at t = {result.fail_time:.4g}" if result.fail_time is not None else ""
        where += f", x = {result.fail_x:.4g}" if result.fail_x is not None else ""
        raise CheckFailed(f"the run failed: {result.reason}{where}")
    return result


def lake_at_rest(registry, steps=200, **config) -> Measure:
    """max |hu| and max |h + Z - H| (wet) or |h| (dry) after ``steps`` steps (tol 1e-12)."""
    result = _run(registry, n=80, steps=steps, **config)
    f = result.fields
    h_exact, _ = registry.get("scene", config["scene"]).obj.exact(f.x, 0.0)
    wet = h_exact > 0
    surface = max(np.abs(f.h - h_exact)[wet].max(initial=0.0), np.abs(f.h[~wet]).max(initial=0.0))
    q_max = float(np.abs(f.q).max())
    return _at_most(max(q_max, float(surface)), ROUND_OFF, f"|hu| = {q_max:.2e}, |h + Z - H| = {surface:.2e}")


def _totals(registry, **config):
    scene = registry.get("scene", config["scene"]).obj
    f = _run(registry, n=100, steps=100, **config).fields
    h0, q0, _ = scene.initial_state(f.x)
    return (np.sum(f.volume * h0), np.sum(f.volume * f.h)), (np.sum(f.volume * q0), np.sum(f.volume * f.q))


def mass_conservation(registry, **config) -> Measure:
    """|M(100 steps) - M(0)| / M(0) (tol 1e-12) on a closed or periodic scene."""
    (m0, m1), _ = _totals(registry, **config)
    return _at_most(float(abs(m1 - m0) / m0), ROUND_OFF)


def momentum_conservation(registry, **config) -> Measure:
    """|P(100 steps) - P(0)| / |P(0)| (tol 1e-12) on a periodic scene over a flat bottom."""
    _, (p0, p1) = _totals(registry, **config)
    return _at_most(float(abs(p1 - p0) / abs(p0)), ROUND_OFF)


def scheme_dam_break(registry, **config) -> Measure:
    """L1 depth error on the dam-break scene (Stoker) must halve from N = 100 to N = 400."""
    errors = [_run(registry, scene="dam-break", n=n, **config).metrics["l1_h"] for n in (100, 400)]
    ok = errors[0] < 0.15 and errors[1] < errors[0] / 2.0
    return Measure(f"{errors[0]:.3g} -> {errors[1]:.3g}", ok, "L1(100) < 0.15, L1(400) < L1(100)/2")


def smoke_run(registry, steps=20, n=50, **config) -> Measure:
    """A short run finishes with finite fields."""
    f = _run(registry, n=n, steps=steps, **config).fields
    finite = all(np.all(np.isfinite(a)) for a in (f.h, f.q))
    return Measure(f"{steps} steps", bool(finite), "ok, finite", "" if finite else "non-finite fields")


def _layouts(scheme):
    """Uniform, and jittered particles for the particle scheme (where s_i = Σ w W' != 0)."""
    return [({}, "")] + ([(JITTERED, ", jittered")] if scheme == REFERENCE_SCHEMES["particles"] else [])


def _bind(func, registry, **config) -> Callable[[], Measure]:
    # A closure per item: the loops above would otherwise bind their last values.
    return lambda: func(registry, **config)


def _well_balanced_and_conservative(entry, registry, schemes, key) -> Iterator[Item]:
    """Lake at rest (declared by ``well_balanced``), mass on closed-bump (always),
    momentum on raised-periodic (declared by ``conservative``), with ``key = entry.name``."""
    props = entry.properties
    for scheme in schemes:
        for lake in LAKES:
            yield Item(f"lake-at-rest[{lake}, {scheme}]", bool(props.get("well_balanced")),
                       _bind(lake_at_rest, registry, scene=lake, scheme=scheme, **{key: entry.name}))
        for layout, label in _layouts(scheme):
            yield Item(f"mass[closed-bump, {scheme}{label}]", True, _bind(
                mass_conservation, registry, scene="closed-bump", scheme=scheme, **layout, **{key: entry.name}))
            yield Item(f"momentum[raised-periodic, {scheme}{label}]", bool(props.get("conservative")), _bind(
                momentum_conservation, registry, scene="raised-periodic", scheme=scheme, **layout,
                **{key: entry.name}))


