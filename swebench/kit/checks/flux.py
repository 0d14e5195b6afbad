"""The battery of numerical fluxes: pointwise contracts (consistency, mirror symmetry, dry
and near-dry states, rotational invariance in 2D, sonic points, positivity) and runs of both
reference schemes."""

from __future__ import annotations

import math
import random
from typing import Iterator

import numpy as np

from swebench.kit.checks.report import (G, DRY, REFERENCE_SCHEMES, LAKES, CheckFailed, Item, Measure, _at_most, _finite_pair, _worst)
from swebench.kit.checks.runs import (_bind, lake_at_rest, mass_conservation, scheme_dam_break)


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


def flux_scale(h_l, q_l, h_r, q_r, g=G) -> float:
    """The size S of a numerical flux between two states: over both wet sides, the largest of
    |q|, |q u + g h^2 / 2| (the physical flux) and (|u| + c) h (its upwinding term, which
    dominates in shallow water). A dry side (h <= DRY) carries no flux: two dry states give 0."""
    scale = 0.0
    for h, q in ((h_l, q_l), (h_r, q_r)):
        if h > DRY:
            u = q / h
            scale = max(scale, abs(q), abs(q * u + 0.5 * g * h * h), (abs(u) + math.sqrt(g * h)) * h)
    return scale


def flux_error(difference: float, scale: float) -> float:
    """A flux difference relative to the scale S of :func:`flux_scale`; absolute where S = 0
    (both states dry), since nothing sets a scale there and the exact flux is 0."""
    return difference / scale if scale > 0.0 else difference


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
        error = flux_error(_worst([abs(f_h - e_h), abs(f_q - e_q)]), flux_scale(h, q, h, q))
        if not error <= worst:
            worst, where = error, f"worst at (h, q) = ({h:g}, {q:g}): F = ({f_h:.17g}, {f_q:.17g})"
    return _at_most(worst, 1e-13, where)


def flux_consistency(flux) -> Measure:
    """F(U, U) = F(U) on wet states, relative to the flux scale S (tol 1e-13)."""
    return _consistency_error(flux, WET)


def flux_sonic_consistency(flux) -> Measure:
    """F(U, U) = F(U) at and next to the sonic points u = +-c (tol 1e-13)."""
    return _consistency_error(flux, SONIC)


def flux_mirror_symmetry(flux) -> Measure:
    """F_h(h_r, -q_r, h_l, -q_l) = -F_h and F_q(...) = F_q on 2000 random pairs (tol 1e-12
    relative to the flux scale S of the pair)."""
    rng = random.Random(12345)
    worst, where = 0.0, ""
    for _ in range(2000):
        h_l, q_l = random_state(rng)
        h_r, q_r = random_state(rng)
        f_h, f_q = flux(h_l, q_l, h_r, q_r, G)
        m_h, m_q = flux(h_r, -q_r, h_l, -q_l, G)
        error = flux_error(_worst([abs(m_h + f_h), abs(m_q - f_q)]), flux_scale(h_l, q_l, h_r, q_r))
        if not error <= worst:
            worst, where = error, f"worst at U_l = ({h_l:g}, {q_l:g}), U_r = ({h_r:g}, {q_r:g})"
    return _at_most(worst, 1e-12, where)


def rotated(flux):
    """The flux in 2D as every 2D loop calls it: the engine's ``rotated_flux`` template
    (normal and tangential parts, the 1D flux on (h, q_n)) bound to this flux, in Python."""
    from swebench.engine.codegen import TEMPLATE_DIR

    def njit(*args, **options):  # the template's decorator, as a plain Python function
        return args[0] if args and callable(args[0]) else (lambda function: function)

    namespace = {"njit": njit, "flux": flux}
    exec(compile((TEMPLATE_DIR / "_rotated_flux.py").read_text(), "_rotated_flux.py", "exec"), namespace)
    return namespace["rotated_flux"]


def _rotate(c, s, x, y):
    return c * x - s * y, s * x + c * y


def flux_rotational_invariance(flux) -> Measure:
    """The flux in 2D (docs/numerics.md, section 13) on 2000 random pairs of 2D states and
    normals n, relative to the flux scale S of the normal states: along n = (1, 0) it is the
    1D flux on (h, q_x) to the bit; rotating the states and n by any angle rotates the flux
    (tol 1e-12); and it is conservative, G(U_R, U_L; -n) = -G(U_L, U_R; n) (tol 1e-12: what
    the 1D flux's mirror symmetry gives), so any 1D flux works in 2D unchanged."""
    G2 = rotated(flux)
    rng = random.Random(2024)
    worst, where = 0.0, ""
    for _ in range(2000):
        (h_l, q_l), (h_r, q_r) = random_state(rng), random_state(rng)
        t_l, t_r = (h_l * rng.uniform(-8.0, 8.0), h_r * rng.uniform(-8.0, 8.0))
        axis = G2(h_l, q_l, t_l, h_r, q_r, t_r, 1.0, 0.0, G, DRY)
        if axis[:2] != tuple(flux(h_l, q_l, h_r, q_r, G)):
            return Measure(f"along n = (1, 0): {axis[:2]} != the 1D flux {tuple(flux(h_l, q_l, h_r, q_r, G))}",
                           False, "the 1D flux to the bit", f"at U_l = ({h_l:g}, {q_l:g}), U_r = ({h_r:g}, {q_r:g})")
        theta, phi = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(0.0, 2.0 * math.pi)
        n_x, n_y = math.cos(theta), math.sin(theta)
        c, s = math.cos(phi), math.sin(phi)
        # The normal frame's states (q_l, t_l) and (q_r, t_r), in the plane along n.
        ql_x, ql_y = _rotate(n_x, n_y, q_l, t_l)
        qr_x, qr_y = _rotate(n_x, n_y, q_r, t_r)
        f = G2(h_l, ql_x, ql_y, h_r, qr_x, qr_y, n_x, n_y, G, DRY)
        # Everything turned by phi: the flux turns with it.
        a_l, b_l = _rotate(c, s, ql_x, ql_y)
        a_r, b_r = _rotate(c, s, qr_x, qr_y)
        m_x, m_y = _rotate(c, s, n_x, n_y)
        turned = G2(h_l, a_l, b_l, h_r, a_r, b_r, m_x, m_y, G, DRY)
        expected = (f[0], *_rotate(c, s, f[1], f[2]))
        back = G2(h_r, qr_x, qr_y, h_l, ql_x, ql_y, -n_x, -n_y, G, DRY)
        scale = flux_scale(h_l, q_l, h_r, q_r) + flux_scale(h_l, t_l, h_r, t_r)
        error = flux_error(_worst([abs(a - b) for a, b in zip(turned, expected)]
                                  + [abs(a + b) for a, b in zip(back, f)]), scale)
        if not error <= worst:
            worst, where = error, (f"worst at U_l = ({h_l:g}, {q_l:g}, {t_l:g}), U_r = ({h_r:g}, {q_r:g}, {t_r:g}) "
                                   f"(normal, tangential), n angle {theta:.3f}, turned by {phi:.3f}")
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
    from swebench.core.exact import stoker_dam_break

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
    """The flux compiled as the engine compiles it gives the Python values (1e-14 relative to
    the flux scale S of the pair)."""
    from swebench.engine.codegen import jit_plugin

    compiled = jit_plugin(flux)
    rng = random.Random(7)
    pairs = [(s, s) for s in WET] + [((0.0, 0.0), s) for s in WET] + [(s, (0.0, 0.0)) for s in WET]
    pairs += [((0.0, 0.0), (0.0, 0.0))]
    pairs += [(random_state(rng), random_state(rng)) for _ in range(300)]
    worst = 0.0
    for (h_l, q_l), (h_r, q_r) in pairs:
        py = flux(h_l, q_l, h_r, q_r, G)
        nb = compiled(h_l, q_l, h_r, q_r, G)
        worst = max(worst, flux_error(_worst([abs(nb[0] - py[0]), abs(nb[1] - py[1])]),
                                      flux_scale(h_l, q_l, h_r, q_r)))
    return _at_most(worst, 1e-14)


def flux_battery(entry, registry) -> Iterator[Item]:
    flux = entry.obj
    positive = bool(entry.properties.get("positive"))
    yield Item("consistency", True, lambda: flux_consistency(flux))
    yield Item("mirror-symmetry", True, lambda: flux_mirror_symmetry(flux))
    yield Item("dry-states", True, lambda: flux_dry_states(flux))
    yield Item("rotational-invariance", True, lambda: flux_rotational_invariance(flux))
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
    # Schemes whose source is built in (no source plugin), that take a flux (the f-wave schemes
    # have their own solver) and are declared well-balanced.
    for scheme in registry.entries("scheme"):
        defaults = scheme.properties["defaults"]
        if "source" in defaults or "flux" not in defaults or not scheme.properties.get("well_balanced"):
            continue
        for lake in LAKES:
            yield Item(f"lake-at-rest[{lake}, {scheme.name}]", True, _bind(
                lake_at_rest, registry, scene=lake, scheme=scheme.name, flux=entry.name), engine=True)
    for scheme in REFERENCE_SCHEMES.values():
        yield Item(f"stoker[dam-break, {scheme}]", True,
                   _bind(scheme_dam_break, registry, scheme=scheme, flux=entry.name), engine=True)


