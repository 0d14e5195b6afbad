"""Time integrators (kind ``integrator``, run key ``integrator``): explicit Euler and the SSP
Runge-Kutta schemes of Shu & Osher, compiled into both loops from their coefficients.
What an Euler step keeps under the CFL condition (h >= 0, the lake at rest, mass) every
SSP stage keeps; the temporal order is measured on a fixed grid against a far smaller dt."""

import sys
import textwrap

import numpy as np
import pytest

from swebench.cli.main import main
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError, PluginError
from swebench.core.registry import Integrator, Registry, load_registry
from swebench.kit.checks import FAILED, check
from swebench.kit.checks.integrator import (consistency, convex_weights, eocs, linear_order, stability_polynomial,
                                            temporal_errors, temporal_order)
from swebench.kit.checks.runs import lake_at_rest, mass_conservation
from swebench.runner.run import run
from swebench.runner.study import load_study

REG = load_registry()
SCHEMES = ("sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction")
SSP = ("ssp-rk2", "ssp-rk3")
INTEGRATORS = ("euler", *SSP)
HARD = ("ritter", "dam-break-strong", "thacker", "lake-emerged")


def test_the_integrators_are_a_plugin_kind(capsys):
    assert REG.names("integrator") == list(INTEGRATORS)
    assert main(["plugins", "--kind", "integrator"]) == 0
    listed = [line.split()[1] for line in capsys.readouterr().out.splitlines()[1:]]
    assert listed == list(INTEGRATORS)
    rk3 = REG.get("integrator", "ssp-rk3")
    assert rk3.properties["order"] == 3 and rk3.obj.beta == (1.0, 0.25, 2.0 / 3.0)


def test_the_run_key_defaults_to_euler_and_is_checked(tmp_path):
    assert RunConfig(scene="goutal-sf", scheme="sph-wb", n=10).resolve(REG).integrator == "euler"
    with pytest.raises(PluginError, match=r"integrator: unknown integrator 'ssp-rk4'.*ssp-rk2, ssp-rk3"):
        RunConfig(scene="goutal-sf", scheme="sph-wb", n=10, integrator="ssp-rk4").resolve(REG)
    study = tmp_path / "study.toml"
    study.write_text('name = "x"\n[[sweep]]\nscene = "goutal-sf"\nscheme = "sph-wb"\nn = 10\nintegrator = 3\n')
    with pytest.raises(ConfigError, match=r"\[\[sweep\]\] #1: integrator = 3 has the wrong type"):
        load_study(study)


@pytest.mark.parametrize("coefficients, message", [
    (dict(alpha=(0.0, 0.5), beta=(1.0,)), "alpha has 2 stages and beta 1"),
    (dict(alpha=(), beta=()), "alpha must be a non-empty sequence of finite numbers"),
    (dict(alpha=(0.0, "x"), beta=(1.0, 0.5)), "alpha must be a non-empty sequence"),
    (dict(alpha=(0.0, 0.5), beta=(1.0, float("nan"))), "beta must be a non-empty sequence"),
    (dict(alpha=(0.0, 0.6), beta=(1.0, 0.5)), r"alpha\[k\] \+ beta\[k\] must be 1 in every stage"),
])
def test_bad_coefficients_are_refused_with_one_message(coefficients, message):
    with pytest.raises(PluginError, match=message):
        Registry().add_integrator("bad", order=1, reference="none", summary="bad", **coefficients)


def test_an_integrator_plugin_file_is_used_by_the_loops(tmp_path):
    """The loops take the coefficients from the registry: a copy of Heun's under another name
    gives ssp-rk2's fields bit for bit; two plain Euler stages (beta = 1, 1) give others,
    and the battery finds them inconsistent (the step advances 2 dt)."""
    plugin = tmp_path / "mine.py"
    plugin.write_text(textwrap.dedent('''
        import swebench
        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_integrator("my-heun", alpha=(0.0, 0.5), beta=(1.0, 0.5), order=2,
                                    reference="none", summary="Heun again")
            registry.add_integrator("two-euler-steps", alpha=(0.0, 0.0), beta=(1.0, 1.0), order=1,
                                    reference="none", summary="two Euler steps of dt per step")
    '''))
    registry = load_registry([str(plugin)])
    for scheme in ("sph-wb",):  # the loops of the other schemes take them alike (same codegen)
        fields = {name: run(RunConfig(scene="flat-periodic", scheme=scheme, n=50, steps=20, integrator=name),
                            registry).fields for name in ("ssp-rk2", "my-heun", "two-euler-steps")}
        assert np.array_equal(fields["my-heun"].h, fields["ssp-rk2"].h)
        assert np.array_equal(fields["my-heun"].q, fields["ssp-rk2"].q)
        assert np.abs(fields["two-euler-steps"].h - fields["ssp-rk2"].h).max() > 1e-3
    assert not consistency(registry.get("integrator", "two-euler-steps").obj).ok


def test_changed_coefficients_change_the_stored_run_key(tmp_path):
    """A stored run is keyed by its integrator's name, origin and module source, so a run
    with edited coefficients is computed again, never taken from the store."""
    from swebench.runner.store import describe, run_key

    plugin = tmp_path / "mine.py"

    def key(beta):
        for name, module in list(sys.modules.items()):  # import the edited file afresh
            if getattr(module, "__file__", None) == str(plugin):
                del sys.modules[name]
        plugin.write_text(textwrap.dedent(f'''
            import swebench
            @swebench.hookimpl
            def swebench_register(registry):
                registry.add_integrator("mine", alpha=(0.0, 1 - {beta!r}), beta=(1.0, {beta!r}), order=1,
                                        reference="none", summary="mine")
        '''))
        registry = load_registry([str(plugin)])
        resolved = RunConfig(scene="flat-periodic", scheme="sph-wb", n=10, integrator="mine").resolve(registry)
        description = describe(resolved, registry)
        assert description["plugins"]["integrator"]["origin"] == f"file {plugin}"
        return run_key(description)

    assert key(0.5) == key(0.5) != key(0.25)
    builtin = describe(RunConfig(scene="flat-periodic", scheme="sph-wb", n=10).resolve(REG), REG)
    assert builtin["plugins"]["integrator"]["name"] == "euler"
    assert builtin["plugins"]["integrator"]["source"] not in ("", "unknown")


def test_euler_through_the_kind_is_the_euler_loop():
    """The default and an explicit 'euler' compile the same loop: same fields, bit for bit."""
    for scheme in SCHEMES:
        config = dict(scene="goutal-tfs", scheme=scheme, n=60, steps=300)
        a = run(RunConfig(**config), REG).fields
        b = run(RunConfig(**config, integrator="euler"), REG).fields
        assert np.array_equal(a.h, b.h) and np.array_equal(a.q, b.q)


# -- what an Euler step keeps, every SSP stage keeps ---------------------------------------------

# Measured (N = 100, CFL 0.45): every hard scene stays h >= 0 with both SSP integrators and
# every scheme, no depth clamped, mass to 1e-15; no time-step halving except thacker with
# sph-wb and ssp-rk3 (3 in 1232 steps): dt is chosen from U^n, and a later stage at the
# wet/dry front may need a smaller one. Halving is opt-in (max_dt_halvings), so that run
# fails by default with its place and time, and ends ok when halvings are allowed.
NEEDS_HALVINGS = {("thacker", "sph-wb", "ssp-rk3")}


# Every scheme and integrator on a dry (Ritter) and a wet (strong dam break) hard scene by
# default, which compiles each of their loops; Thacker's bowl and the emerged lake with -m slow.
POSITIVITY_CASES = [pytest.param(scene, scheme, integrator,
                                 marks=[] if scene in ("ritter", "dam-break-strong") else [pytest.mark.slow])
                    for integrator in SSP for scheme in SCHEMES for scene in HARD]


@pytest.mark.parametrize("scene, scheme, integrator", POSITIVITY_CASES)
def test_ssp_integrators_keep_depths_nonnegative(scene, scheme, integrator):
    halvings = 5 if (scene, scheme, integrator) in NEEDS_HALVINGS else 0
    r = run(RunConfig(scene=scene, scheme=scheme, n=100, cfl=0.45, integrator=integrator,
                      max_dt_halvings=halvings), REG)
    assert r.status == "ok", (r.reason, r.fail_time, r.fail_x)
    assert r.t_reached == pytest.approx(REG.get("scene", scene).obj.t_end)
    assert r.fields.h.min() >= 0.0
    assert 0 < r.diagnostics["dt_reductions"] <= halvings if halvings else r.diagnostics["dt_reductions"] == 0
    assert r.diagnostics["clamped_depths"] == 0
    assert abs(r.metrics["mass_balance"]) < 1e-12


def test_a_stage_that_needs_a_smaller_step_fails_by_default_with_its_place():
    r = run(RunConfig(scene="thacker", scheme="sph-wb", n=100, cfl=0.45, integrator="ssp-rk3"), REG)
    assert r.status == "failed" and r.reason.startswith("negative depth at x = ")
    assert r.fail_x is not None and r.fail_time is not None


@pytest.mark.parametrize("scheme", ("sph-wb", "hydrostatic-upwind"))
@pytest.mark.parametrize("integrator", SSP)
def test_a_halved_step_restarts_from_the_start_of_the_step(scheme, integrator):
    """Above the CFL bound (1.2 on thacker) a stage goes negative; dt is halved and the whole
    step redone from U^n. Measured: 53-354 halvings, then the run ends with h >= 0 and the
    mass to 1e-16, as with Euler."""
    r = run(RunConfig(scene="thacker", scheme=scheme, n=100, cfl=1.2, integrator=integrator,
                      max_dt_halvings=1000), REG)
    assert r.ok and r.diagnostics["dt_reductions"] > 10
    assert r.fields.h.min() >= 0.0 and abs(r.metrics["mass_balance"]) < 1e-13


@pytest.mark.parametrize("lake", ("lake-immersed", "lake-emerged"))
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_the_lake_stays_at_rest_with_every_integrator(lake, scheme, integrator):
    measure = lake_at_rest(REG, scene=lake, scheme=scheme, integrator=integrator)  # 200 steps, tol 1e-12
    assert measure.ok, measure


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_mass_is_conserved_to_round_off_in_a_closed_box(scheme, integrator):
    measure = mass_conservation(REG, scene="closed-bump", scheme=scheme, integrator=integrator)
    assert measure.ok and measure.value < 1e-14, measure


def test_the_steady_stop_finds_the_same_steady_state_with_every_integrator():
    """residual = max|U^{n+1} - U^n| / dt over the whole step: a steady state L(U) = 0 of the
    scheme does not depend on the integrator, so each stops there (steady_tol) and they agree."""
    fields = []
    for integrator in INTEGRATORS:
        r = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=50, steady_tol=1e-8,
                          integrator=integrator), REG)
        assert r.ok and r.t_reached < r.config["t_end"] and r.metrics["residual"] < 1e-8
        fields.append(r.fields)
    for other in fields[1:]:
        assert np.abs(other.q - fields[0].q).max() < 1e-6 and np.abs(other.h - fields[0].h).max() < 1e-6


# -- temporal order ------------------------------------------------------------------------------

# Measured on flat-periodic (N = 100, t = 0.1) against ssp-rk3 at CFL 0.004, max error of h, q
# at CFL 0.2 / 0.1 / 0.05 (the same for the three schemes):
#   euler 7.08e-3 / 3.52e-3 / 1.75e-3 (EOC 1.01, 1.01); ssp-rk2 2.93e-5 / 7.38e-6 / 1.85e-6
#   (1.99, 2.00); ssp-rk3 1.64e-7 / 2.05e-8 / 2.56e-9 (3.00, 3.00).
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("integrator, low, high", [("euler", 0.95, 1.1), ("ssp-rk2", 1.9, 2.1),
                                                   ("ssp-rk3", 2.9, 3.1)])
def test_temporal_order(scheme, integrator, low, high):
    errors = temporal_errors(REG, integrator, scheme, reference="ssp-rk3")
    rates = eocs(errors)
    assert all(low <= r <= high for r in rates), (errors, rates)


def test_stability_polynomials_are_the_truncated_exponential():
    for name, order in (("euler", 1), ("ssp-rk2", 2), ("ssp-rk3", 3)):
        integrator = REG.get("integrator", name).obj
        np.testing.assert_allclose(stability_polynomial(integrator), [1, 1, 0.5, 1 / 6][:order + 1], rtol=1e-15)
        assert linear_order(integrator) == order


# -- the battery ---------------------------------------------------------------------------------

def test_the_battery_fails_bad_coefficients():
    """(The built-ins pass it: tests/test_check.py runs every built-in's battery.)"""
    # Not convex (a negative weight of U^n): caught, with the stage named.
    measure = convex_weights(Integrator(alpha=(0.0, -0.5), beta=(1.0, 1.5)))
    assert not measure.ok and "stage 2: alpha < 0" in measure.detail
    assert convex_weights(REG.get("integrator", "ssp-rk3").obj).ok
    # Not consistent: one stage of half a step.
    assert not consistency(Integrator(alpha=(0.5,), beta=(0.5,))).ok
    # Declared third order, but only second order: the order check fails (and the battery
    # then skips its runs); measured in time, the EOC is 2, short of 3 - 0.15.
    registry = load_registry()
    registry.add_integrator("fake-rk3", alpha=(0.0, 0.5), beta=(1.0, 0.5), order=3, reference="none", summary="x")
    report = check(registry, "integrator", "fake-rk3")
    assert [c.name for c in report.checks if c.outcome == FAILED] == ["order[stability polynomial, 3]"]
    measure = temporal_order(registry, "fake-rk3", 3, "hydrostatic-upwind")
    assert not measure.ok and 1.9 < measure.value < 2.1, measure
