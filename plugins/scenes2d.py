"""Built-in 2D scenes on boxes (docs/numerics.md, "Two dimensions on cells"): lakes at rest
over an immersed bump and around an island, LeVeque's small pulse over a hump, the
Goutal-Maurel bumps extruded across a walled channel, an oblique dam break, Thacker's planar
surface rotating in a paraboloid (exact, wetting and drying) and a circular dam break (with a
reference from the radial equations, docs/numerics.md "The radial reference").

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
REF_THACKER = ("W. C. Thacker (1981), Some exact solutions to the nonlinear shallow-water wave equations, "
               "J. Fluid Mech. 107, 499-508; O. Delestre et al. (2013), SWASHES, Int. J. Numer. Meth. Fluids "
               "72, 269-300, section 4.2.2 (planar surface in a paraboloid)")
REF_CIRCULAR = ("E. F. Toro (2001), Shock-Capturing Methods for Free-Surface Shallow Flows, Wiley (the circular "
                "dam break and the radially symmetric equations as its 1D reference); reference: the radial equations solved by "
                "second-order finite volumes on 4000 annuli (swebench.core.radial)")
REF_OBLIQUE = ("J. J. Stoker (1957), Water Waves, Interscience, along the normal of the dam (rotational "
               "invariance of the shallow-water equations); O. Delestre et al. (2013), SWASHES, section 4.1.1")

#: The width of the Goutal-Maurel channel: 4 cells at n = 100 (dx = 0.25), square cells for n
#: a multiple of 25.
CHANNEL_WIDTH = 1.0
WALL = Boundary("wall")

#: Thacker's planar surface in a paraboloid, SWASHES 4.2.2's parameters: bowl radius a, depth
#: h0 at the centre of the water, the water's centre circling the bowl's at the distance eta,
#: the box [0, L]^2 with L = 4. (SWASHES lists r0 = 0.8 too: it belongs to the curved-surface
#: case, 4.2.1, not to this one.) The water stays within eta + a = 1.5 of the centre, 0.5
#: from the walls; omega = sqrt(2 g h0) / a = 1.4007 rad/s, period 4.4857 s.
THACKER_2D = dict(a=1.0, h0=0.1, eta=0.5, centre=(2.0, 2.0))
THACKER_2D_BOX = 4.0
#: Z <- Z + h0 (1 + 0.01): min Z = 0.01 h0 > 0 under the dry cells, as the 1D bowl's shift
#: (plugins/hard_scenes.py) for the (H, X) schemes.
THACKER_2D_SHIFT = THACKER_2D["h0"] * 1.01
#: The circular dam break: h = 2 inside r0 = 0.3 of the centre of [0, 2]^2, h = 1 outside, at
#: rest, flat bottom, walls. At t = 0.1 the rarefaction has reached the centre (at 0.068 s)
#: and the shock is at r = 0.70, 0.3 short of the nearest wall, so the radial reference on
#: [0, 1] with a wall at r = 1 is the solution of the box (still at rest beyond r = 0.75).
CIRCULAR = dict(h_in=2.0, h_out=1.0, r0=0.3, centre=(1.0, 1.0))
CIRCULAR_RADIUS = 1.0
CIRCULAR_T_END = 0.1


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


def thacker_bowl_2d(x, y):
    """Thacker's paraboloid Z = h0 (r^2 / a^2 - 1), shifted by THACKER_2D_SHIFT."""
    return exact.thacker_paraboloid(x, y, THACKER_2D["a"], THACKER_2D["h0"], THACKER_2D["centre"],
                                    shift=THACKER_2D_SHIFT)


def thacker_2d_exact(x, y, t):
    return exact.thacker_planar_2d(x, y, t, g=G, **THACKER_2D)


def thacker_2d_initial(x, y):
    return thacker_2d_exact(x, y, 0.0)


def circular_exact(x, y, t):
    return exact.circular_dam_break(x, y, t, radius=CIRCULAR_RADIUS, g=G, **CIRCULAR)


def circular_initial(x, y):
    return exact.circular_column(x, y, **CIRCULAR)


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
        Scene(name="thacker-2d",
              description=(f"Thacker's planar surface rotating in a paraboloid (wetting and drying), one period "
                           f"T = {2 * math.pi / exact.thacker_frequency(THACKER_2D['a'], THACKER_2D['h0'], G):.5f} s, "
                           f"bowl shifted by {THACKER_2D_SHIFT:g} (z_shift), walls, exact solution"),
              domain=Domain((0.0, 0.0), (THACKER_2D_BOX, THACKER_2D_BOX)), topography=thacker_bowl_2d,
              initial=thacker_2d_initial, left=WALL, right=WALL, bottom=WALL, top=WALL,
              t_end=2.0 * math.pi / exact.thacker_frequency(THACKER_2D["a"], THACKER_2D["h0"], G), g=G,
              exact=thacker_2d_exact, dry=True, z_shift=THACKER_2D_SHIFT, tags=("wet-dry", "unsteady", "2d")),
        Scene(name="circular-dam-break-2d",
              description=("Circular dam break (h = 2 inside r = 0.3, 1 outside) on a flat bottom with walls, "
                           "reference: the radial equations at high resolution"),
              domain=Domain((0.0, 0.0), (2.0, 2.0)), topography=flat_bottom, initial=circular_initial,
              left=WALL, right=WALL, bottom=WALL, top=WALL, t_end=CIRCULAR_T_END, g=G, exact=circular_exact,
              flat=True, tags=("dam-break", "2d")),
    ]


def flat_bottom(x, y):
    """Z = 0."""
    return np.zeros_like(np.asarray(x, dtype=float) + y)


REFERENCES = {"lake-immersed-2d": REF_LAKE, "lake-island-2d": REF_LAKE, "leveque-hump-2d": REF_LEVEQUE,
              "goutal-tf-2d": REF_GOUTAL, "goutal-tfs-2d": REF_GOUTAL, "goutal-sf-2d": REF_GOUTAL,
              "oblique-riemann-2d": REF_OBLIQUE, "thacker-2d": REF_THACKER, "circular-dam-break-2d": REF_CIRCULAR}


@swebench.hookimpl
def swebench_register(registry):
    for scene in build_scenes():
        extra = {"z_shift": scene.z_shift} if scene.z_shift else {}
        registry.add_scene(scene, reference=REFERENCES[scene.name], **extra)
