"""The fluctuation (f-wave) schemes on particles, `sph-fwave` (trapezoidal Psi) and
`sph-fwave-bernoulli` (Bernoulli Psi): moving steady states and lakes at rest to round-off,
mass under closure, h >= 0 on the hard scenes, the cells scheme in the nearest-neighbour
limit (docs/numerics.md, section 14; README, Findings).

The default tests use three compiled combinations of the Bernoulli scheme (nearest-neighbour
lattice; irregular particles with the consistent operator at h = 2 dx; the lattice with dry
areas) and the cells one; everything with other combinations or long runs is ``slow``."""

from pathlib import Path

import numpy as np
import pytest

from swebench.analysis.convergence import eoc, jump_position
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.runner.run import run
from swebench.runner.study import load_study

BERNOULLI = "sph-fwave-bernoulli"
TRAPEZOIDAL = "sph-fwave"
NEAREST = dict(kernel="cubic-spline", h_ratio=1.0)  # nearest neighbours on a lattice: c_p = 1/2
IRREGULAR = dict(layout="jittered", jitter=0.3, operator="consistent", h_ratio=2.0)  # +-30 %, 4-5 neighbours
ROUND_OFF = 1e-12
STUDY = Path(__file__).resolve().parents[1] / "studies" / "fwave_particles.toml"


def _run(registry, **config):
    result = run(RunConfig(**config), registry)
    assert result.ok, result.reason
    return result


def _errors(registry, result, scene):
    h_exact, q_exact = registry.get("scene", scene).obj.exact(result.fields.x, result.t_reached)
    return np.abs(result.fields.h - h_exact), np.abs(result.fields.q - q_exact)


# -- moving steady states ---------------------------------------------------------------------

def test_bernoulli_keeps_the_subcritical_flow_exactly(registry):
    """SF, N = 100, t = 600 s (measured at N = 200: L-inf(q) 7e-14, L1(h) 9e-13, mass 2e-13): the
    discrete steady state is the exact one, and the mass that entered through the ghost
    pairs (their numerical mass flux) is accounted for to round-off."""
    result = _run(registry, scene="goutal-sf", scheme=BERNOULLI, n=100, **NEAREST)
    dh, dq = _errors(registry, result, "goutal-sf")
    assert dq.max() <= 1e-10
    assert result.metrics["l1_h"] <= 1e-11
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["ssp-rk2", "ssp-rk3"])
def test_every_integrator_reaches_the_same_steady_state(registry, integrator):
    """The steady state has delta_p = 0 on every pair, whatever the time stepping: the
    multi-stage loops reach it to round-off as Euler does (SF, N = 50)."""
    result = _run(registry, scene="goutal-sf", scheme=BERNOULLI, n=50, integrator=integrator, **NEAREST)
    dh, dq = _errors(registry, result, "goutal-sf")
    assert dq.max() <= 1e-10 and result.metrics["l1_h"] <= 1e-11
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow
@pytest.mark.parametrize("particles", [dict(NEAREST), dict(kernel="cubic-spline", h_ratio=2.0),
                                       dict(kernel="wendland-talk", h_ratio=2.0),
                                       dict(layout="jittered", jitter=0.3, operator="consistent"), dict(IRREGULAR)],
                         ids=["cubic-h1", "cubic-h2", "wendland-h2", "jitter30-h1", "jitter30-h2"])
def test_bernoulli_keeps_the_subcritical_flow_on_any_particle_set(registry, particles):
    """SF, N = 200, t = 600 s: L-inf(q) <= 1e-10 (measured 4e-14 ... 3e-13) on lattices with
    several neighbours and on +-30 % jittered particles: the Bernoulli Psi is path independent."""
    result = _run(registry, scene="goutal-sf", scheme=BERNOULLI, n=200, **particles)
    dh, dq = _errors(registry, result, "goutal-sf")
    assert dq.max() <= 1e-10 and result.metrics["l1_h"] <= 1e-11


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_bernoulli_is_exact_on_irregular_particles(registry):
    """The same on +-30 % jittered particles with 4-5 neighbours each (consistent operator),
    N = 100 to t = 600 s (measured at N = 200: L-inf(q) 2e-13)."""
    result = _run(registry, scene="goutal-sf", scheme=BERNOULLI, n=100, **IRREGULAR)
    dh, dq = _errors(registry, result, "goutal-sf")
    assert dq.max() <= 1e-10 and result.metrics["l1_h"] <= 1e-11


@pytest.mark.slow
def test_the_trapezoidal_psi_drifts_with_several_neighbours(registry):
    """The reason for the Bernoulli Psi: the trapezoidal one is exact only with nearest
    neighbours. SF, N = 200, t = 600 s: L-inf(q) 7e-14 at h = dx, 2.4e-6 at h = 2 dx."""
    nearest = _run(registry, scene="goutal-sf", scheme=TRAPEZOIDAL, n=200, **NEAREST)
    assert _errors(registry, nearest, "goutal-sf")[1].max() <= 1e-10
    wide = _run(registry, scene="goutal-sf", scheme=TRAPEZOIDAL, n=200, kernel="cubic-spline", h_ratio=2.0)
    assert _errors(registry, wide, "goutal-sf")[1].max() == pytest.approx(2.43e-6, rel=0.05)


JITTER30_NEAREST = dict(layout="jittered", jitter=0.3, operator="consistent")  # h = dx: nearest faces only


@pytest.mark.slow
@pytest.mark.parametrize("scene, particles, t_end, tolerance", [
    ("goutal-tf", NEAREST, 3000.0, 1e-9), ("goutal-tf", JITTER30_NEAREST, 600.0, 1e-12),
    ("goutal-tfs", NEAREST, 600.0, 1e-8), ("goutal-tfs", JITTER30_NEAREST, 600.0, 1e-9)],
    ids=["tf-lattice", "tf-jitter30", "tfs-lattice", "tfs-jitter30"])
def test_transcritical_flows_with_nearest_faces(registry, scene, particles, t_end, tolerance):
    """N = 200, L-inf(q) (TFS: |x - x_s| >= 0.5). Measured: TF 5.7e-10 at t = 3000 s (1.7e-8
    at t = 600 s, a slow transient: the residual is still 1.3e-7 there), 1.5e-13 on +-30 %
    jitter; TFS 8.0e-9 and 1.2e-10 away from the jump."""
    result = _run(registry, scene=scene, scheme=BERNOULLI, n=200, t_end=t_end, **particles)
    dq = _errors(registry, result, scene)[1]
    if scene == "goutal-tfs":
        dq = dq[np.abs(result.fields.x - jump_position(registry.get("scene", scene).obj)) >= 0.5]
    assert dq.max() <= tolerance


@pytest.mark.slow
@pytest.mark.parametrize("particles", [dict(kernel="cubic-spline", h_ratio=2.0), dict(IRREGULAR)],
                         ids=["cubic-h2", "jitter30-h2"])
def test_the_sonic_crest_with_several_neighbours(registry, particles):
    """TF, N = 200, t = 600 s at h = 2 dx: pairs that straddle the sonic crest or whose
    Bernoulli curve cannot reach the other end are not at equilibrium (the Psi falls back to
    the trapezoidal one there). Measured L-inf(q): 2.3e-5 / 1.7e-5 within 0.5 of the crest,
    1.4e-6 elsewhere; a fixed point (the same at t = 3000 s)."""
    result = _run(registry, scene="goutal-tf", scheme=BERNOULLI, n=200, **particles)
    dq = _errors(registry, result, "goutal-tf")[1]
    at_crest = np.abs(result.fields.x - 10.0) < 0.5
    assert dq[at_crest].max() <= 3e-5 and dq[~at_crest].max() <= 2e-6


# -- lakes at rest, mass, positivity -------------------------------------------------------------

LAKES = [pytest.param("lake-immersed", NEAREST, id="immersed-lattice"),
         pytest.param("lake-wavy", NEAREST, id="wavy-lattice"),
         pytest.param("lake-emerged", NEAREST, id="emerged-lattice"),
         pytest.param("lake-immersed", IRREGULAR, id="immersed-jitter30"),
         pytest.param("lake-wavy", IRREGULAR, id="wavy-jitter30", marks=pytest.mark.slow),
         # dry areas on irregular particles: a compiled combination of its own
         pytest.param("lake-emerged", IRREGULAR, id="emerged-jitter30", marks=pytest.mark.slow)]


@pytest.mark.parametrize("scheme", [BERNOULLI, pytest.param(TRAPEZOIDAL, marks=pytest.mark.slow)])
@pytest.mark.parametrize("scene, particles", LAKES)
def test_lakes_stay_at_rest(registry, scheme, scene, particles):
    """max |hu| and max |h - h_rest| after 200 steps (measured: 0 for the Bernoulli Psi, at
    most 1.4e-15 for the trapezoidal one, which is exact at rest on any pair)."""
    result = _run(registry, scene=scene, scheme=scheme, n=80, steps=200, **particles)
    h_rest, _ = registry.get("scene", scene).obj.exact(result.fields.x, 0.0)
    assert np.abs(result.fields.q).max() <= ROUND_OFF
    assert np.abs(result.fields.h - h_rest).max() <= ROUND_OFF


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
@pytest.mark.parametrize("scene", ["closed-bump", "flat-periodic"])
def test_mass_is_conserved_under_closure(registry, scene):
    """On +-30 % jittered particles with the consistent operator (closed: sum_j c_ij n_ij = 0)
    mass is conserved to round-off (measured 2e-15 after 1000 steps on closed-bump)."""
    result = _run(registry, scene=scene, scheme=BERNOULLI, n=100, steps=100, **IRREGULAR)
    f = result.fields
    h0 = registry.get("scene", scene).obj.initial_state(f.x)[0]
    assert abs(np.sum(f.volume * f.h) - np.sum(f.volume * h0)) <= ROUND_OFF * np.sum(f.volume * h0)


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_without_closure_mass_is_not_conserved(registry):
    """The fluctuation form is the flux form less 2 f(U_i) sum_j w_ij: with the raw SPH
    operator on jittered particles (sum_j w_ij != 0) mass changes (measured 3.7e-5 after
    1000 steps on closed-bump at h = 2 dx), which the closed operator removes."""
    raw = dict(IRREGULAR, operator="sph")
    result = _run(registry, scene="closed-bump", scheme=BERNOULLI, n=100, steps=200, **raw)
    assert abs(result.metrics["mass_balance"]) > 1e-7


@pytest.mark.parametrize("scene, particles", [("ritter", NEAREST), ("thacker", NEAREST), ("lake-emerged", NEAREST),
                                              ("dam-break-strong", NEAREST)])
@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_hard_scenes_keep_the_depth_non_negative(registry, scene, particles):
    """CFL 0.45 to the scene's end time, N = 100: no negative depth (a run fails on one).
    Thacker's wet/dry front needs the middle-depth test of dry_face (with the dry-side
    fallback alone the f-waves empty a nearly dry particle: here at t = 1.91)."""
    result = _run(registry, scene=scene, scheme=BERNOULLI, n=100, cfl=0.45, **particles)
    assert result.fields.h.min() >= 0.0 and result.diagnostics["clamped_depths"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("scheme", [BERNOULLI, TRAPEZOIDAL])
@pytest.mark.parametrize("scene", ["ritter", "thacker", "lake-emerged", "dam-break-strong"])
@pytest.mark.parametrize("particles", [dict(NEAREST), dict(kernel="cubic-spline", h_ratio=2.0), dict(IRREGULAR)],
                         ids=["cubic-h1", "cubic-h2", "jitter30-h2"])
def test_hard_scenes_keep_the_depth_non_negative_everywhere(registry, scheme, scene, particles):
    result = _run(registry, scene=scene, scheme=scheme, n=200, cfl=0.45, **particles)
    assert result.fields.h.min() >= 0.0


# -- the time step, the run keys -----------------------------------------------------------------

def test_time_step_is_the_particle_cfl_rule(registry):
    """dt max_i sum_j w_j |W'_ij| max|s| = cfl: at rest the pair speed is sqrt(g h) of the
    deeper side, and sum_j w_j |W'_ij| = 1/dx with nearest neighbours on a lattice."""
    result = _run(registry, scene="lake-immersed", scheme=BERNOULLI, n=80, steps=3, **NEAREST)
    scene = registry.get("scene", "lake-immersed").obj
    a, b = scene.domain.interval
    dx = (b - a) / 80
    dt = 0.45 * dx / np.sqrt(scene.g * result.fields.h.max())
    assert result.diagnostics["dt_max"] == pytest.approx(dt, rel=1e-12)


def test_the_shipped_study_resolves(registry):
    runs = load_study(STUDY).runs
    for config in runs:
        config.resolve(registry)
    assert {TRAPEZOIDAL, BERNOULLI, "fwave", "fwave-bernoulli", "sph-wb"} <= {c.scheme for c in runs}


@pytest.mark.parametrize("key, value", [("flux", "hll"), ("source", "conservative-sph"), ("pair_average", "upwind")])
def test_the_pair_term_is_the_scheme(registry, key, value):
    with pytest.raises(ConfigError, match=f"takes no {key}"):
        RunConfig(scene="goutal-sf", scheme=BERNOULLI, n=50, **{key: value}).resolve(registry)


# -- against the cells scheme and the others ------------------------------------------------------

def _cells_and_particles(registry, cells, particles, **config):
    a = _run(registry, scheme=cells, **config)
    b = _run(registry, scheme=particles, **NEAREST, **config)
    return (float(np.abs(a.fields.h - b.fields.h).max()), float(np.abs(a.fields.q - b.fields.q).max()),
            a.cost["steps"], b.cost["steps"])


def test_nearest_neighbours_are_the_cells_scheme(registry):
    """Cubic spline, h = dx, lattice: the particle scheme is the cells scheme fwave-bernoulli
    (c_p = 1/2, 2 c_p = 1/dx) to round-off (SF from rest, N = 100, 2000 steps)."""
    dh, dq, steps_cells, steps_particles = _cells_and_particles(registry, "fwave-bernoulli", BERNOULLI,
                                                                scene="goutal-sf", n=100, steps=2000)
    assert dh <= 1e-13 and dq <= 1e-13 and steps_cells == steps_particles


@pytest.mark.slow
@pytest.mark.parametrize("cells, particles", [("fwave", TRAPEZOIDAL), ("fwave-bernoulli", BERNOULLI)])
@pytest.mark.parametrize("scene, tolerance", [("goutal-sf", 1e-13), ("goutal-tf", 1e-13), ("goutal-tfs", 1e-13),
                                              ("dam-break", 1e-13), ("ritter", 1e-13), ("lake-emerged", 1e-13),
                                              ("thacker", 5e-13)])
def test_nearest_neighbours_are_the_cells_scheme_to_the_end(registry, cells, particles, scene, tolerance):
    """The same to each scene's end time (t = 600 s on the bumps), dry fallbacks included.
    Thacker's moving shore accumulates the most round-off (the particle loop adds the
    fluctuations, the cells loop differences the fluxes): 2.0e-13 in q after 884 steps."""
    dh, dq, _, _ = _cells_and_particles(registry, cells, particles, scene=scene, n=200)
    assert dh <= tolerance and dq <= tolerance


@pytest.mark.slow
def test_the_subcritical_depth_error_against_the_hybrid_scheme(registry):
    """SF, N = 200, t = 600 s, L1(h - h_exact): the finding of the README (measured 1.56e-5
    trapezoidal at h = dx, 8.8e-13 Bernoulli, against the hybrid scheme's sph-wb)."""
    l1 = {scheme: _run(registry, scene="goutal-sf", scheme=scheme, n=200, **NEAREST).metrics["l1_h"]
          for scheme in (TRAPEZOIDAL, BERNOULLI, "sph-wb")}
    assert l1[TRAPEZOIDAL] == pytest.approx(1.56e-5, rel=0.01)
    assert l1[BERNOULLI] <= 1e-11
    assert l1["sph-wb"] / l1[TRAPEZOIDAL] > 1e2


@pytest.mark.slow
@pytest.mark.parametrize("particles", [dict(NEAREST), dict(layout="jittered", jitter=0.1, operator="consistent"),
                                       dict(layout="jittered", jitter=0.1, operator="consistent", h_ratio=2.0)],
                         ids=["lattice", "jitter10-h1", "jitter10-h2"])
def test_dam_break_converges_at_first_order_on_irregular_particles(registry, particles):
    """The talk's dam break, N = 100 ... 800: EOC in L1(h) 0.77-0.82 on lattices and +-10 %
    jitter alike (sph-wb: 0.77-0.83): the pair-wise wave split stays consistent."""
    ns = [100, 200, 400, 800]
    errors = [_run(registry, scene="dam-break", scheme=BERNOULLI, n=n, **particles).metrics["l1_h"] for n in ns]
    rates = eoc(ns, errors)[1:]
    assert np.all(rates >= 0.7) and np.all(rates <= 1.1)
