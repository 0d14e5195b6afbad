"""The battery of time integrators: convex Shu-Osher weights, consistency and order (of the
stability polynomial and measured in time on a smooth flow), and runs that an Euler step
passes under the CFL condition (the lake at rest, positivity on a dry-bed dam break)."""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np
from numpy.polynomial import polynomial as P

from swebench.kit.checks.report import LAKES, REFERENCE_SCHEMES, Item, Measure, _at_most
from swebench.kit.checks.runs import _bind, _run, lake_at_rest

#: alpha_k + beta_k may miss 1 by rounding (1/3 + 2/3 in binary), no more.
SUM_TOL = 1e-14
#: A stability polynomial coefficient matches 1/j! to this.
TAYLOR_TOL = 1e-12
#: The smooth flow of the temporal order: a periodic wave with a current, no shock by t = 0.1.
SMOOTH = dict(scene="flat-periodic", n=100, t_end=0.1)
#: CFL numbers of the temporal order (fixed grid) and of the reference run.
ORDER_CFLS = (0.2, 0.1, 0.05)
REFERENCE_CFL = 0.004
#: How far below its declared order the measured temporal EOC may fall.
EOC_SLACK = 0.15


def convex_weights(integrator) -> Measure:
    """Every stage a convex combination: alpha, beta >= 0 and alpha + beta = 1 (tol 1e-14).

    Then a stage is a convex combination of states an Euler step of the same dt produces, so
    h >= 0 and the lake at rest carry over from the Euler step (Shu & Osher 1988)."""
    worst, where = 0.0, ""
    for k, (a, b) in enumerate(zip(integrator.alpha, integrator.beta), 1):
        defects = {"alpha < 0": -a, "beta < 0": -b, "alpha + beta != 1": abs(a + b - 1.0)}
        for what, defect in defects.items():
            if defect > worst:
                worst, where = defect, f"stage {k}: {what} (alpha = {a!r}, beta = {b!r})"
    return _at_most(worst, SUM_TOL, where)


def stability_polynomial(integrator) -> np.ndarray:
    """Coefficients of R(z), U^{n+1} = R(dt lambda) U^n on u' = lambda u: R_0 = 1,
    R_k = alpha_k + beta_k (1 + z) R_{k-1}."""
    r = np.array([1.0])
    for a, b in zip(integrator.alpha, integrator.beta):
        r = P.polyadd([a], b * P.polymul([1.0, 1.0], r))
    return r


def linear_order(integrator) -> int:
    """The largest p with R(z) = exp(z) + O(z^{p+1}): the order on linear problems."""
    r = stability_polynomial(integrator)
    p = 0
    while p + 1 < r.size and abs(r[p + 1] - 1.0 / math.factorial(p + 1)) <= TAYLOR_TOL:
        p += 1
    return p


def consistency(integrator) -> Measure:
    """First order at least: R(z) = 1 + z + O(z^2), i.e. the stages add up to one step dt."""
    r = stability_polynomial(integrator)
    slope = r[1] if r.size > 1 else 0.0
    return _at_most(abs(slope - 1.0), TAYLOR_TOL, f"R'(0) = {slope!r}, the fraction of dt a step advances")


def order_of_stability_polynomial(integrator, order: int) -> Measure:
    """R(z) matches exp(z) up to z^order (necessary for order ``order``)."""
    p = linear_order(integrator)
    return Measure(p, p >= order, f">= {order}", "" if p >= order else f"R(z) = exp(z) + O(z^{p + 1}) only")


def temporal_errors(registry, integrator: str, scheme: str, cfls=ORDER_CFLS, reference: str | None = None,
                    reference_cfl: float = REFERENCE_CFL) -> list[float]:
    """max|U - U_ref| (h and q) at t = 0.1 on the smooth flow, on one grid, for each CFL:
    the spatial error is the same in every run, so what is left is the temporal error of
    ``integrator``, against ``reference`` (default: the same integrator) at a far smaller CFL."""
    ref = _run(registry, scheme=scheme, integrator=reference or integrator, cfl=reference_cfl, **SMOOTH).fields
    errors = []
    for cfl in cfls:
        f = _run(registry, scheme=scheme, integrator=integrator, cfl=cfl, **SMOOTH).fields
        errors.append(float(max(np.abs(f.h - ref.h).max(), np.abs(f.q - ref.q).max())))
    return errors


def eocs(errors, ratio: float = 2.0) -> list[float]:
    return [math.log(e0 / e1) / math.log(ratio) for e0, e1 in zip(errors, errors[1:])]


def temporal_order(registry, integrator: str, order: int, scheme: str) -> Measure:
    """The temporal EOC (CFL 0.2 -> 0.1 -> 0.05 on a fixed grid) is at least order - 0.15."""
    errors = temporal_errors(registry, integrator, scheme)
    rates = eocs(errors)
    worst = min(rates)
    text = ", ".join(f"{e:.2e}" for e in errors)
    return Measure(round(worst, 3), worst >= order - EOC_SLACK, f">= {order - EOC_SLACK:g}",
                   f"errors {text} at CFL {', '.join(map(str, ORDER_CFLS))}")


def positivity_run(registry, scene: str, scheme: str, integrator: str) -> Measure:
    """A run to the scene's end at CFL 0.45 keeps h >= 0 (it fails on a depth that no halving
    of dt keeps >= 0); the smallest depth is reported."""
    result = _run(registry, scene=scene, scheme=scheme, integrator=integrator, n=100, cfl=0.45)
    low = float(result.fields.h.min())
    return Measure(low, low >= 0.0, "min h >= 0",
                   f"{result.diagnostics['dt_reductions']} time-step halvings")


def integrator_battery(entry, registry) -> Iterator[Item]:
    integrator, order = entry.obj, entry.properties["order"]
    yield Item("convex-weights", True, lambda: convex_weights(integrator))
    yield Item("consistency", True, lambda: consistency(integrator))
    yield Item(f"order[stability polynomial, {order}]", True, lambda: order_of_stability_polynomial(integrator, order))
    for scheme in REFERENCE_SCHEMES.values():
        yield Item(f"temporal-order[{SMOOTH['scene']}, {scheme}]", True,
                   _bind(temporal_order, registry, integrator=entry.name, order=order, scheme=scheme), engine=True)
        for lake in LAKES:
            yield Item(f"lake-at-rest[{lake}, {scheme}]", True,
                       _bind(lake_at_rest, registry, scene=lake, scheme=scheme, integrator=entry.name), engine=True)
        yield Item(f"positivity[ritter, {scheme}]", True,
                   _bind(positivity_run, registry, scene="ritter", scheme=scheme, integrator=entry.name), engine=True)
