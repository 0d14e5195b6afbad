"""A reference for radially symmetric flows: the 1D radial shallow-water equations solved at
high resolution (docs/numerics.md, "The radial reference").

With r the distance from the centre and u the radial velocity, a radially symmetric solution
of the 2D equations on a flat bottom satisfies

    h_t + (h u)_r = -h u / r,      (h u)_t + (h u^2 + g h^2 / 2)_r = -h u^2 / r,

or, multiplied by r, the conservation form the solver discretises,

    (r h)_t + (r h u)_r = 0,       (r h u)_t + (r (h u^2 + g h^2 / 2))_r = g h^2 / 2.

Finite volumes on n annuli of width dr over [0, R] (the cell [r_i - dr/2, r_i + dr/2] has
area r_i dr per radian): HLL fluxes (Einfeldt's wave speeds) times the face radius, MUSCL
slopes (minmod on h and h u), Heun's SSP-RK2 steps. The face at r = 0 has radius 0, so the
discrete mass sum_i h_i r_i dr changes only through the face at R, a wall: it is conserved
to round-off. The source g h_i^2 / (2 r_i) is the pressure of the face fluxes' difference
g h^2 / 2 (r_{i+1/2} - r_{i-1/2}) / (r_i dr) for a constant h, so still water stays still.

References
----------
E. F. Toro (2001). Shock-Capturing Methods for Free-Surface Shallow Flows. Wiley (the HLL
    solver; the circular dam break and the radially symmetric equations as its 1D reference).
B. Einfeldt (1988). On Godunov-type methods for gas dynamics. SIAM J. Numer. Anal. 25(2),
    294-318.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: The reference's default resolution and Courant number.
REFERENCE_CELLS = 4000
REFERENCE_CFL = 0.45


@dataclass(frozen=True)
class RadialSolution:
    """The radial solver's cell averages at time ``t``: centres ``r``, depth ``h`` and
    radial discharge ``hu`` (read-only arrays), the annuli's width ``dr`` and the steps taken."""

    r: np.ndarray
    h: np.ndarray
    hu: np.ndarray
    t: float
    dr: float
    steps: int

    def mass(self) -> float:
        """sum_i h_i r_i dr: the water per radian (2 pi times it is the volume)."""
        return float(np.sum(self.h * self.r) * self.dr)

    def at(self, radius) -> tuple[np.ndarray, np.ndarray]:
        """(h, h u) at the distances ``radius`` from the centre, linear between the cell
        centres, constant below the first and beyond the last (the state at rest there)."""
        radius = np.asarray(radius, dtype=float)
        return np.interp(radius, self.r, self.h), np.interp(radius, self.r, self.hu)


def column_averages(edges: np.ndarray, h_in: float, h_out: float, r0: float) -> np.ndarray:
    """Exact annulus averages of h = h_in for r < r0, h_out beyond: the area r dr of each
    annulus [edges[i], edges[i+1]] inside r0 weighs h_in."""
    lo, hi = edges[:-1], edges[1:]
    inner = np.clip(r0, lo, hi)
    inside = 0.5 * (inner**2 - lo**2)
    total = 0.5 * (hi**2 - lo**2)
    return (h_in * inside + h_out * (total - inside)) / total


def _minmod(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.where(a * b > 0.0, np.copysign(np.minimum(np.abs(a), np.abs(b)), a), 0.0)


#: The mirror of (h, h u) at a reflective end: h copied, h u reversed.
_MIRROR = np.array([[1.0], [-1.0]])


def _with_walls(U: np.ndarray) -> np.ndarray:
    """(h, h u) of the cells with two ghosts at each end: the axis r = 0 and the wall at R
    are both reflective."""
    return np.concatenate([_MIRROR * U[:, 1::-1], U, _MIRROR * U[:, :-3:-1]], axis=1)


def _flux(U: np.ndarray, u: np.ndarray, g: float) -> np.ndarray:
    return np.stack([U[1], U[1] * u + 0.5 * g * U[0] * U[0]])


def _hll(left: np.ndarray, right: np.ndarray, g: float) -> np.ndarray:
    """The HLL flux of (h, h u) with Einfeldt's speeds (no dry states: h > 0 here). With the
    speeds clipped to s_l <= 0 <= s_r, one formula gives the upwind flux of a supersonic face too."""
    u_l, u_r = left[1] / left[0], right[1] / right[0]
    c_l, c_r = np.sqrt(g * left[0]), np.sqrt(g * right[0])
    s_l = np.minimum(np.minimum(u_l - c_l, u_r - c_r), 0.0)
    s_r = np.maximum(np.maximum(u_l + c_l, u_r + c_r), 0.0)
    return (s_r * _flux(left, u_l, g) - s_l * _flux(right, u_r, g) + s_l * s_r * (right - left)) / (s_r - s_l)


def radial_rate(U: np.ndarray, r: np.ndarray, faces: np.ndarray, dr: float, g: float) -> np.ndarray:
    """d(h, h u)/dt of the semi-discrete scheme: MUSCL-minmod states at the faces, HLL fluxes
    times the face radius, the geometric source g h^2 / (2 r)."""
    ghosts = _with_walls(U)
    centre = ghosts[:, 1:-1]                                              # cells -1 .. n
    slope = _minmod(centre - ghosts[:, :-2], ghosts[:, 2:] - centre)
    flux = faces * _hll(centre[:, :-1] + 0.5 * slope[:, :-1], centre[:, 1:] - 0.5 * slope[:, 1:], g)  # faces 0 .. n
    rate = -(flux[:, 1:] - flux[:, :-1]) / (r * dr)
    rate[1] += 0.5 * g * U[0] * U[0] / r
    return rate


def time_step(U: np.ndarray, dr: float, g: float, cfl: float) -> float:
    return cfl * dr / float(np.max(np.abs(U[1] / U[0]) + np.sqrt(g * U[0])))


def solve_radial_dam_break(h_in: float, h_out: float, r0: float, radius: float, t: float, g: float,
                           cells: int = REFERENCE_CELLS, cfl: float = REFERENCE_CFL) -> RadialSolution:
    """The cylindrical dam break (h_in for r < r0, h_out beyond, at rest) on [0, radius] with a
    wall at ``radius``, advanced to time t (module docstring). Not cached: see
    :func:`radial_dam_break`."""
    if not (h_in > 0 and h_out > 0 and 0 < r0 < radius and t >= 0 and cells >= 4):
        raise ValueError(f"radial dam break: need h_in, h_out > 0, 0 < r0 < radius, t >= 0 and >= 4 cells; got "
                         f"h_in = {h_in}, h_out = {h_out}, r0 = {r0}, radius = {radius}, t = {t}, cells = {cells}")
    dr = radius / cells
    faces = np.arange(cells + 1) * dr
    r = 0.5 * (faces[:-1] + faces[1:])
    U = np.stack([column_averages(faces, h_in, h_out, r0), np.zeros(cells)])
    now, steps = 0.0, 0
    while now < t:
        dt = min(time_step(U, dr, g, cfl), t - now)
        first = U + dt * radial_rate(U, r, faces, dr, g)
        U = 0.5 * (U + first + dt * radial_rate(first, r, faces, dr, g))
        now = t if dt == t - now else now + dt
        steps += 1
    h, m = U[0].copy(), U[1].copy()
    for array in (r, h, m):
        array.setflags(write=False)
    return RadialSolution(r=r, h=h, hu=m, t=float(t), dr=dr, steps=steps)


@lru_cache(maxsize=8)
def radial_dam_break(h_in: float, h_out: float, r0: float, radius: float, t: float, g: float,
                     cells: int = REFERENCE_CELLS) -> RadialSolution:
    """:func:`solve_radial_dam_break`, remembered per parameters in this process: the runs of a
    convergence study (same scene, same final time) solve the reference once."""
    return solve_radial_dam_break(float(h_in), float(h_out), float(r0), float(radius), float(t), float(g), cells)

