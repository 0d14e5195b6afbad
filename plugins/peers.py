"""Peer schemes: Clawpack's PyClaw classic on cells, in the same rows and figures as ours.

Registered whether or not Clawpack is installed, so that ``swebench plugins`` lists them; a
run without it fails with one message saying how to install it (property ``available``).
"""

from functools import partial

import swebench
from swebench.core.scheme import Scheme
from swebench.engine.pyclaw_peer import pyclaw_available, simulate_pyclaw

PEER_DEFAULTS = {"order": 1, "limiter": "mc"}  # the limiter applies to order 2 only

PYCLAW_FWAVE = Scheme(
    name="pyclaw-fwave",
    summary="PyClaw classic (Clawpack), f-wave Roe solver with bathymetry; order 1, or 2 with a limiter (peer)",
    discretisation="cells",
    simulate=partial(simulate_pyclaw, riemann_solver="shallow_bathymetry_fwave_1D"),
    defaults=dict(PEER_DEFAULTS),
)

PYCLAW_AUGMENTED = Scheme(
    name="pyclaw-augmented",
    summary="PyClaw classic (Clawpack), George's augmented Riemann solver (wet-dry); order 1, or 2 with a limiter (peer)",
    discretisation="cells",
    simulate=partial(simulate_pyclaw, riemann_solver="sw_aug_1D"),
    defaults=dict(PEER_DEFAULTS),
)

PYCLAW = "Ketcheson et al. (2012) PyClaw, SIAM J. Sci. Comput. 34(4) C210-C231"


@swebench.hookimpl
def swebench_register(registry):
    available = pyclaw_available()
    registry.add_scheme(PYCLAW_FWAVE, reference=(f"{PYCLAW}; Bale, LeVeque, Mitran & Rossmanith (2002) SIAM J. Sci. "
                                                 "Comput. 24(3) 955-978; George (2008) J. Comput. Phys. 227(6) 3089-3113"),
                        peer="clawpack", available=available)
    registry.add_scheme(PYCLAW_AUGMENTED, reference=f"{PYCLAW}; George (2008) J. Comput. Phys. 227(6) 3089-3113",
                        peer="clawpack", available=available)
