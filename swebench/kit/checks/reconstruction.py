"""The battery of reconstructions: a limited slope slope(a, b) of the backward and forward
differences, checked pointwise on a grid of differences (signs, magnitudes from 1e-8 to 1e8):
no new extrema, Sweby's TVD region, second order on smooth data, scale invariance, symmetry,
and the compiled function equal to the Python one."""

from __future__ import annotations

import itertools
from typing import Iterator

import numpy as np

from swebench.engine.codegen import jit_plugin
from swebench.kit.checks.report import Item, Measure, _at_most

#: The differences the checks sweep: both signs, zero, and magnitudes over 16 decades.
MAGNITUDES = (0.0, 1e-8, 1e-3, 0.3, 0.5, 1.0, 1.7, 2.0, 3.0, 10.0, 1e3, 1e8)
#: Relative rounding allowed where the property is an identity (scaling, symmetry, phi(1) = 1).
RELATIVE_TOL = 1e-14
#: The scale factors of the scale-invariance check (a slope has the units of the variable).
SCALES = (-1.0, 2.0, 1e-6, 1e6)


def differences() -> list[tuple[float, float]]:
    values = sorted({s * m for m in MAGNITUDES for s in (1.0, -1.0)})
    return list(itertools.product(values, values))


def _worst(defects) -> Measure:
    """The largest (defect, where) of a list, as a Measure against RELATIVE_TOL."""
    defect, where = max(defects, key=lambda item: item[0], default=(0.0, ""))
    return _at_most(defect, RELATIVE_TOL, where)


def no_new_extrema(slope) -> Measure:
    """slope(a, b) = 0 where a and b differ in sign or one vanishes (a local extremum stays flat)."""
    return _worst((abs(slope(a, b)) / max(abs(a), abs(b), 1e-300), f"slope({a:g}, {b:g}) = {slope(a, b):g}")
                  for a, b in differences() if a * b <= 0.0)


def tvd_region(slope) -> Measure:
    """Sweby's region: 0 <= phi(theta) <= min(2 theta, 2), i.e. s has the sign of b and
    |s| <= 2 min(|a|, |b|) (Sweby 1984)."""
    defects = []
    for a, b in differences():
        if a * b <= 0.0:
            continue
        s = slope(a, b)
        scale = min(abs(a), abs(b))
        excess = max(abs(s) - 2.0 * scale, 0.0) / scale if s * b >= 0.0 else abs(s) / scale
        defects.append((excess, f"slope({a:g}, {b:g}) = {s:g}"))
    return _worst(defects)


def second_order(slope) -> Measure:
    """Second order on smooth data: slope(a, a) = a (phi(1) = 1), and between minmod and
    superbee (Sweby's second-order region) where a and b have the same sign."""
    defects = []
    for a, b in differences():
        if a * b <= 0.0:
            continue
        s = abs(slope(a, b))
        low, high = min(abs(a), abs(b)), max(min(2 * abs(a), abs(b)), min(abs(a), 2 * abs(b)))
        scale = max(abs(a), abs(b))
        outside = max(low - s, s - high, 0.0) / scale
        if a == b:
            outside = max(outside, abs(slope(a, b) - a) / abs(a))
        defects.append((outside, f"slope({a:g}, {b:g}) = {slope(a, b):g}"))
    return _worst(defects)


def scale_invariance(slope) -> Measure:
    """slope(k a, k b) = k slope(a, b): the slope does not depend on the variable's units or sign."""
    defects = []
    for (a, b), k in itertools.product(differences(), SCALES):
        s, ks = slope(a, b), slope(k * a, k * b)
        defects.append((abs(ks - k * s) / max(abs(k * s), abs(k) * max(abs(a), abs(b)), 1e-300),
                        f"k = {k:g}, a = {a:g}, b = {b:g}"))
    return _worst(defects)


def symmetry(slope) -> Measure:
    """slope(a, b) = slope(b, a): backward and forward differences weigh the same."""
    return _worst((abs(slope(a, b) - slope(b, a)) / max(abs(a), abs(b), 1e-300), f"a = {a:g}, b = {b:g}")
                  for a, b in differences())


def first_order(slope) -> Measure:
    """A reconstruction of order 1 is no reconstruction: slope = 0 everywhere."""
    return _worst((abs(slope(a, b)) / max(abs(a), abs(b), 1e-300), f"slope({a:g}, {b:g}) = {slope(a, b):g}")
                  for a, b in differences())


def compiled_agrees(slope) -> Measure:
    """The compiled function (as the loops call it) equals the Python one to the bit."""
    compiled = jit_plugin(slope)
    worst, where = 0.0, ""
    for a, b in differences():
        gap = abs(compiled(a, b) - slope(a, b))
        if gap > worst:
            worst, where = gap, f"a = {a:g}, b = {b:g}"
    return Measure(worst, worst == 0.0, "0 (bit-identical)", where)


def reconstruction_battery(entry, registry) -> Iterator[Item]:
    slope, props = entry.obj, entry.properties
    yield Item("compiles", True, lambda: compiled_agrees(slope))
    if props["order"] == 1:
        yield Item("first-order[no slope]", True, lambda: first_order(slope))
        return
    yield Item("no-new-extrema", True, lambda: no_new_extrema(slope))
    yield Item("scale-invariance", True, lambda: scale_invariance(slope))
    yield Item("second-order[phi(1) = 1, Sweby region]", props["tvd"], lambda: second_order(slope))
    yield Item("tvd[Sweby region]", props["tvd"], lambda: tvd_region(slope))
    yield Item("symmetry", bool(props.get("symmetric")), lambda: symmetry(slope))
