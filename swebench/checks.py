"""The conformance battery: ``swebench check KIND NAME`` and :func:`check`.

Every registered plugin, built-in or third-party, can be checked against the contract of its
kind. A check measures one property and compares it with a tolerance. Properties every
plugin of a kind must have (a flux is consistent, a kernel is normalised, a scheme runs) are
always *declared*; properties a plugin may or may not claim (``positive=True`` for a flux,
``well_balanced=True`` or ``conservative=True`` for a source or an average) are declared
only when the plugin claims them. An undeclared property is still measured and reported as
"not declared": a measurement, never a failure.

The checks are plain functions returning a :class:`Measure`, so the contract tests in
``tests/`` call the same code (this module is the one place the checks live). They come in
two sorts: pointwise checks of the plugin's function (fast, pure Python) and engine checks
that run a scene with one of the reference schemes. A flux that fails a pointwise contract
check is not run through the engine: its runs would only repeat the failure, slowly.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from .errors import PluginError
from .registry import KINDS

G = 9.81
#: Depth at or below which a flux takes a state as dry (as the built-in fluxes do).
DRY = 1e-12
#: The schemes a flux, source or average is paired with, by discretisation.
REFERENCE_SCHEMES = {"particles": "sph-wb", "cells": "hydrostatic-upwind"}
LAKES = ("lake-immersed", "lake-emerged")
#: Relative round-off allowed for conservation and the lake at rest (O(n) sums over 100-200 steps).
ROUND_OFF = 1e-12
JITTERED = {"layout": "jittered", "jitter": 0.3, "seed": 1}

PASSED, FAILED, SKIPPED, NOT_DECLARED = "passed", "failed", "skipped", "not declared"


# -- the report --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Measure:
    """What one check measured: the worst value found, whether it is within the tolerance,
    the tolerance as text, and where the worst case is (or why it failed)."""

    value: float | str
    ok: bool
    tolerance: str
    detail: str = ""


@dataclass(frozen=True)
class Check:
    """One line of the report."""

    name: str
    outcome: str  # passed, failed, skipped or not declared
    measured: float | str
    tolerance: str
    declared: bool
    detail: str = ""

    @property
    def passed(self) -> bool:
        return self.outcome == PASSED


@dataclass
class Report:
    """The battery's result for one plugin. ``ok``: every declared property holds."""

    kind: str
    name: str
    origin: str
    properties: dict = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if c.outcome == FAILED]

    def __getitem__(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def format(self) -> str:
        rows = [(c.name, c.outcome, _format_value(c.measured), c.tolerance) for c in self.checks]
        declared = ", ".join(f"{k} = {v}" for k, v in sorted(self.properties.items()))
        lines = [f"{self.kind} {self.name}, from {self.origin}", f"properties: {declared or 'none'}", "",
                 _table(("check", "result", "measured", "tolerance"), rows)]
        notes = [f"  {c.name}: {c.detail}" for c in self.checks if c.detail and not c.passed]
        if notes:
            lines += ["", "notes:", *notes]
        counts = {o: sum(c.outcome == o for c in self.checks) for o in (PASSED, FAILED, NOT_DECLARED, SKIPPED)}
        verdict = "all declared properties hold" if self.ok else \
            "FAILED: " + ", ".join(c.name for c in self.failed)
        lines += ["", f"{len(self.checks)} checks: " + ", ".join(f"{n} {o}" for o, n in counts.items())
                  + f"; {verdict}"]
        return "\n".join(lines)

    __str__ = format


def _format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.2e}"
    return str(value)


def _table(header, rows) -> str:
    widths = [max([len(h), *(len(r[i]) for r in rows)]) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:{w}}}" for w in widths)
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    return "\n".join(line.rstrip() for line in lines + [fmt.format(*r) for r in rows])


class CheckFailed(Exception):
    """Raised inside a check when a measurement cannot even be made (a run failed, ...)."""


class CheckSkipped(Exception):
    """Raised inside a check that does not apply (a reference scene or scheme is missing)."""


@dataclass(frozen=True)
class Item:
    """A check to run: its name, whether the property is declared, how to measure it."""

    name: str
    declared: bool
    measure: Callable[[], Measure]
    engine: bool = False


def _evaluate(item: Item) -> Check:
    try:
        m = item.measure()
    except CheckSkipped as exc:
        return Check(item.name, SKIPPED, "", "", item.declared, str(exc))
    except CheckFailed as exc:
        m = Measure("n/a", False, "", str(exc))
    except Exception as exc:  # a plugin that raises fails the check; the battery goes on
        m = Measure("raised", False, "", f"raised {type(exc).__name__}: {exc}")
    if not item.declared:
        # A measurement only; a note only says why it misses the tolerance, when that is known.
        detail = "" if m.ok else m.detail
        return Check(item.name, NOT_DECLARED, m.value, m.tolerance, False, detail)
    return Check(item.name, PASSED if m.ok else FAILED, m.value, m.tolerance, True, m.detail)


def check(registry, kind: str, name: str) -> Report:
    """Run the battery of ``kind`` on the registered plugin ``name``."""
    if kind not in BATTERIES:
        raise PluginError(f"unknown plugin kind {kind!r}; kinds are: {', '.join(KINDS)}")
    entry = registry.get(kind, name)
    report = Report(kind, name, entry.origin, dict(entry.properties))
    for item in BATTERIES[kind](entry, registry):
        if item.engine and any(c.declared and c.outcome == FAILED for c in report.checks):
            report.checks.append(Check(item.name, SKIPPED, "", "", item.declared,
                                       "not run: a pointwise contract check failed"))
            continue
        report.checks.append(_evaluate(item))
    return report


# -- helpers -------------------------------------------------------------------------------------

def _worst(values) -> float:
    """The largest value, NaN counting as infinitely bad (so a NaN never passes)."""
    return max((math.inf if math.isnan(v) else v for v in values), default=0.0)


def _at_most(value: float, tol: float, detail: str = "") -> Measure:
    return Measure(value, bool(value <= tol), f"<= {tol:g}", detail)


def _finite_pair(f) -> bool:
    return len(f) == 2 and all(isinstance(v, float) and math.isfinite(v) for v in f)


# -- fluxes: pointwise checks --------------------------------------------------------------------

# Wet states (h, q): subcritical and supercritical, both signs of u, small and large depths.
WET = [
    (1.0, 0.0), (1.0, 0.5), (2.0, -1.0), (0.5, 3.0), (3.0, -20.0), (5.0, 0.0),
    (1e-3, 1e-4), (1e-3, -5e-3), (10.0, 5.0), (0.2, 0.2 * 9.0),
]
# Near-dry states around the dry threshold, with ordinary velocities.
NEAR_DRY = [(h, h * u) for h in (1e-14, 1e-12, 1e-11, 1e-9, 1e-6) for u in (0.0, 1.0, -5.0)]
# Sonic states u = +-c, exactly and to within a relative 1e-9.
SONIC = [(h, s * f * h * math.sqrt(G * h)) for h in (1e-3, 0.5, 1.0, 4.0)
         for s in (1.0, -1.0) for f in (1.0, 1.0 - 1e-9, 1.0 + 1e-9)]


def physical_flux(h, q, g=G):
    return q, q * q / h + 0.5 * g * h * h


def random_state(rng, dry_fraction=0.2):
    """A random (h, q) with h in [0, 5] (exactly 0 with probability dry_fraction), |u| <= 8."""
    if rng.random() < dry_fraction:
        return 0.0, 0.0
    h = rng.choice([rng.uniform(0.0, 5.0), 10.0 ** rng.uniform(-6.0, 0.0)])
    return h, h * rng.uniform(-8.0, 8.0)


def near_dry_state(rng):
    """A random (h, q): dry (h = 0, or 0 < h <= DRY with q = 0) or barely wet (DRY < h < 10^-3,
    |u| <= 8). A dry state carries no discharge: that is the convention positivity relies on
    (what a flux does with q on a dry side is the dry-states check)."""
    r = rng.random()
    if r < 0.2:
        return 0.0, 0.0
    if r < 0.3:
        return 10.0 ** rng.uniform(-16.0, -12.0), 0.0
    h = 10.0 ** rng.uniform(-12.0, -3.0)
    return h, h * rng.uniform(-8.0, 8.0)


def _consistency_error(flux, states) -> Measure:
    worst, where = 0.0, ""
    for h, q in states:
        f_h, f_q = flux(h, q, h, q, G)
        e_h, e_q = physical_flux(h, q)
        error = _worst([abs(f_h - e_h), abs(f_q - e_q)]) / max(abs(e_h), abs(e_q))
        if not error <= worst:
            worst, where = error, f"worst at (h, q) = ({h:g}, {q:g}): F = ({f_h:.17g}, {f_q:.17g})"
    return _at_most(worst, 1e-13, where)


def flux_consistency(flux) -> Measure:
    """F(U, U) = F(U) on wet states, relative to the flux's magnitude (tol 1e-13)."""
    return _consistency_error(flux, WET)


def flux_sonic_consistency(flux) -> Measure:
    """F(U, U) = F(U) at and next to the sonic points u = +-c (tol 1e-13)."""
    return _consistency_error(flux, SONIC)


def flux_mirror_symmetry(flux) -> Measure:
    """F_h(h_r, -q_r, h_l, -q_l) = -F_h and F_q(...) = F_q on 2000 random pairs (tol 1e-12)."""
    rng = random.Random(12345)
    worst, where = 0.0, ""
    for _ in range(2000):
        h_l, q_l = random_state(rng)
        h_r, q_r = random_state(rng)
        f_h, f_q = flux(h_l, q_l, h_r, q_r, G)
        m_h, m_q = flux(h_r, -q_r, h_l, -q_l, G)
        scale = max(abs(f_h), abs(f_q), 1e-300)
        error = _worst([abs(m_h + f_h), abs(m_q - f_q)]) / scale
        if not error <= worst:
            worst, where = error, f"worst at U_l = ({h_l:g}, {q_l:g}), U_r = ({h_r:g}, {q_r:g})"
    return _at_most(worst, 1e-12, where)


def flux_dry_states(flux) -> Measure:
    """Dry and near-dry states give finite 2-tuples of floats; both sides dry give (0, 0);
    still water next to a dry cell flows into it with at most its own pressure."""
    problems = []
    for q_l, q_r in [(0.0, 0.0), (0.3, -0.2)]:
        f = flux(0.0, q_l, 0.0, q_r, G)
        if f != (0.0, 0.0):
            problems.append(f"both dry with q = ({q_l}, {q_r}) gives {f}, not (0, 0)")
    partners = WET + NEAR_DRY + [(0.0, 0.0)]
    for a in [(0.0, 0.0)] + NEAR_DRY:
        for b in partners:
            for f in (flux(*a, *b, G), flux(*b, *a, G)):
                if not _finite_pair(f):
                    problems.append(f"states {a}, {b} give {f}")
    # Tolerance 1e-14 relative to g h^2 / 2.
    for h in (1e-3, 1.0, 5.0):
        f_h, f_q = flux(h, 0.0, 0.0, 0.0, G)
        if not (f_h > 0.0 and 0.0 <= f_q <= 0.5 * G * h * h * (1 + 1e-14)):
            problems.append(f"still water h = {h} next to a dry cell gives ({f_h}, {f_q})")
    count = f"{len(problems)} violation" + ("" if len(problems) == 1 else "s")
    return Measure(count, not problems, "0 violations", "; ".join(problems[:3]))


def fv_run(flux, h, q, g, dx, t_end, cfl=0.5, check=None, max_steps=10_000):
    """First-order FV on a flat bottom, transmissive boundaries, CFL on max(|u| + c).

    ``check(h)`` is called after every step. Returns the final (h, q) as arrays. Plain
    Python, so that a flux is checked before (and independently of) the compiled engine.
    The runs of the battery take at most ~400 steps; a broken flux can make the time step
    collapse (huge velocities in near-empty cells), so more than ``max_steps`` is a failure.
    """
    h = np.array(h, dtype=float)
    q = np.array(q, dtype=float)
    n = h.size
    t = 0.0
    f_h = np.empty(n + 1)
    f_q = np.empty(n + 1)
    while t < t_end * (1 - 1e-12):
        wet = h > DRY
        u = np.where(wet, q / np.where(wet, h, 1.0), 0.0)
        smax = np.max(np.abs(u) + np.sqrt(g * np.maximum(h, 0.0)))
        if not (np.isfinite(smax) and np.all(np.isfinite(q))):  # else dt = 0: no end
            raise CheckFailed(f"the first-order FV run blew up (non-finite state) at t = {t:.3g}")
        dt = min(cfl * dx / smax, t_end - t)
        hg = [float(h[0])] + h.tolist() + [float(h[-1])]
        qg = [float(q[0])] + q.tolist() + [float(q[-1])]
        for k in range(n + 1):
            f_h[k], f_q[k] = flux(hg[k], qg[k], hg[k + 1], qg[k + 1], g)
        lam = dt / dx
        h = h - lam * (f_h[1:] - f_h[:-1])
        q = q - lam * (f_q[1:] - f_q[:-1])
        t += dt
        if check is not None:
            check(h)
        max_steps -= 1
        if max_steps == 0:
            raise CheckFailed(f"the first-order FV run's time step collapsed (dt = {dt:.2e} at t = {t:.3g})")
    return h, q


def riemann_initial(n, h_l, u_l, h_r, u_r):
    x = (np.arange(n) + 0.5) / n
    h = np.where(x < 0.5, h_l, h_r)
    return x, h, h * np.where(x < 0.5, u_l, u_r)


def _min_depth_run(flux, n, h_l, u_l, h_r, u_r, g, t_end):
    """(x, final h, smallest depth over all steps) of a Riemann problem on [0, 1]."""
    x, h, q = riemann_initial(n, h_l, u_l, h_r, u_r)
    lowest = [math.inf]

    def track(h):
        lowest[0] = min(lowest[0], float(np.min(h)) if np.all(np.isfinite(h)) else -math.inf)

    h, _ = fv_run(flux, h, q, g, 1.0 / n, t_end, check=track)
    return x, h, lowest[0]


def flux_wet_dam_break(flux) -> Measure:
    """A wet dam break 5 | 1 runs: finite, h > 0 (any flux, positive or not)."""
    x, h, q = riemann_initial(100, 5.0, 0.0, 1.0, 0.0)
    h, q = fv_run(flux, h, q, G, 0.01, t_end=0.05)
    finite = bool(np.all(np.isfinite(h)) and np.all(np.isfinite(q)))
    low = float(h.min()) if finite else math.nan
    return Measure(low, finite and low > 0.0, "finite, > 0", "" if finite else "non-finite values")


def flux_positivity_one_step(flux, near_dry=False) -> Measure:
    """h_i - λ (F_h(i, i+1) - F_h(i-1, i)) >= 0 for 5000 random triples under λ max(|u| + c) = 1/2.

    Tolerance: -1e-14 times the largest depth of the triple. ``near_dry``: depths 10^-16 ... 10^-3.
    """
    rng = random.Random(2024 if not near_dry else 4202)
    draw = near_dry_state if near_dry else (lambda r: random_state(r, dry_fraction=0.3))
    worst, where = math.inf, ""
    for _ in range(5000):
        states = [draw(rng) for _ in range(3)]
        smax = max(abs(q / h) + math.sqrt(G * h) if h > DRY else 0.0 for h, q in states)
        if smax == 0.0:
            continue
        lam = 0.5 / smax
        (h0, q0), (h1, q1), (h2, q2) = states
        h_new = h1 - lam * (flux(h1, q1, h2, q2, G)[0] - flux(h0, q0, h1, q1, G)[0])
        relative = h_new / max(h0, h1, h2)
        relative = -math.inf if math.isnan(relative) else relative  # NaN is the worst case
        if relative < worst:
            triple = ", ".join(f"({h:.3g}, {q:.3g})" for h, q in states)
            worst, where = relative, f"worst triple (h, q) = {triple}: h_new = {h_new:.3g}"
    return Measure(worst, worst >= -1e-14, ">= -1e-14 (min h_new / max h)", where)


def flux_positivity_dry_dam_break(flux) -> Measure:
    """Dam break h = 1 | 0: min h >= 0 (tol -1e-14) at every step; the front advances."""
    x, h, lowest = _min_depth_run(flux, 100, 1.0, 0.0, 0.0, 0.0, G, t_end=0.06)
    front = bool(h[x > 0.6].max() > 1e-3)  # the wet front has travelled more than 10 cells
    return Measure(lowest, lowest >= -1e-14 and front, ">= -1e-14; front past x = 0.6",
                   "" if front else "the wet front did not advance past x = 0.6")


def flux_positivity_vacuum(flux) -> Measure:
    """u = -3 | +3, h = 1, g = 1: u_r - u_l = 6 > 4c = 4, so a vacuum opens in the middle.

    min h >= 0 (tol -1e-14) at every step; the middle depth has dropped below 0.1.
    """
    x, h, lowest = _min_depth_run(flux, 100, 1.0, -3.0, 1.0, 3.0, 1.0, t_end=0.1)
    opened = bool(h[np.abs(x - 0.5) < 0.05].max() < 0.1)
    return Measure(lowest, lowest >= -1e-14 and opened, ">= -1e-14; middle h < 0.1",
                   "" if opened else "no vacuum opened in the middle")


def _transonic_family(flux, mirrored: bool, ds: float):
    """Fluxes of a 1-rarefaction pair (u + 2c equal on both sides, h = 1 | 0.8) whose velocities
    are shifted by s in [-1, 1]: both states cross the sonic point u = c on the way. Mirrored:
    the same pairs reflected, so the states cross u = -c."""
    c_l, c_r = math.sqrt(G), math.sqrt(G * 0.8)
    u_l = c_l - 0.3
    u_r = u_l + 2.0 * (c_l - c_r)
    values = []
    for s in np.arange(-1.0, 1.0 + 0.5 * ds, ds):
        l, r = (1.0, 1.0 * (u_l + s)), (0.8, 0.8 * (u_r + s))
        values.append(flux(r[0], -r[1], l[0], -l[1], G) if mirrored else flux(*l, *r, G))
    return np.array(values, dtype=float)


def flux_sonic_continuity(flux, ds=2e-5) -> Measure:
    """The flux is continuous across u = +-c along a transonic rarefaction family.

    Measured: the discrete Lipschitz constant max|ΔF| / (Δs max|F|) with Δs = 2e-5; smooth
    fluxes give ~0.4, a jump of 2e-4 of the flux scale gives 10 (the tolerance).
    """
    worst = 0.0
    for mirrored in (False, True):
        f = _transonic_family(flux, mirrored, ds)
        if not np.all(np.isfinite(f)):
            return Measure(math.inf, False, "<= 10", "non-finite flux on the transonic family")
        lipschitz = np.abs(np.diff(f, axis=0)).max() / (ds * np.abs(f).max())
        worst = max(worst, float(lipschitz))
    return _at_most(worst, 10.0)


def stoker_depth(x, t, h_l=5.0, h_r=1.0, x0=0.5, g=G):
    """Exact depth of the wet dam break (Stoker), u = 0 on both sides."""
    from .exact import stoker_dam_break

    return stoker_dam_break(x, t, h_l, h_r, x0, g)[0]


def flux_dam_break_convergence(flux, h_r=1.0) -> Measure:
    """Dam break h = 5 | h_r, u = 0, on [0, 1] to t = 0.05 against Stoker's exact solution.

    h_r = 1 is the talk's case; with h_r = 0.1 the rarefaction is transonic (sonic point at
    the dam), where Roe's flux without an entropy fix keeps an expansion shock and converges
    far too slowly (ratio ~1.6). The L1 depth error must drop by >= 2x from N = 100 to 400
    (first-order fluxes give ~2.5-3, an L1 rate ~0.7-0.8); the bound L1 < 0.15 at N = 100
    (observed 0.06-0.12, Rusanov the largest) catches a grossly wrong flux.
    """
    errors = []
    for n in (100, 400):
        x, h, q = riemann_initial(n, 5.0, 0.0, h_r, 0.0)
        h, q = fv_run(flux, h, q, G, 1.0 / n, t_end=0.05)
        errors.append(float(np.abs(h - stoker_depth(x, 0.05, h_r=h_r)).sum() / n))
    ok = errors[0] < 0.15 and errors[1] < errors[0] / 2.0
    return Measure(f"{errors[0]:.3g} -> {errors[1]:.3g}", ok, "L1(100) < 0.15, L1(400) < L1(100)/2")


def flux_compiled_matches_python(flux) -> Measure:
    """The flux compiled as the engine compiles it gives the Python values (relative 1e-14)."""
    from .engine.codegen import jit_plugin

    compiled = jit_plugin(flux)
    rng = random.Random(7)
    pairs = [(s, s) for s in WET] + [((0.0, 0.0), s) for s in WET] + [(s, (0.0, 0.0)) for s in WET]
    pairs += [((0.0, 0.0), (0.0, 0.0))]
    pairs += [(random_state(rng), random_state(rng)) for _ in range(300)]
    worst = 0.0
    for (h_l, q_l), (h_r, q_r) in pairs:
        py = flux(h_l, q_l, h_r, q_r, G)
        nb = compiled(h_l, q_l, h_r, q_r, G)
        scale = max(abs(py[0]), abs(py[1]), 1e-300)
        worst = max(worst, _worst([abs(nb[0] - py[0]), abs(nb[1] - py[1])]) / scale)
    return _at_most(worst, 1e-14)


# -- engine checks (any kind) ----------------------------------------------------------------------

def _require(registry, kind, name):
    if name not in registry.names(kind):
        raise CheckSkipped(f"{kind} {name!r} is not registered")


def _run(registry, **config):
    from .config import RunConfig
    from .run import run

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


def smoke_run(registry, steps=20, **config) -> Measure:
    """A short run finishes with finite fields."""
    f = _run(registry, n=50, steps=steps, **config).fields
    finite = all(np.all(np.isfinite(a)) for a in (f.h, f.q))
    return Measure(f"{steps} steps", bool(finite), "ok, finite", "" if finite else "non-finite fields")


# -- batteries by kind ----------------------------------------------------------------------------

def _layouts(scheme):
    """Uniform, and jittered particles for the particle scheme (where s_i = Σ w W' != 0)."""
    return [({}, "")] + ([(JITTERED, ", jittered")] if scheme == REFERENCE_SCHEMES["particles"] else [])


def flux_battery(entry, registry) -> Iterator[Item]:
    flux = entry.obj
    positive = bool(entry.properties.get("positive"))
    yield Item("consistency", True, lambda: flux_consistency(flux))
    yield Item("mirror-symmetry", True, lambda: flux_mirror_symmetry(flux))
    yield Item("dry-states", True, lambda: flux_dry_states(flux))
    yield Item("wet-dam-break", True, lambda: flux_wet_dam_break(flux))
    yield Item("positivity-one-step", positive, lambda: flux_positivity_one_step(flux))
    yield Item("positivity-near-dry", positive, lambda: flux_positivity_one_step(flux, near_dry=True))
    yield Item("positivity-dry-dam-break", positive, lambda: flux_positivity_dry_dam_break(flux))
    yield Item("positivity-vacuum", positive, lambda: flux_positivity_vacuum(flux))
    yield Item("sonic-consistency", True, lambda: flux_sonic_consistency(flux))
    yield Item("sonic-continuity", True, lambda: flux_sonic_continuity(flux))
    yield Item("sonic-dam-break", True, lambda: flux_dam_break_convergence(flux, h_r=0.1))
    yield Item("stoker-fv-loop", True, lambda: flux_dam_break_convergence(flux, h_r=1.0))
    yield Item("compiled-matches-python", True, lambda: flux_compiled_matches_python(flux))
    for scheme in REFERENCE_SCHEMES.values():
        yield Item(f"mass[flat-closed, {scheme}]", True, _bind(
            mass_conservation, registry, scene="flat-closed", scheme=scheme, flux=entry.name), engine=True)
    # The lake at rest with every well-balanced source, on the reference scheme of its
    # discretisation (named by the source alone, to keep the report narrow).
    for source in registry.entries("source"):
        if not source.properties.get("well_balanced"):
            continue
        scheme = REFERENCE_SCHEMES[source.properties["discretisation"]]
        for lake in LAKES:
            yield Item(f"lake-at-rest[{lake}, {source.name}]", True, _bind(
                lake_at_rest, registry, scene=lake, scheme=scheme, flux=entry.name, source=source.name),
                engine=True)
    # Schemes whose source is built in (no source plugin) and declared well-balanced.
    for scheme in registry.entries("scheme"):
        if "source" in scheme.properties["defaults"] or not scheme.properties.get("well_balanced"):
            continue
        for lake in LAKES:
            yield Item(f"lake-at-rest[{lake}, {scheme.name}]", True, _bind(
                lake_at_rest, registry, scene=lake, scheme=scheme.name, flux=entry.name), engine=True)
    for scheme in REFERENCE_SCHEMES.values():
        yield Item(f"stoker[dam-break, {scheme}]", True,
                   _bind(scheme_dam_break, registry, scheme=scheme, flux=entry.name), engine=True)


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


def source_battery(entry, registry) -> Iterator[Item]:
    scheme = REFERENCE_SCHEMES[entry.properties["discretisation"]]
    yield from _well_balanced_and_conservative(entry, registry, [scheme], "source")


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


# -- kernels ------------------------------------------------------------------------------------

SPHERE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}  # measure of the unit (d-1)-sphere
H = 0.7  # not 1, so that the h-scaling of W is exercised too


def kernel_w(k, r, h, d=1):
    """W(r, h) = C_d / h^d theta(|r| / h)."""
    return k.normalisation[d] / h**d * k.theta(abs(r) / h)


def kernel_dw(k, r, h):
    """W'(r) = dW/dr = C_1 / h^2 dtheta(|r| / h) sign(r), in 1D."""
    return k.normalisation[1] / h**2 * k.dtheta(abs(r) / h) * math.copysign(1.0, r)


def breakpoints(k, h):
    """Half-integer q inside the support: where the built-in piecewise profiles change form."""
    return [h * q for q in np.arange(0.5, k.support, 0.5)]


def radial_quad(f, k, h):
    """int_0^{support h} f(r) dr, split at the breakpoints so quad meets smooth pieces."""
    from scipy.integrate import quad

    value, error = quad(f, 0.0, k.support * h, points=breakpoints(k, h), limit=200,
                        epsabs=1e-13, epsrel=1e-13)
    if not error < 1e-11:
        raise CheckFailed(f"quadrature error {error:.2e} >= 1e-11: is the profile smooth between "
                          "half-integer q?")
    return value


def kernel_normalisation(k, d) -> Measure:
    """|int W dV - 1| (tol 1e-10) in dimension d."""
    total = radial_quad(lambda r: SPHERE[d] * r ** (d - 1) * kernel_w(k, r, H, d), k, H)
    return Measure(abs(total - 1.0), abs(total - 1.0) < 1e-10, "< 1e-10")


def kernel_derivative_zero_mean(k) -> Measure:
    """|int W' dr| over the line (tol 1e-10): W' is odd."""
    half = radial_quad(lambda r: kernel_dw(k, r, H), k, H)
    other = radial_quad(lambda r: kernel_dw(k, -r, H), k, H)  # the negative half-line
    return Measure(abs(half + other), abs(half + other) < 1e-10, "< 1e-10")


def kernel_derivative_integral(k) -> Measure:
    """int_0^inf W' dr = -W(0): dtheta integrates to theta (tol 1e-10 relative)."""
    half = radial_quad(lambda r: kernel_dw(k, r, H), k, H)
    w0 = kernel_w(k, 0.0, H)
    return Measure(abs(half + w0) / w0, abs(half + w0) < 1e-10 * w0, "< 1e-10 (relative to W(0))")


def kernel_first_moment(k) -> Measure:
    """int r W' dr = -1 in 1D (tol 1e-10): the SPH gradient of x is 1."""
    first_moment = 2.0 * radial_quad(lambda r: r * kernel_dw(k, r, H), k, H)  # r W'(r) is even
    return Measure(abs(first_moment + 1.0), abs(first_moment + 1.0) < 1e-10, "< 1e-10")


def kernel_derivative_vs_fd(k) -> Measure:
    """dtheta against central differences, tolerance 1e-6 relative to max|dtheta|.

    The step's O(eps^2) error is ~1e-9; points within 1e-3 of a breakpoint are skipped.
    """
    eps = 1e-5
    qs = np.linspace(0.0, k.support, 401)[1:-1]
    qs = [q for q in qs if min(abs(q - b) for b in [0.0, *breakpoints(k, 1.0), k.support]) > 1e-3]
    exact = np.array([k.dtheta(q) for q in qs])
    fd = np.array([(k.theta(q + eps) - k.theta(q - eps)) / (2 * eps) for q in qs])
    error = float(np.max(np.abs(fd - exact)) / np.max(np.abs(exact)))
    return Measure(error, error < 1e-6, "< 1e-6 (relative to max|dtheta|)")


def kernel_support(k) -> Measure:
    """theta = dtheta = 0 exactly at and beyond the declared support."""
    s = k.support
    outside = [q for q in (s, s + 1e-12, s + 0.5, 2 * s, 1e6) if k.theta(q) != 0.0 or k.dtheta(q) != 0.0]
    return Measure(f"{len(outside)} nonzero", not outside, "0 nonzero (q >= support)",
                   f"nonzero at q = {outside}" if outside else "")


def kernel_monotone(k) -> Measure:
    """theta strictly decreasing on [0, support], theta(0) > 0."""
    theta = np.array([k.theta(q) for q in np.linspace(0.0, k.support, 2001)])
    steps = np.diff(theta)
    ok = bool(np.all(steps < 0.0) and theta[0] > 0.0)
    return Measure(float(steps.max()), ok, "max step < 0, theta(0) > 0")


def kernel_compiled_matches_python(k) -> Measure:
    """theta and dtheta compiled as the engine compiles them equal the Python ones (1e-15 relative)."""
    from .engine.codegen import jit_plugin

    qs = [0.0, *np.linspace(0.0, k.support + 1.0, 997)[1:], *breakpoints(k, 1.0), k.support]
    worst = 0.0
    for f in (k.theta, k.dtheta):
        compiled = jit_plugin(f)
        py = np.array([f(float(q)) for q in qs])
        nb = np.array([compiled(float(q)) for q in qs])
        # assert_allclose(rtol=1e-15, atol=0): |nb - py| <= 1e-15 |py|, exact where py = 0.
        excess = np.abs(nb - py) - 1e-15 * np.abs(py)
        if np.any(excess > 0.0) or not np.all(np.isfinite(nb)):
            return Measure(float(np.max(np.abs(nb - py))), False, "<= 1e-15 |value|",
                           f"{f.__name__} differs at q = {qs[int(np.argmax(excess))]:g}")
        worst = max(worst, float(np.max(np.abs(nb - py) / np.maximum(np.abs(py), 1e-300))))
    return Measure(worst, True, "<= 1e-15 |value|")


def kernel_battery(entry, registry) -> Iterator[Item]:
    k = entry.obj
    for d in sorted(k.normalisation):
        yield Item(f"normalisation-{d}D", True, lambda d=d: kernel_normalisation(k, d))
    yield Item("derivative-zero-mean", True, lambda: kernel_derivative_zero_mean(k))
    yield Item("derivative-integral", True, lambda: kernel_derivative_integral(k))
    yield Item("derivative-first-moment", True, lambda: kernel_first_moment(k))
    yield Item("derivative-vs-fd", True, lambda: kernel_derivative_vs_fd(k))
    yield Item("support", True, lambda: kernel_support(k))
    yield Item("monotone", True, lambda: kernel_monotone(k))
    yield Item("compiled-matches-python", True, lambda: kernel_compiled_matches_python(k))


# -- scenes and schemes: smoke runs --------------------------------------------------------------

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


def scheme_battery(entry, registry) -> Iterator[Item]:
    for scene in ("dam-break", "lake-immersed", "flat-closed"):
        yield Item(f"smoke[{scene}]", True, _bind(smoke_run, registry, scene=scene, scheme=entry.name))


BATTERIES = {"flux": flux_battery, "kernel": kernel_battery, "average": average_battery,
             "source": source_battery, "scene": scene_battery, "scheme": scheme_battery}


# -- command line --------------------------------------------------------------------------------

def configure_parser(p) -> None:
    """The arguments of ``swebench check`` (the CLI adds --plugin itself)."""
    p.add_argument("kind", choices=KINDS, metavar="KIND", help=f"one of {', '.join(KINDS)}")
    p.add_argument("name", metavar="NAME", help="the registered name of the plugin to check")


def cmd_check(args) -> int:
    """``swebench check KIND NAME``: print the report; 0 if every declared property holds, else 1."""
    from .registry import load_registry

    registry = load_registry(plugins=args.plugin)
    try:
        registry.get(args.kind, args.name)
    except PluginError as exc:
        if registry.broken:  # the usual reason a name is missing
            broken = "; ".join(f"{name} from {origin}: {error}" for name, origin, error in registry.broken)
            raise PluginError(f"{exc} (plugins that failed to load: {broken})") from None
        raise
    report = check(registry, args.kind, args.name)
    print(report.format())
    return 0 if report.ok else 1
