"""Built-in 2D scenes on boxes (docs/numerics.md, "Two dimensions on cells"): lakes at rest
over an immersed bump and around an island, LeVeque's small pulse over a hump, the
Goutal-Maurel bumps extruded across a walled channel, and an oblique dam break.

Names end in ``-2d``. Functions take one coordinate array per axis, ``topography(x, y)``,
``initial(x, y) -> (h, hu, hv)``, ``exact(x, y, t) -> (h, hu, hv)``, and are module-level
functions or ``functools.partial`` of them, so that scenes pickle.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

import swebench
from swebench.core import exact
from swebench.core.geometry import Domain
from swebench.core.scene import Boundary, Scene

G = 9.81

REF_LAKE = ("E. Audusse, F. Bouchut, M.-O. Bristeau, R. Klein, B. Perthame (2004), SIAM J. Sci. Comput. "
            "25, 2050-2065 (the lake at rest, with dry areas); O. Delestre et al. (2013), SWASHES, Int. J. "
            "Numer. Meth. Fluids 72, 269-300")
REF_LEVEQUE = ("R. J. LeVeque (1998), Balancing source terms and flux gradients in high-resolution Godunov "
               "methods: the quasi-steady wave-propagation algorithm, J. Comput. Phys. 146, 346-365, section 7")
REF_GOUTAL = ("N. Goutal, F. Maurel (1997), Proceedings of the 2nd Workshop on Dam-Break Wave Simulation, "
              "EDF-DER report HE-43/97/016/B, extruded across a channel with walls; O. Delestre et al. (2013), "
              "SWASHES, section 3.1")
REF_OBLIQUE = ("J. J. Stoker (1957), Water Waves, Interscience, along the normal of the dam (rotational "
               "invariance of the shallow-water equations); O. Delestre et al. (2013), SWASHES, section 4.1.1")

#: The width of the Goutal-Maurel channel: 4 cells at n = 100 (dx = 0.25), square cells for n
#: a multiple of 25.
CHANNEL_WIDTH = 1.0
WALL = Boundary("wall")


# -- building blocks -----------------------------------------------------------------------

def immersed_bump(x, y):
    """Z = 0.3 exp(-30 ((x - 0.45)^2 + (y - 0.55)^2)): a bump off the centre, under h + Z = 0.5."""
    return 0.3 * np.exp(-30.0 * ((x - 0.45) ** 2 + (y - 0.55) ** 2))


def island(x, y):
    """Z = 0.1 + 0.8 exp(-20 ((x - 0.5)^2 + (y - 0.45)^2)): above h + Z = 0.5 for r < 0.186,
    and Z >= 0.1 everywhere (the (H, X) schemes need Z > 0 where dry)."""
    return 0.1 + 0.8 * np.exp(-20.0 * ((x - 0.5) ** 2 + (y - 0.45) ** 2))


def still_water(x, y, level, topography):
    """h = max(level - Z, 0), hu = hv = 0."""
    h = np.maximum(level - topography(x, y), 0.0)
    return h, np.zeros_like(h), np.zeros_like(h)


def still_water_exact(x, y, t, level, topography):
    """The lake at rest is its own exact solution at every time."""
    return still_water(x, y, level, topography)


def leveque_hump(x, y):
    """Z = 0.8 exp(-5 (x - 0.9)^2 - 50 (y - 0.5)^2) (LeVeque 1998, section 7)."""
    return 0.8 * np.exp(-5.0 * (x - 0.9) ** 2 - 50.0 * (y - 0.5) ** 2)


def leveque_pulse(x, y, pulse=0.01):
    """h + Z = 1, raised by ``pulse`` for 0.05 < x < 0.15; still water."""
    level = np.where((x > 0.05) & (x < 0.15), 1.0 + pulse, 1.0)
    h = level - leveque_hump(x, y)
    return h, np.zeros_like(h), np.zeros_like(h)


def extruded_topography(x, y):
    """The Goutal-Maurel bump Z(x), the same across the channel."""
    return exact.bump_topography(x) * np.ones_like(y)


def extruded_still_water(x, y, level):
    h = np.maximum(level - extruded_topography(x, y), 0.0)
    return h, np.zeros_like(h), np.zeros_like(h)


def extruded_exact(x, y, t, solution, **data):
    """The 1D steady solution (h, q)(x) across the channel: (h, q, 0)."""
    h, q = solution(x, **data)
    ones = np.ones_like(np.asarray(y, dtype=float))
    return np.asarray(h) * ones, np.asarray(q) * ones, np.zeros_like(ones)


def oblique_dam_break(x, y, t, h_deep, h_shallow, g):
    """Two dam breaks along n = (1, 1)/sqrt(2) on the periodic unit square: deep water where
    0.25 < (x + y) mod 1 < 0.75, shallow elsewhere. With s = (x + y) mod 1 - 1/2 the distance
    from the deep strip's centre line is rho = |s|/sqrt(2), the dams stand at rho_0 =
    0.25/sqrt(2), and Stoker's solution in rho gives h and the discharge along sign(s) n.
    Exact until a wave meets its mirror image across a centre line (rarefaction head at
    rho = 0 after rho_0/sqrt(g h_deep) = 0.040 s, the shock at the shallow strip's centre
    after 0.042 s for 2 | 1)."""
    s = np.mod(np.asarray(x, dtype=float) + y, 1.0) - 0.5
    rho = np.abs(s) / math.sqrt(2.0)
    h, q = exact.stoker_dam_break(rho, t, h_deep, h_shallow, 0.25 / math.sqrt(2.0), g)
    q_along = np.sign(s) * q / math.sqrt(2.0)
    return h, q_along, q_along.copy()


def oblique_initial(x, y, h_deep, h_shallow, g):
    return oblique_dam_break(x, y, 0.0, h_deep, h_shallow, g)


# -- the scenes ------------------------------------------------------------------------------

def _lake(name, description, topography, dry):
    level = 0.5
    return Scene(name=name, description=description, domain=Domain((0.0, 0.0), (1.0, 1.0)),
                 topography=topography, initial=partial(still_water, level=level, topography=topography),
                 left=WALL, right=WALL, bottom=WALL, top=WALL, t_end=1.0, g=G,
                 exact=partial(still_water_exact, level=level, topography=topography), steady=True, dry=dry,
                 tags=("lake", "2d"))


def _goutal(name, description, discharge, depth, solution, **data):
    return Scene(name=name, description=description,
                 domain=Domain((0.0, 0.0), (25.0, CHANNEL_WIDTH)),
                 topography=extruded_topography, initial=partial(extruded_still_water, level=depth),
                 left=Boundary("inflow", discharge=discharge), right=Boundary("outflow", depth=depth), bottom=WALL, top=WALL,
                 t_end=600.0, g=G, exact=partial(extruded_exact, solution=solution, g=G, **data), steady=True,
                 tags=("bump", "2d"))


def build_scenes() -> list[Scene]:
    """All built-in 2D scenes."""
    oblique = dict(h_deep=2.0, h_shallow=1.0, g=G)
    return [
        _lake("lake-immersed-2d", "Lake at rest (h + Z = 0.5) over an immersed Gaussian bump in a closed box",
              immersed_bump, dry=False),
        _lake("lake-island-2d", "Lake at rest (h + Z = 0.5) around an emerged island (dry cells) in a closed box",
              island, dry=True),
        Scene(name="leveque-hump-2d",
              description="LeVeque's 0.01 pulse (0.05 < x < 0.15) over an elliptic hump in a lake at rest",
              domain=Domain((0.0, 0.0), (2.0, 1.0)), topography=leveque_hump,
              initial=leveque_pulse, left=Boundary("transmissive"), right=Boundary("transmissive"),
              bottom=WALL, top=WALL, t_end=0.48, g=G, tags=("leveque", "2d")),
        _goutal("goutal-tf-2d", "Goutal-Maurel transcritical flow without shock, extruded across a channel",
                1.53, 0.66, exact.transcritical_bump, q=1.53),
        _goutal("goutal-tfs-2d", "Goutal-Maurel transcritical flow with a jump, extruded across a channel",
                0.18, 0.33, exact.transcritical_shock_bump, q=0.18, h_out=0.33),
        _goutal("goutal-sf-2d", "Goutal-Maurel subcritical flow, extruded across a channel",
                4.42, 2.0, exact.subcritical_bump, q=4.42, h_out=2.0),
        Scene(name="oblique-riemann-2d",
              description="Dam breaks (h = 2 | 1) along the diagonal of a periodic square, exact Stoker solution",
              domain=Domain((0.0, 0.0), (1.0, 1.0)), topography=flat_bottom,
              initial=partial(oblique_initial, **oblique), left=Boundary("periodic"), right=Boundary("periodic"),
              bottom=Boundary("periodic"), top=Boundary("periodic"), t_end=0.02, g=G,
              exact=partial(oblique_dam_break, **oblique), flat=True, tags=("dam-break", "conservation", "2d")),
    ]


def flat_bottom(x, y):
    """Z = 0."""
    return np.zeros_like(np.asarray(x, dtype=float) + y)


REFERENCES = {"lake-immersed-2d": REF_LAKE, "lake-island-2d": REF_LAKE, "leveque-hump-2d": REF_LEVEQUE,
              "goutal-tf-2d": REF_GOUTAL, "goutal-tfs-2d": REF_GOUTAL, "goutal-sf-2d": REF_GOUTAL,
              "oblique-riemann-2d": REF_OBLIQUE}


@swebench.hookimpl
def swebench_register(registry):
    for scene in build_scenes():
        registry.add_scene(scene, reference=REFERENCES[scene.name])
