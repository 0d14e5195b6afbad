"""Hard scenes (issue 3): dry beds, wetting and drying, strong depth ratios, small perturbations.

- ``ritter``: dam break onto a dry bed (Ritter 1892), exact solution.
- ``dam-break-strong``: wet-bed dam break with depth ratio 10^3 (Stoker 1957), exact solution.
- ``thacker``: Thacker's (1981) planar surface oscillating in a parabolic bowl, periodic exact
  solution with a moving shoreline (wetting on one side, drying on the other).
- ``leveque-small`` and ``leveque-large``: LeVeque's (1998) perturbation (eps = 1e-3 and
  0.2) of a lake at rest over a smooth bump; no exact solution (compare with a fine run).

The emerged lake at rest ("lake-emerged", a dry crest) is in :mod:`swebench.plugins.scenes`;
jittered particles and high CFL numbers are run options (``layout = "jittered"``,
``jitter``; ``cfl``), not scenes.

**Topography shift.** The (H, X) schemes need Z > 0 wherever h can vanish (spec section 1):
X = h / (h + Z) is undefined where h = Z = 0. The scenes with dry areas therefore carry the
shifted topography Z <- Z - min Z + delta and record the added constant in
``Scene.z_shift``. The exact depth and discharge do not depend on the shift; the schemes do
(their wave speeds are sqrt(g H) with H = h + Z). delta is 1 % of the scene's depth scale,
the value the spec suggests. Measured with both schemes (HLL, N = 100 ... 800): the L1 depth
error of the Ritter run is within 0.7 % of its delta -> 0 limit (delta = 10^-4: 9.71E-3 at
N = 100, 2.449E-3 at N = 800; delta = 10^-2: 9.78E-3, 2.466E-3), and grows with larger
shifts (+2-4 % at delta = 0.05, +8-9 % at 0.2: the dry bed's wave speed sqrt(g delta) adds
numerical diffusion at the front); smaller values bring H = h + Z on the dry bed towards
round-off for no measurable gain. On Thacker's bowl the shift is dominated by h0 (min Z =
-h0); delta between 10^-4 and 0.05 changes the errors by less than 3 %, with no trend.

Every callable is a module-level function or a ``functools.partial`` of one, so the scenes
pickle (they are sent to worker processes).
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

import swebench
from swebench.core import exact
from swebench.plugins.scenes import dam_break_initial, flat_bottom
from swebench.core.scene import Boundary, Scene

G = 9.81

# Relative shift of the topography where h can vanish: Z <- Z - min Z + DELTA * depth scale.
DELTA = 0.01

# Ritter: h = 1 on [0, 0.5), dry on (0.5, 1]. The front moves at 2 sqrt(g) = 6.26 and leaves
# [0, 1] at t = 0.0798; the rarefaction's head reaches x = 0.343 at t = 0.05.
RITTER = dict(h_l=1.0, x0=0.5)
RITTER_T_END = 0.05
# Strong dam break: h = 1 | 1e-3. Middle state h_m = 0.0668, u_m = 4.645, shock speed 4.715,
# rarefaction head -3.13: at t = 0.08 the waves span [0.249, 0.877]; the shock leaves [0, 1]
# at t = 0.106.
STRONG = dict(h_l=1.0, h_r=1e-3, x0=0.5)
STRONG_T_END = 0.08
# Thacker (SWASHES 4.2.1): bowl of half-width a = 1 and depth h0 = 0.5 centred in [0, 4]; the
# water body (half-width a) starts displaced by 0.5 to the left and oscillates with period
# 2 pi a / sqrt(2 g h0) = 2.00606 s; it wets [0.5, 3.5] at most, far from the walls.
THACKER = dict(a=1.0, h0=0.5, amplitude=0.5, x_c=2.0)
# LeVeque (1998): [0, 2], bump of height 0.5 on 1.4 < x < 1.6, still water h + Z = 1, raised
# by eps on 1.1 < x < 1.2; run to t = 0.2 (the right-going part of the pulse has crossed the
# bump, the left-going one has not yet left).
LEVEQUE_EPS = {"leveque-small": 1e-3, "leveque-large": 0.2}
LEVEQUE_T_END = 0.2

REF_RITTER = ("A. Ritter (1892), Die Fortpflanzung der Wasserwellen, Z. Vereines Deutscher Ingenieure 36, "
              "947-954; O. Delestre et al. (2013), SWASHES, Int. J. Numer. Meth. Fluids 72, 269-300, "
              "section 4.1.2")
REF_STOKER = ("J. J. Stoker (1957), Water Waves, Interscience; O. Delestre et al. (2013), SWASHES, "
              "Int. J. Numer. Meth. Fluids 72, 269-300, section 4.1.1")
REF_THACKER = ("W. C. Thacker (1981), Some exact solutions to the nonlinear shallow-water wave equations, "
               "J. Fluid Mech. 107, 499-508; O. Delestre et al. (2013), SWASHES, Int. J. Numer. Meth. "
               "Fluids 72, 269-300, section 4.2.1")
REF_LEVEQUE = ("R. J. LeVeque (1998), Balancing source terms and flux gradients in high-resolution Godunov "
               "methods: the quasi-steady wave-propagation algorithm, J. Comput. Phys. 146, 346-365; "
               "Y. Xing, C.-W. Shu (2005), J. Comput. Phys. 208, 206-227 (the 1D form used here)")


# -- building blocks (module level so that scenes pickle) ---------------------------------

def raised_flat(x, level):
    """Z = level: a flat bottom raised above 0, so that X = h / (h + Z) is defined where h = 0."""
    return np.full_like(np.asarray(x, dtype=float), level)


def leveque_bump(x):
    """LeVeque's bump Z = 0.25 (cos(10 pi (x - 1.5)) + 1) on 1.4 < x < 1.6, else 0 (smooth, C^1)."""
    x = np.asarray(x, dtype=float)
    return np.where(np.abs(x - 1.5) < 0.1, 0.25 * (np.cos(np.pi * (x - 1.5) / 0.1) + 1.0), 0.0)


def leveque_initial(x, eps):
    """Still water h + Z = 1, raised to 1 + eps on 1.1 < x < 1.2; q = 0."""
    x = np.asarray(x, dtype=float)
    level = np.where((x > 1.1) & (x < 1.2), 1.0 + eps, 1.0)
    return level - leveque_bump(x), np.zeros_like(x)


# -- the scenes ------------------------------------------------------------------------------

def ritter_scene(delta: float = DELTA, name: str = "ritter") -> Scene:
    """Dry-bed dam break on a flat bottom raised to Z = delta * h_l (the recorded shift)."""
    shift = delta * RITTER["h_l"]
    return Scene(
        name=name,
        description=(f"Dam break onto a dry bed (h = 1 | 0, Ritter), flat bottom raised to Z = {shift:g} "
                     "(z_shift), transmissive, exact solution"),
        domain=(0.0, 1.0), topography=partial(raised_flat, level=shift),
        initial=partial(dam_break_initial, h_r=0.0, **RITTER),
        left=Boundary("transmissive"), right=Boundary("transmissive"), t_end=RITTER_T_END, g=G,
        exact=partial(exact.ritter_dam_break, g=G, **RITTER), dry=True, z_shift=shift,
        tags=("hard", "dam-break", "dry"),
    )


def strong_dam_break_scene() -> Scene:
    """Wet-bed dam break with depth ratio 10^3 on a flat bottom (nothing dry: no shift)."""
    return Scene(
        name="dam-break-strong",
        description="Strong wet-bed dam break (h = 1 | 1e-3, ratio 10^3) on a flat bottom, exact Stoker solution",
        domain=(0.0, 1.0), topography=flat_bottom, initial=partial(dam_break_initial, **STRONG),
        left=Boundary("transmissive"), right=Boundary("transmissive"), t_end=STRONG_T_END, g=G,
        exact=partial(exact.stoker_dam_break, g=G, **STRONG), flat=True, tags=("hard", "dam-break"),
    )


def thacker_scene(delta: float = DELTA, name: str = "thacker") -> Scene:
    """Thacker's oscillating lake with the bowl shifted by h0 + delta * h0 (so min Z = delta * h0)."""
    shift = THACKER["h0"] * (1.0 + delta)   # - min Z + delta * depth scale, min Z = -h0
    period = 2.0 * math.pi / exact.thacker_frequency(THACKER["a"], THACKER["h0"], G)
    solution = partial(exact.thacker_planar, g=G, **THACKER)
    return Scene(
        name=name,
        description=(f"Thacker's planar surface oscillating in a parabolic bowl (wetting and drying), one "
                     f"period T = {period:.5f} s, bowl shifted by {shift:g} (z_shift), exact solution"),
        domain=(0.0, 4.0),
        topography=partial(exact.thacker_topography, a=THACKER["a"], h0=THACKER["h0"], x_c=THACKER["x_c"],
                           shift=shift),
        initial=partial(solution, t=0.0),
        left=Boundary("wall"), right=Boundary("wall"), t_end=period, g=G,
        exact=solution, dry=True, z_shift=shift, tags=("hard", "wet-dry", "unsteady"),
    )


def leveque_scene(name: str) -> Scene:
    """LeVeque's small (eps = 1e-3) or large (eps = 0.2) perturbation of a lake at rest."""
    eps = LEVEQUE_EPS[name]
    return Scene(
        name=name,
        description=(f"LeVeque's perturbation (eps = {eps:g}) of a lake at rest h + Z = 1 over a smooth bump, "
                     "transmissive, no exact solution (compare with a fine run)"),
        domain=(0.0, 2.0), topography=leveque_bump, initial=partial(leveque_initial, eps=eps),
        left=Boundary("transmissive"), right=Boundary("transmissive"), t_end=LEVEQUE_T_END, g=G,
        tags=("hard", "perturbation"),
    )


def build_scenes() -> list[Scene]:
    """The hard scenes of this module."""
    return [ritter_scene(), strong_dam_break_scene(), thacker_scene(),
            leveque_scene("leveque-small"), leveque_scene("leveque-large")]


REFERENCES = {"ritter": REF_RITTER, "dam-break-strong": REF_STOKER, "thacker": REF_THACKER,
              "leveque-small": REF_LEVEQUE, "leveque-large": REF_LEVEQUE}
HARD_SCENES = ("ritter", "dam-break-strong", "thacker", "leveque-small", "leveque-large", "lake-emerged")


@swebench.hookimpl
def swebench_register(registry):
    for scene in build_scenes():
        registry.add_scene(scene, reference=REFERENCES[scene.name], hard=True, z_shift=scene.z_shift)
