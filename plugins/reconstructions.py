"""Built-in reconstructions: limited slopes of MUSCL (van Leer 1979) and wave limiters of the
wave-propagation method (LeVeque 1997), both written as one function ``slope(a, b)`` of the
backward difference a and the forward difference b (or of the upwind and the local wave
strength): for a TVD limiter phi, slope(a, b) = phi(a / b) b (Sweby 1984)."""

import swebench

SWEBY = "Sweby (1984) SIAM J. Numer. Anal. 21(5) 995-1011"


def no_slope(a, b):
    """No reconstruction: piecewise constant states, first order."""
    return 0.0


def minmod(a, b):
    """The smaller difference when both have the same sign, else 0 (the most dissipative TVD slope)."""
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


def vanleer(a, b):
    """van Leer's harmonic mean 2ab / (a + b) when a and b have the same sign, else 0 (smooth)."""
    if a * b <= 0.0:
        return 0.0
    return 2.0 * a * b / (a + b)


def mc(a, b):
    """The monotonised central slope: min(|a + b| / 2, 2|a|, 2|b|) with their sign, else 0."""
    if a * b <= 0.0:
        return 0.0
    s = min(abs(0.5 * (a + b)), 2.0 * abs(a), 2.0 * abs(b))
    return s if a > 0.0 else -s


def superbee(a, b):
    """Roe's superbee: max(min(2|a|, |b|), min(|a|, 2|b|)) with their sign, else 0 (the most compressive)."""
    if a * b <= 0.0:
        return 0.0
    s = max(min(2.0 * abs(a), abs(b)), min(abs(a), 2.0 * abs(b)))
    return s if a > 0.0 else -s


@swebench.hookimpl
def swebench_register(registry):
    registry.add_reconstruction("none", no_slope, order=1, tvd=True, symmetric=True,
                                reference="Godunov (1959) Mat. Sb. 47(89) 271-306 (piecewise constant states)")
    registry.add_reconstruction("minmod", minmod, order=2, tvd=True, symmetric=True,
                                reference=f"Roe (1986) Annu. Rev. Fluid Mech. 18 337-365; {SWEBY}")
    registry.add_reconstruction("vanleer", vanleer, order=2, tvd=True, symmetric=True,
                                reference=f"van Leer (1974) J. Comput. Phys. 14(4) 361-370; {SWEBY}")
    registry.add_reconstruction("mc", mc, order=2, tvd=True, symmetric=True,
                                reference=f"van Leer (1977) J. Comput. Phys. 23(3) 276-299; {SWEBY}")
    registry.add_reconstruction("superbee", superbee, order=2, tvd=True, symmetric=True,
                                reference=f"Roe (1985) Lect. Appl. Math. 22 163-193; {SWEBY}")
