"""The battery of pair operators: antisymmetry, closure, linear consistency and positivity of
the faces on a lattice and on a ±30 % jittered set (and, measured, on a 2D jittered set), the
cost of building one for 10^5 particles, and the lake at rest and conservation with the
hybrid scheme."""

from __future__ import annotations

import time
from typing import Iterator

import numpy as np

from swebench.core.geometry import Domain
from swebench.engine import particles2d
from swebench.engine.particles import apply_operator, build_pairs, lattice, operator_defects, with_ghosts
from swebench.engine.simulate import kernel_derivative
from swebench.kit.checks.report import JITTERED, LAKES, REFERENCE_SCHEMES, Item, Measure, _at_most
from swebench.kit.checks.kernel import _once
from swebench.kit.checks.runs import _bind, lake_at_rest, mass_conservation

#: The particle sets the operator is measured on: the dam break's interval, cubic spline, h = 1.5 dx.
SCENE, KERNEL, H_RATIO, N = "dam-break", "cubic-spline", 1.5, 100
LAYOUTS = {"lattice": {"layout": "uniform", "jitter": 0.0, "seed": 0},
           "jittered 30 %": {"layout": JITTERED["layout"], "jitter": JITTERED["jitter"], "seed": JITTERED["seed"]}}
#: Closure and consistency to this (the consistent operator's solve stops at 1e-9 residuals).
DEFECT_TOL = 1e-9
#: Antisymmetry up to the rounding of w_L (c / w_L) against w_R (c / w_R).
ANTISYMMETRY_TOL = 1e-15
COST_N = 100_000
JITTERED_LAKES = ("lake-immersed", "lake-wavy")
LAKE_STEPS = 1000


def operator_pairs(registry, operator, n=N, layout="uniform", jitter=0.0, seed=0, h_ratio=H_RATIO, kernel=KERNEL):
    """(ghosted set, SPH pairs, the operator's pairs) on the scene's interval."""
    scene = registry.get("scene", SCENE).obj
    k = registry.get("kernel", kernel).obj
    particles = lattice(scene, n, layout, jitter, seed)
    h = h_ratio * particles.spacing
    ghosted = with_ghosts(particles, scene, k.support * h)
    raw = build_pairs(ghosted, kernel_derivative(k, h, scene.dimension, True), k.support * h)
    return ghosted, raw, apply_operator(operator, raw, ghosted, periodic=scene.left.kind == "periodic")


def _faces(ghosted, pairs):
    vol = ghosted.volume
    return vol[pairs.left] * pairs.c_left, vol[pairs.right] * pairs.c_right


def _real(ghosted):
    real = np.zeros(ghosted.x.size, dtype=bool)
    real[ghosted.real] = True
    return real


def antisymmetry(registry, operator, **layout) -> Measure:
    """max_p |w_L c_left - w_R c_right| / |w_L c_left|: the pair's two coefficients are one face."""
    ghosted, _, pairs = operator_pairs(registry, operator, **layout)
    at_left, at_right = _faces(ghosted, pairs)
    gap = np.abs(at_left - at_right) / np.maximum(np.abs(at_left), 1e-300)
    p = int(np.argmax(gap))
    return _at_most(float(gap[p]), ANTISYMMETRY_TOL, f"pair {p} at x = {ghosted.x[pairs.left[p]]:.4g}")


def defect(registry, operator, which: int, **layout) -> Measure:
    """Closure (which = 0) or consistency (1) defect at the real particles (see operator_defects)."""
    ghosted, _, pairs = operator_pairs(registry, operator, **layout)
    value = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, _real(ghosted))[which]
    return _at_most(value, DEFECT_TOL)


def positivity(registry, operator, **layout) -> Measure:
    """min_p c_p / c0_p >= 0: every face keeps the sign of the SPH one (0: a dropped face)."""
    ghosted, raw, pairs = operator_pairs(registry, operator, **layout)
    ratio = np.minimum(*_faces(ghosted, pairs)) / _faces(ghosted, raw)[0]
    p = int(np.argmin(ratio))
    zero = int(np.sum(ratio == 0.0))
    return Measure(float(ratio[p]), bool(ratio[p] >= 0.0), ">= 0",
                   f"smallest at x = {ghosted.x[pairs.left[p]]:.4g}; {zero} of {ratio.size} faces dropped (0)")


def build_cost(registry, operator, n=COST_N) -> Measure:
    """Process CPU seconds to build the operator for n particles (±10 % jitter, h = 1.5 dx), face
    numbering included: a measurement (CPU time, not wall time, on a shared machine)."""
    ghosted, raw, _ = operator_pairs(registry, operator, n=n, layout="jittered", jitter=0.1, seed=1)
    start = time.process_time()
    apply_operator(operator, raw, ghosted, periodic=False)
    seconds = time.process_time() - start
    return Measure(seconds, True, "a measurement", f"{n} particles, process CPU seconds")


#: The 2D set of the battery: ±30 % jittered square lattice, 12 x 7 particles in a walled box.
SET_2D = {"domain": ((0.0, 0.0), (1.0, 0.6)), "edges": dict(left="wall", right="wall", bottom="wall", top="wall"),
          "n": 12, "layout": "square", "jitter": 0.3, "seed": 1}
LABEL_2D = "2D jittered 30 %"


def operator_pairs_2d(registry, operator, kernel=KERNEL, h_ratio=H_RATIO):
    """(ghosted set, SPH pairs, the operator's pairs) on the battery's 2D set (SET_2D)."""
    spec = dict(SET_2D)
    domain = Domain(*spec.pop("domain"))
    ghosted, raw, _ = particles2d.setup(domain, spec.pop("edges"), spec.pop("n"), registry.get("kernel", kernel).obj,
                                        h_ratio, name=kernel, **spec)
    return ghosted, raw, apply_operator(operator, raw, ghosted, periodic=False)


def _measures_2d(registry, operator) -> dict:
    """Antisymmetry, closure, consistency and positivity of the operator on the 2D set."""
    ghosted, raw, pairs = operator_pairs_2d(registry, operator)
    at_left, at_right = _faces(ghosted, pairs)
    gap = float(np.max(np.abs(at_left - at_right) / np.maximum(np.abs(at_left), 1e-300)))
    closure, consistency = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right,
                                            _real(ghosted))
    ratio = float(np.min(np.minimum(at_left, at_right) / _faces(ghosted, raw)[0]))
    return {"antisymmetry": _at_most(gap, ANTISYMMETRY_TOL), "closure": _at_most(closure, DEFECT_TOL),
            "consistency": _at_most(consistency, DEFECT_TOL),
            "positive faces": Measure(ratio, ratio >= 0.0, ">= 0")}


def operator_battery_2d(entry, registry) -> Iterator[Item]:
    """The set's properties in 2D (engine/particles2d.py): measurements, not yet contracts,
    while the engine runs in 1D (``renormalised`` divides by a scalar B_i, not consistent in 2D)."""
    measures = _once(lambda: _measures_2d(registry, entry.obj))
    for what in ("antisymmetry", "closure", "consistency", "positive faces"):
        yield Item(f"{what}[{LABEL_2D}]", False, lambda what=what: measures()[what])


def operator_battery(entry, registry) -> Iterator[Item]:
    props, op = entry.properties, entry.obj
    for label, layout in LAYOUTS.items():
        yield Item(f"antisymmetry[{label}]", bool(props.get("conservative")),
                   lambda layout=layout: antisymmetry(registry, op, **layout))
        yield Item(f"closure[{label}]", bool(props.get("closed")),
                   lambda layout=layout: defect(registry, op, 0, **layout))
        yield Item(f"consistency[{label}]", bool(props.get("consistent")),
                   lambda layout=layout: defect(registry, op, 1, **layout))
        yield Item(f"positive faces[{label}]", bool(props.get("positive")),
                   lambda layout=layout: positivity(registry, op, **layout))
    yield from operator_battery_2d(entry, registry)
    yield Item(f"build cost[{COST_N} particles]", False, lambda: build_cost(registry, op))
    scheme = REFERENCE_SCHEMES["particles"]
    for lake in LAKES:  # the X-bar average and the source take the operator's coefficients
        yield Item(f"lake-at-rest[{lake}, {scheme}]", True,
                   _bind(lake_at_rest, registry, scene=lake, scheme=scheme, operator=entry.name))
    for lake in JITTERED_LAKES:  # closure keeps X-bar in the neighbours' range: round-off stays round-off
        yield Item(f"lake-at-rest[{lake}, {scheme}, jittered, {LAKE_STEPS} steps]", bool(props.get("closed")),
                   _bind(lake_at_rest, registry, scene=lake, scheme=scheme, operator=entry.name, steps=LAKE_STEPS,
                         h_ratio=H_RATIO, **JITTERED))
    for layout, label in ((LAYOUTS["lattice"], ""), (JITTERED, ", jittered")):
        yield Item(f"mass[closed-bump, {scheme}{label}]", bool(props.get("conservative")),
                   _bind(mass_conservation, registry, scene="closed-bump", scheme=scheme, operator=entry.name,
                         h_ratio=H_RATIO, **layout))
