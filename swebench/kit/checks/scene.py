"""The battery of scenes: the exact solution against the scene's own data, and a short run
with each reference scheme.

What a scene's exact solution means depends on its ``steady`` flag:

- ``steady = False``: ``exact(x, t)`` is the solution from the initial state, so at t = 0 it
  is the initial state (``exact-matches-initial``).
- ``steady = True``: ``exact(x, t)`` is the steady state the flow tends to, whatever the
  initial state (the Goutal-Maurel bumps start from a lake at rest). It is independent of t
  and a steady solution: q constant, Bernoulli's head E = q^2 / (2 h^2) + g (h + Z) constant
  where wet, and Rankine-Hugoniot (q^2 / h + g h^2 / 2 continuous, no energy gained in the
  flow direction) across a jump (``steady-residual``).

Both satisfy the boundary data (``boundary-data``): inflow discharge, outflow depth where
the outflow is subcritical, no discharge through a wall, equal values on periodic sides.
Depths are compared relative to the largest depth h_s, discharges relative to h_s sqrt(g h_s)
and heads relative to g h_s.

2D scenes: the exact solution is checked on a grid of cell centres (finite, and the initial
state at t = 0 for unsteady scenes); the steady-state and boundary-data checks are the 1D
ones on lines of the box (rows y = const with q = hu, their ends the left and right edges;
columns x = const with q = hv, their ends the bottom and top edges). These lines make up the
2D steady state of a flow along one axis (or at rest), so a steady 2D scene whose exact
solution has both discharge components skips the steady check with that reason (no
built-in scene does). The
smoke runs are those of the reference schemes that run in the scene's dimension, on 2D
scenes at n = 100 (the particle scheme's ghost layer, one support radius deep, must be
shallower than the 1 m Goutal-Maurel channel: 4 rows of particles).
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from swebench.core.geometry import point_label
from swebench.core.scene import cell_grid
from swebench.kit.checks.report import (REFERENCE_SCHEMES, CheckSkipped, Item, Measure, _at_most)
from swebench.kit.checks.runs import _bind, smoke_run

#: Cell centres of an even number of cells: never the domain's middle or other round points,
#: where a scene's discontinuities usually sit (and where exact(x, 0) may pick either side).
POINTS = 1000
#: Relative tolerance of the exact solution against the scene's data (exact solutions come
#: from root-finders converged to ~1e-14; observed residuals of the built-ins <= 1e-13).
EXACT_TOL = 1e-10


def exact_solution_finite(scene) -> Measure:
    """The exact solution at t_end is finite with h >= 0 on 200 points (in 2D: on the cell
    centres of 200 cells along the longest side)."""
    coords = _points(scene, 200)
    h, *q = _values(scene.exact, *coords, scene.t_end)
    ok = bool(np.all(np.isfinite(h)) and all(np.all(np.isfinite(v)) for v in q) and np.all(h >= 0.0))
    return Measure(float(np.min(h)) if np.all(np.isfinite(h)) else math.nan, ok, "finite, min h >= 0")


def _values(func, *args):
    """(h, q) of a vectorised scene function ((h, hu, hv) in 2D), as float arrays the shape
    of the first coordinate array; the trailing argument is the time, if any."""
    return tuple(np.asarray(v, dtype=float) * np.ones_like(args[0]) for v in func(*args))


def _centres(scene, n=POINTS):
    a, b = scene.domain
    return a + (np.arange(n) + 0.5) * (b - a) / n


#: Cells along the longest side of a 2D scene where its exact solution is checked.
POINTS_2D = 100


def _points(scene, n=POINTS) -> tuple[np.ndarray, ...]:
    """The coordinate arrays of n cell centres (1D) or of the cells of a run with
    min(n, POINTS_2D) cells along the longest side (2D)."""
    if scene.dimension == 1:
        return (_centres(scene, n),)
    _, _, centres = cell_grid(scene.domain, min(n, POINTS_2D))
    return tuple(c.ravel() for c in np.meshgrid(*centres, indexing="ij"))


#: Lines of a 2D scene the 1D checks run on, per axis (cell centres of this many cells).
LINES = 5


class _Line:
    """A 2D scene along the line y = ``at`` (axis 0: x runs, q = hu) or x = ``at`` (axis 1:
    y runs, q = hv), read by the 1D checks as a 1D scene: domain, exact(s, t) -> (h, q),
    topography(s), g, t_end and the boundaries at the line's two ends."""

    def __init__(self, scene, axis: int, at: float):
        self.scene, self.axis, self.at = scene, axis, at
        self.domain = (scene.domain.lower[axis], scene.domain.upper[axis])
        self.g, self.t_end = scene.g, scene.t_end
        self.left, self.right = (scene.left, scene.right) if axis == 0 else (scene.bottom, scene.top)
        self.label = f"on y = {at:.6g}" if axis == 0 else f"on x = {at:.6g}"

    def _coords(self, s):
        s = np.asarray(s, dtype=float)
        return (s, np.full_like(s, self.at)) if self.axis == 0 else (np.full_like(s, self.at), s)

    def exact(self, s, t):
        h, hu, hv = _values(self.scene.exact, *self._coords(s), t)
        return (h, hu) if self.axis == 0 else (h, hv)

    def topography(self, s):
        return self.scene.topography(*self._coords(s))


def _lines(scene) -> list[_Line]:
    _, _, centres = cell_grid(scene.domain, LINES)
    return [_Line(scene, axis, float(at)) for axis in (0, 1) for at in centres[1 - axis]]


def _on_lines(check, skip_two_way=False):
    """``check`` of a 1D scene; on a 2D one, the worst of ``check`` on its lines. With
    ``skip_two_way`` (the steady check) it is skipped unless one discharge component of the
    exact solution vanishes everywhere: then the 1D steady check on the rows and the columns
    is the 2D steady state (with hv = 0, a row's q = hu and Bernoulli's head are the x
    equations, and a column's q = 0 and constant h + Z the y momentum equation)."""
    def on_scene(scene):
        if scene.dimension == 1:
            return check(scene)
        if skip_two_way:
            _, hu, hv = _values(scene.exact, *_points(scene), 0.0)
            if np.any(hu != 0.0) and np.any(hv != 0.0):
                raise CheckSkipped("the exact solution has both discharge components: the steady state of a "
                                   "flow along one axis (or at rest) is checked on lines, a 2D flow is not")
        measures = []
        for line in _lines(scene):
            m = check(line)
            measures.append(Measure(m.value, m.ok, m.tolerance, f"{line.label}: {m.detail}"))
        failing = [m for m in measures if not m.ok]
        return max(failing or measures, key=lambda m: m.value)
    return on_scene


def _scales(scene, h):
    """(h_s, q_s): the largest depth and the discharge h_s sqrt(g h_s) of a critical flow at it."""
    h_s = float(np.max(h)) if np.max(h) > 0.0 else 1.0  # all dry: nothing sets a scale
    return h_s, h_s * math.sqrt(scene.g * h_s)


class _Residuals:
    """The largest relative residual, and what and where the ones above tolerance were."""

    def __init__(self):
        self.value, self.where, self.violations = 0.0, "", []

    def see(self, value, where):
        value = math.inf if math.isnan(value) else float(value)
        if value > EXACT_TOL:
            self.violations.append((value, where))
        if value > self.value:
            self.value, self.where = value, where

    def measure(self) -> Measure:
        worst_first = [where for _, where in sorted(self.violations, key=lambda v: -v[0])]
        return _at_most(self.value, EXACT_TOL, "; ".join(worst_first[:3]) or self.where)


def exact_matches_initial(scene) -> Measure:
    """An unsteady scene's exact solution at t = 0 is its initial state (relative 1e-10)."""
    coords = _points(scene)
    h0, *q0, _ = scene.initial_state(*coords)
    h, *q = _values(scene.exact, *coords, 0.0)
    h_s, q_s = _scales(scene, h0)
    residuals = _Residuals()
    labels = ("q",) if scene.dimension == 1 else ("hu", "hv")
    for label, exact, initial, scale in (("h", h, h0, h_s), *zip(labels, q, q0, (q_s,) * len(q))):
        error = np.abs(exact - initial) / scale
        i = int(np.argmax(np.where(np.isnan(error), np.inf, error)))
        residuals.see(error[i], f"{label} = {exact[i]:.6g} at t = 0, initial {label} = {initial[i]:.6g} at "
                                f"{point_label(coords, i)}")
    return residuals.measure()


def _head(scene, x, h, q):
    """Bernoulli's head E = q^2 / (2 h^2) + g (h + Z) (wet points only)."""
    z = np.asarray(scene.topography(x), dtype=float) * np.ones_like(x)
    return q * q / (2.0 * h * h) + scene.g * (h + z)


def _momentum_flux(scene, h, q):
    return q * q / h + 0.5 * scene.g * h * h


def _jump_sides(scene, left: float, right: float, rounds=12):
    """Zoom into [left, right] down to the discontinuity of the head: each round splits the
    interval in 64 and keeps the step where E changes most. Returns the two sides as
    (x, h, q, E); where E changes smoothly, their heads end up equal."""
    for _ in range(rounds):
        x = np.linspace(left, right, 65)
        h, q = _values(scene.exact, x, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            head = np.where(h > 0.0, _head(scene, x, h, q), np.nan)
        k = int(np.nanargmax(np.abs(np.diff(head))))
        if not (x[k] > left or x[k + 1] < right):  # at the resolution of floating point
            break
        left, right = x[k], x[k + 1]
    return (left, h[k], q[k], head[k]), (right, h[k + 1], q[k + 1], head[k + 1])


def _wet_runs(wet):
    """(start, stop) index ranges of the consecutive wet points."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], wet.astype(int), [0]])))
    return list(zip(edges[::2], edges[1::2]))


def _jump_candidates(head_steps, head_tol):
    """Steps of E much larger than their neighbours' (a smooth change of E is not a jump)."""
    padded = np.concatenate([[0.0], head_steps, [0.0]])
    neighbours = np.maximum(padded[:-2], padded[2:])
    return np.flatnonzero((head_steps > head_tol) & (head_steps > 4.0 * neighbours))[:10]


def steady_residual(scene) -> Measure:
    """A steady scene's exact solution is steady: independent of t, q constant (and 0 where
    dry), E constant on each wet stretch between jumps, Rankine-Hugoniot across each jump
    with no energy gained in the flow direction (all relative, tol 1e-10)."""
    x = _centres(scene)
    h, q = _values(scene.exact, x, 0.0)
    h_s, q_s = _scales(scene, h)
    head_s = scene.g * h_s
    residuals = _Residuals()
    h_end, q_end = _values(scene.exact, x, scene.t_end)
    residuals.see(max(np.max(np.abs(h_end - h)) / h_s, np.max(np.abs(q_end - q)) / q_s),
              f"the exact solution changes between t = 0 and t_end = {scene.t_end:g}")
    residuals.see(np.ptp(q) / q_s, f"q is not constant: from {np.min(q):.6g} to {np.max(q):.6g}")
    wet = h > 0.0
    if not wet.all():
        residuals.see(np.max(np.abs(q[~wet])) / q_s, "discharge through a dry point")
    for start, stop in _wet_runs(wet):
        xs, head = x[start:stop], _head(scene, x[start:stop], h[start:stop], q[start:stop])
        steps = np.abs(np.diff(head))
        cuts = [0]
        for k in _jump_candidates(steps, EXACT_TOL * head_s):
            (x_l, h_l, q_l, e_l), (x_r, h_r, q_r, e_r) = _jump_sides(scene, xs[k], xs[k + 1])
            if not abs(e_r - e_l) > EXACT_TOL * head_s:
                continue  # no discontinuity: the change of E is smooth, Bernoulli's residual
            cuts.append(k + 1)
            m_l, m_r = _momentum_flux(scene, h_l, q_l), _momentum_flux(scene, h_r, q_r)
            residuals.see(abs(m_r - m_l) / (scene.g * h_s * h_s),
                      f"Rankine-Hugoniot: q^2/h + g h^2/2 = {m_l:.6g} | {m_r:.6g} across the jump at x = {x_l:.6g}")
            gain = (e_r - e_l) if q_l > 0.0 else (e_l - e_r)
            residuals.see(gain / head_s if q_l != 0.0 else 0.0,
                      f"the jump at x = {x_l:.6g} gains energy in the flow direction (E = {e_l:.6g} | {e_r:.6g})")
        cuts.append(len(head))
        for i, j in zip(cuts[:-1], cuts[1:]):
            piece = head[i:j]
            residuals.see(np.ptp(piece) / head_s, f"Bernoulli: E = q^2/(2h^2) + g(h + Z) varies from "
                      f"{np.min(piece):.6g} to {np.max(piece):.6g} on [{xs[i]:.6g}, {xs[j - 1]:.6g}]")
    return residuals.measure()


def _has_boundary_data(scene) -> bool:
    return any(side.kind in ("inflow", "outflow", "wall", "periodic") for side in scene.boundaries)


def boundary_data(scene) -> Measure:
    """The exact solution at t = 0 and t_end satisfies the boundary data (relative 1e-10):
    inflow discharge, outflow depth where subcritical (Fr < 1), q = 0 at a wall, periodic."""
    a, b = scene.domain
    residuals = _Residuals()
    for t in (0.0, scene.t_end):
        h, q = _values(scene.exact, np.array([a, b]), t)
        h_s, q_s = _scales(scene, _values(scene.exact, _centres(scene), t)[0])
        for i, side, where in ((0, scene.left, f"left (x = {a:g})"), (1, scene.right, f"right (x = {b:g})")):
            at = f"{where}, t = {t:g}"
            if side.kind == "inflow":
                residuals.see(abs(q[i] - side.discharge) / q_s,
                          f"inflow {at}: q = {q[i]:.6g}, the boundary's discharge is {side.discharge:g}")
            elif side.kind == "outflow" and h[i] > 0.0 and abs(q[i]) < h[i] * math.sqrt(scene.g * h[i]):
                residuals.see(abs(h[i] - side.depth) / h_s,
                          f"subcritical outflow {at}: h = {h[i]:.6g}, the boundary's depth is {side.depth:g}")
            elif side.kind == "wall":
                residuals.see(abs(q[i]) / q_s, f"wall {at}: q = {q[i]:.6g}, not 0")
        if scene.left.kind == "periodic":
            residuals.see(max(abs(h[1] - h[0]) / h_s, abs(q[1] - q[0]) / q_s),
                      f"periodic at t = {t:g}: (h, q) = ({h[0]:.6g}, {q[0]:.6g}) | ({h[1]:.6g}, {q[1]:.6g})")
    return residuals.measure()


#: The smoke runs' resolution per dimension.
SMOKE_N = {1: 50, 2: 100}


def scene_battery(entry, registry) -> Iterator[Item]:
    scene = entry.obj
    if scene.exact is not None:
        yield Item("exact-solution", True, lambda: exact_solution_finite(scene))
        if scene.steady:
            yield Item("steady-residual", True, lambda: _on_lines(steady_residual, skip_two_way=True)(scene))
        else:
            yield Item("exact-matches-initial", True, lambda: exact_matches_initial(scene))
        if _has_boundary_data(scene):
            yield Item("boundary-data", True, lambda: _on_lines(boundary_data)(scene))
    for scheme in REFERENCE_SCHEMES.values():
        if scene.dimension in registry.get("scheme", scheme).properties.get("dimensions", (1,)):
            yield Item(f"smoke[{scheme}]", True, _bind(smoke_run, registry, scene=entry.name, scheme=scheme,
                                                       n=SMOKE_N[scene.dimension]))
