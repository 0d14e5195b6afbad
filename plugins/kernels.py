"""SPH kernels (spec section 2): W(r, h) = C_d / h^d * theta(|r| / h).

The profiles are plain float arithmetic on ``math`` only, because the engine compiles them
with ``numba.njit``; powers are written as products so compiled and interpreted values agree
to the last bit. Every normalisation constant below is a closed form, checked by exact
rational integration of the piecewise polynomials and by quadrature in the tests.
"""

import math

import swebench


# -- cubic spline (M4) ----------------------------------------------------------------------

def cubic_theta(q):
    """Cubic B-spline (M4) profile, 4x the textbook one: 4 - 6q^2 + 3q^3 (q < 1), (2 - q)^3 (q < 2).

    Monaghan & Lattanzio 1985, A&A 149, 135; Monaghan 1992, ARA&A 30, 543.
    The factor 4 (the talk's form) makes C_1 = 1/6; C_2 = 5/(14 pi), C_3 = 1/(4 pi), i.e. the
    textbook 2/3, 10/(7 pi), 1/pi divided by 4.
    2D: int_0^1 (4 - 6q^2 + 3q^3) q dq + int_1^2 (2 - q)^3 q dq = 11/10 + 3/10 = 7/5, so
    2 pi C_2 7/5 = 1 gives C_2 = 5/(14 pi): Monaghan 1992's 10/(7 pi) for 1/4 of theta.
    """
    if q < 1.0:
        return 4.0 - 6.0 * q * q + 3.0 * q * q * q
    if q < 2.0:
        s = 2.0 - q
        return s * s * s
    return 0.0


def cubic_dtheta(q):
    """d theta / dq of the cubic spline profile (Monaghan 1992, ARA&A 30, 543)."""
    if q < 1.0:
        return -12.0 * q + 9.0 * q * q
    if q < 2.0:
        s = 2.0 - q
        return -3.0 * s * s
    return 0.0


# -- Wendland C2 profile of the talk (the 2D/3D function, used in 1D) -------------------------

def wendland_talk_theta(q):
    """The talk's Wendland profile (2 - q)^4 (1 + 2q), q < 2: Wendland's C2 function for d <= 3.

    Wendland 1995, Adv. Comput. Math. 4, 389 (psi_{3,1}, rescaled to support 2).
    It is positive definite in 1D too, but it is not the minimal-degree 1D C2 function
    (that is "wendland-c2-1d"). C_1 = 3/64, C_2 = 7/(64 pi), C_3 = 21/(256 pi).
    2D: with s = 2 - q, int_0^2 s^4 (10 - 9s + 2s^2) ds = 64 - 96 + 256/7 = 32/7, so
    C_2 = 7/(64 pi): Dehnen & Aly 2012 give 7/pi for (1 - r)^4 (1 + 4r) on the unit
    support, and theta(q) = 16 (1 - q/2)^4 (1 + 4 q/2) on support 2, i.e. 7/(4 pi) / 16.
    """
    if q < 2.0:
        s = 2.0 - q
        return s * s * s * s * (1.0 + 2.0 * q)
    return 0.0


def wendland_talk_dtheta(q):
    """d theta / dq = -10 q (2 - q)^3 of the talk's Wendland profile (Wendland 1995)."""
    if q < 2.0:
        s = 2.0 - q
        return -10.0 * q * s * s * s
    return 0.0


# -- standard 1D Wendland C2 -----------------------------------------------------------------

def wendland_c2_1d_theta(q):
    """Standard 1D Wendland C2 profile (1 - q/2)^3 (1 + 3q/2), q < 2 (support 2h), C_1 = 5/8.

    Wendland 1995, Adv. Comput. Math. 4, 389 (psi_{2,1}); Dehnen & Aly 2012, MNRAS 425, 1068.
    Only the 1D constant is declared: psi_{2,1} is not positive definite in 2D or 3D (Wendland
    1995: psi_{l,k} is positive definite on R^d for l >= floor(d/2) + k + 1, i.e. l >= 3 in
    2D), so it is not a 2D/3D kernel even though its integral there is finite (it would be
    C_2 = 5/(4 pi)); 2D particle set-ups refuse it with a ConfigError.
    """
    if q < 2.0:
        s = 1.0 - 0.5 * q
        return s * s * s * (1.0 + 1.5 * q)
    return 0.0


def wendland_c2_1d_dtheta(q):
    """d theta / dq = -3 q (1 - q/2)^2 of the 1D Wendland C2 profile (Dehnen & Aly 2012)."""
    if q < 2.0:
        s = 1.0 - 0.5 * q
        return -3.0 * q * s * s
    return 0.0


# -- quintic spline (M6) ---------------------------------------------------------------------

def quintic_theta(q):
    """Quintic B-spline (M6) profile (3-q)^5 - 6(2-q)^5 + 15(1-q)^5, truncated piecewise, q < 3.

    Schoenberg 1946, Q. Appl. Math. 4, 45; Morris 1996, PhD thesis, Monash University;
    Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214.
    C_1 = 1/120, C_2 = 7/(478 pi), C_3 = 1/(120 pi) (the 3/(359 pi) sometimes quoted is wrong).
    2D: int_0^a (a - q)^5 q dq = a^7 / 42, so int theta q dq = (3^7 - 6 2^7 + 15) / 42 = 239/7
    and C_2 = 7/(478 pi), as in Morris, Fox & Zhu 1997.
    """
    if q >= 3.0:
        return 0.0
    a = 3.0 - q
    r = a * a * a * a * a
    if q < 2.0:
        b = 2.0 - q
        r -= 6.0 * b * b * b * b * b
        if q < 1.0:
            c = 1.0 - q
            r += 15.0 * c * c * c * c * c
    return r


def quintic_dtheta(q):
    """d theta / dq of the quintic spline profile (Morris 1996)."""
    if q >= 3.0:
        return 0.0
    a = 3.0 - q
    r = -5.0 * a * a * a * a
    if q < 2.0:
        b = 2.0 - q
        r += 30.0 * b * b * b * b
        if q < 1.0:
            c = 1.0 - q
            r -= 75.0 * c * c * c * c
    return r


# -- truncated Gaussian ----------------------------------------------------------------------

_GAUSS_CUT = 3.0
# exp(-9): makes theta vanish at the cut. A float global, so numba freezes it as a constant.
_GAUSS_SHIFT = math.exp(-_GAUSS_CUT * _GAUSS_CUT)


def gaussian_theta(q):
    """Gaussian exp(-q^2) - exp(-9) for q < 3, else 0: truncated at 3 and shifted to be continuous.

    Gingold & Monaghan 1977, MNRAS 181, 375; Liu & Liu 2003, Smoothed Particle
    Hydrodynamics, World Scientific. The shift makes theta continuous at q = 3 (the slope
    still jumps by 6 exp(-9) there, so the kernel is only C0); the constants are those of the
    shifted, truncated profile, so the integral is exactly 1 in every dimension.
    2D: 2 pi int_0^3 (exp(-q^2) - exp(-9)) q dq = pi (1 - 10 exp(-9)), so C_2 = 1 / that
    (1/pi untruncated, as in Liu & Liu 2003).
    """
    if q < 3.0:
        return math.exp(-q * q) - _GAUSS_SHIFT
    return 0.0


def gaussian_dtheta(q):
    """d theta / dq = -2 q exp(-q^2) for q < 3 of the truncated Gaussian (Liu & Liu 2003)."""
    if q < 3.0:
        return -2.0 * q * math.exp(-q * q)
    return 0.0


def _gaussian_normalisation():
    # Integrals of exp(-q^2) - exp(-c^2) over |q| < c in 1D, 2D (disc), 3D (ball).
    c, e = _GAUSS_CUT, _GAUSS_SHIFT
    sqrt_pi, erf = math.sqrt(math.pi), math.erf(_GAUSS_CUT)
    i1 = sqrt_pi * erf - 2.0 * c * e
    i2 = math.pi * (1.0 - e - c * c * e)
    i3 = 4.0 * math.pi * (sqrt_pi / 4.0 * erf - c / 2.0 * e - c ** 3 / 3.0 * e)
    return {1: 1.0 / i1, 2: 1.0 / i2, 3: 1.0 / i3}


@swebench.hookimpl
def swebench_register(registry):
    registry.add_kernel(
        "cubic-spline", cubic_theta, cubic_dtheta, support=2.0,
        normalisation={1: 1.0 / 6.0, 2: 5.0 / (14.0 * math.pi), 3: 1.0 / (4.0 * math.pi)},
        reference="J. J. Monaghan and J. C. Lattanzio (1985), A refined particle method for "
                  "astrophysical problems, Astronomy and Astrophysics 149, 135-143; "
                  "J. J. Monaghan (1992), Smoothed particle hydrodynamics, Annual Review of "
                  "Astronomy and Astrophysics 30, 543-574",
        summary="Cubic B-spline (M4), support 2h; the talk's profile 4 - 6q^2 + 3q^3, 1D C = 1/6",
        smoothness="C2",
    )
    registry.add_kernel(
        "wendland-talk", wendland_talk_theta, wendland_talk_dtheta, support=2.0,
        normalisation={1: 3.0 / 64.0, 2: 7.0 / (64.0 * math.pi), 3: 21.0 / (256.0 * math.pi)},
        reference="H. Wendland (1995), Piecewise polynomial, positive definite and compactly "
                  "supported radial functions of minimal degree, Advances in Computational "
                  "Mathematics 4, 389-396",
        summary="The talk's Wendland profile (2 - q)^4 (1 + 2q), the 2D/3D C2 function, support 2h",
        smoothness="C2",
    )
    registry.add_kernel(
        "wendland-c2-1d", wendland_c2_1d_theta, wendland_c2_1d_dtheta, support=2.0,
        normalisation={1: 5.0 / 8.0},
        reference="H. Wendland (1995), Piecewise polynomial, positive definite and compactly "
                  "supported radial functions of minimal degree, Advances in Computational "
                  "Mathematics 4, 389-396; W. Dehnen and H. Aly (2012), Improving convergence "
                  "in smoothed particle hydrodynamics simulations without pairing instability, "
                  "Monthly Notices of the Royal Astronomical Society 425, 1068-1082",
        summary="Standard 1D Wendland C2 kernel (1 - q/2)^3 (1 + 3q/2), support 2h, 1D only",
        smoothness="C2",
    )
    registry.add_kernel(
        "quintic-spline", quintic_theta, quintic_dtheta, support=3.0,
        normalisation={1: 1.0 / 120.0, 2: 7.0 / (478.0 * math.pi), 3: 1.0 / (120.0 * math.pi)},
        reference="I. J. Schoenberg (1946), Contributions to the problem of approximation of "
                  "equidistant data by analytic functions, Quarterly of Applied Mathematics 4, "
                  "45-99; J. P. Morris (1996), Analysis of smoothed particle hydrodynamics with "
                  "applications, PhD thesis, Monash University",
        summary="Quintic B-spline (M6), support 3h",
        smoothness="C4",
    )
    registry.add_kernel(
        "gaussian", gaussian_theta, gaussian_dtheta, support=_GAUSS_CUT,
        normalisation=_gaussian_normalisation(),
        reference="R. A. Gingold and J. J. Monaghan (1977), Smoothed particle hydrodynamics: "
                  "theory and application to non-spherical stars, Monthly Notices of the Royal "
                  "Astronomical Society 181, 375-389; G. R. Liu and M. B. Liu (2003), Smoothed "
                  "Particle Hydrodynamics: a Meshfree Particle Method, World Scientific",
        summary="Gaussian exp(-q^2) truncated at 3h, shifted to vanish there, renormalised exactly",
        smoothness="C0",
    )
