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
E. F. Toro (2001). Shock-Capturing Methods for Free-Surface Shallow Flows. Wiley, sections
    10.2 (HLL) and 12.4 (the cylindrical dam break and its radial equations).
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
    return np.where(a * b > 0.0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def _with_walls(values: np.ndarray, sign: float) -> np.ndarray:
    """The cells with two ghosts at each end, mirrored (the axis r = 0 and the wall at R are
    both reflective: h copied, h u reversed when ``sign`` is -1)."""
    return np.concatenate([sign * values[1::-1], values, sign * values[:-3:-1]])


def _hll(h_l, m_l, h_r, m_r, g):
    """The HLL flux of (h, h u) with Einfeldt's speeds (no dry states: h >= h_min > 0 here)."""
    u_l, u_r = m_l / h_l, m_r / h_r
    c_l, c_r = np.sqrt(g * h_l), np.sqrt(g * h_r)
    s_l = np.minimum(u_l - c_l, u_r - c_r)
    s_r = np.maximum(u_l + c_l, u_r + c_r)
    f_l = (m_l, m_l * u_l + 0.5 * g * h_l * h_l)
    f_r = (m_r, m_r * u_r + 0.5 * g * h_r * h_r)
    out = []
    for fl, fr, ul, ur in zip(f_l, f_r, (h_l, m_l), (h_r, m_r)):
        middle = (s_r * fl - s_l * fr + s_l * s_r * (ur - ul)) / (s_r - s_l)
        out.append(np.where(s_l >= 0.0, fl, np.where(s_r <= 0.0, fr, middle)))
    return out


def radial_rate(h: np.ndarray, m: np.ndarray, r: np.ndarray, faces: np.ndarray, dr: float, g: float):
    """d(h, h u)/dt of the semi-discrete scheme: MUSCL-minmod states at the faces, HLL fluxes
    times the face radius, the geometric source g h^2 / (2 r)."""
    rates = []
    hg, mg = _with_walls(h, 1.0), _with_walls(m, -1.0)
    states = []
    for values in (hg, mg):
        slope = _minmod(values[1:-1] - values[:-2], values[2:] - values[1:-1])  # cells -1 .. n
        centre = values[1:-1]
        states.append((centre[:-1] + 0.5 * slope[:-1], centre[1:] - 0.5 * slope[1:]))  # faces 0 .. n
    (h_l, h_r), (m_l, m_r) = states
    f_h, f_m = _hll(h_l, m_l, h_r, m_r, g)
    for flux, source in ((f_h, 0.0), (f_m, 0.5 * g * h * h / r)):
        radial = faces * flux
        rates.append(-(radial[1:] - radial[:-1]) / (r * dr) + source)
    return rates


def time_step(h: np.ndarray, m: np.ndarray, dr: float, g: float, cfl: float) -> float:
    return cfl * dr / float(np.max(np.abs(m / h) + np.sqrt(g * h)))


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
    h = column_averages(faces, h_in, h_out, r0)
    m = np.zeros(cells)
    now, steps = 0.0, 0
    while now < t:
        dt = min(time_step(h, m, dr, g, cfl), t - now)
        k1 = radial_rate(h, m, r, faces, dr, g)
        h1, m1 = h + dt * k1[0], m + dt * k1[1]
        k2 = radial_rate(h1, m1, r, faces, dr, g)
        h, m = 0.5 * (h + h1 + dt * k2[0]), 0.5 * (m + m1 + dt * k2[1])
        now = t if dt == t - now else now + dt
        steps += 1
    for array in (r, h, m):
        array.setflags(write=False)
    return RadialSolution(r=r, h=h, hu=m, t=float(t), dr=dr, steps=steps)


@lru_cache(maxsize=8)
def radial_dam_break(h_in: float, h_out: float, r0: float, radius: float, t: float, g: float,
                     cells: int = REFERENCE_CELLS) -> RadialSolution:
    """:func:`solve_radial_dam_break`, remembered per parameters in this process: the runs of a
    convergence study (same scene, same final time) solve the reference once."""
    return solve_radial_dam_break(float(h_in), float(h_out), float(r0), float(radius), float(t), float(g), cells)

