"""The engine: compiled and uncompiled loops agree; failures are caught where they happen."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.runner.run import run

CASES = [
    dict(scene="goutal-tf", scheme="sph-wb"),
    dict(scene="goutal-tfs", scheme="sph-wb", kernel="wendland-talk", h_ratio=1.5, layout="jittered", jitter=0.1),
    dict(scene="lake-emerged", scheme="sph-wb", flux="suliciu"),
    dict(scene="dam-break", scheme="sph-wb", source="pointwise-sph", flux="rusanov"),
    dict(scene="goutal-sf", scheme="hydrostatic-upwind"),
    dict(scene="goutal-tf", scheme="hydrostatic-upwind", source="berthon-foucher-faces", flux="hlle"),
    dict(scene="dam-break", scheme="hydrostatic-upwind", source="pointwise-fv", flux="roe"),
    dict(scene="goutal-tfs", scheme="hydrostatic-reconstruction", flux="suliciu"),
    dict(scene="ritter", scheme="hydrostatic-reconstruction"),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(str(v) for v in c.values()))
def test_compiled_and_python_loops_agree(registry, case):
    compiled = run(RunConfig(n=40, steps=30, **case), registry)
    python = run(RunConfig(n=40, steps=30, compiled=False, **case), registry)
    assert compiled.ok and python.ok
    scale = np.abs(python.fields.h).max() + np.abs(python.fields.q).max()
    assert np.abs(compiled.fields.h - python.fields.h).max() <= 1e-13 * scale
    assert np.abs(compiled.fields.q - python.fields.q).max() <= 1e-13 * scale


def test_a_blow_up_is_recorded_with_reason_time_and_place(registry):
    result = run(RunConfig(scene="dam-break", scheme="hydrostatic-upwind", flux="exploding", n=50), registry)
    assert result.status == "failed"
    assert "non-finite" in result.reason
    assert 0 < result.fail_time < 0.05
    assert 0.3 < result.fail_x < 0.8  # near the dam, where the discharge grows fastest
    record = result.record()
    assert record["status"] == "failed" and record["fail_time"] == result.fail_time


@pytest.mark.parametrize("scheme", ["sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_a_negative_depth_fails_the_run_by_default_with_its_place_and_time(registry, scheme):
    config = RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5)
    assert config.max_dt_halvings == 0
    result = run(config, registry)
    assert result.status == "failed" and result.diagnostics["dt_reductions"] == 0
    assert result.reason.startswith("negative depth")
    assert f"x = {result.fail_x:.6g}" in result.reason and f"t = {result.fail_time:.6g}" in result.reason
    assert abs(result.fail_x - 0.5) < 0.05 and 0 < result.fail_time < 0.01  # at the dam, at once


@pytest.mark.parametrize("scheme", ["sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_halving_the_time_step_is_opt_in_and_changes_the_result(registry, scheme):
    # Measured (n = 200, CFL 1.5): 9-10 halvings let the run finish "ok" with an L1 depth
    # error 2.9-3.1 times the one at CFL 0.45: the halvings hide an unstable CFL.
    hidden = run(RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5, max_dt_halvings=None), registry)
    careful = run(RunConfig(scene="dam-break", scheme=scheme, n=200), registry)
    assert hidden.ok and 9 <= hidden.diagnostics["dt_reductions"] <= 10
    assert careful.ok and careful.diagnostics["dt_reductions"] == 0
    assert 2.8 < hidden.metrics["l1_h"] / careful.metrics["l1_h"] < 3.2
    budget = run(RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5, max_dt_halvings=3), registry)
    assert budget.status == "failed" and budget.diagnostics["dt_reductions"] == 3
    assert "after 3 time-step halvings" in budget.reason


def test_steady_stop_reaches_the_same_state_sooner(registry):
    full = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=100), registry)
    early = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=100, steady_tol=1e-9), registry)
    assert early.ok and early.t_reached < full.t_reached
    assert early.metrics["l2_q"] == pytest.approx(full.metrics["l2_q"], rel=1e-6)


def test_mass_balance_accounts_for_boundary_fluxes(registry):
    for scheme in ("sph-wb", "hydrostatic-upwind"):
        result = run(RunConfig(scene="goutal-tf", scheme=scheme, n=100, t_end=50.0), registry)
        assert abs(result.metrics["mass_balance"]) < 1e-12


def test_long_runs_report_status_lines_between_chunks(registry, monkeypatch, caplog):
    import swebench.engine.simulate as simulate

    monkeypatch.setattr(simulate, "CHUNK_WORK", 2000.0)  # a chunk of ~10 steps
    monkeypatch.setattr(simulate, "STATUS_EVERY", 0.0)
    chunked = None
    with caplog.at_level("INFO", logger="swebench.run"):
        chunked = run(RunConfig(scene="goutal-sf", scheme="sph-wb", n=100, steps=200), registry)
    assert any("ns per particle-step" in r.getMessage() and "dt =" in r.getMessage() for r in caplog.records)
    monkeypatch.setattr(simulate, "CHUNK_WORK", 5e7)
    whole = run(RunConfig(scene="goutal-sf", scheme="sph-wb", n=100, steps=200), registry)
    assert chunked.cost["steps"] == whole.cost["steps"] == 200
    assert np.array_equal(chunked.fields.q, whole.fields.q)  # chunks change nothing


def test_every_run_records_what_it_cost(registry):
    result = run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=100, steps=50), registry)
    cost = result.cost
    assert cost["steps"] == 50 and cost["wall_loop"] > 0 and cost["ns_per_particle_step"] > 0
    assert cost["wall_total"] >= cost["wall_setup"] + cost["wall_compile"] + cost["wall_loop"] - 1e-9
    # 100 particles + ghosts: a few kB of loop arrays, inside a process of at least tens of MB.
    assert 0 < cost["memory_mb"] < 1 < cost["max_rss_mb"]
    assert set(cost) <= set(result.record())


# Positions and pairs behind the dimension interface (swebench.core.geometry): the 1D views
# are the arrays the engine used before it.

def _ghosted_pairs(registry, layout="jittered", h_ratio=1.5):
    from swebench.engine import simulate
    from swebench.engine.particles import build_pairs, lattice, with_ghosts

    scene = registry.get("scene", "dam-break").obj  # walls on [0, 1]
    kernel = registry.get("kernel", "cubic-spline").obj
    particles = lattice(scene, 50, layout, 0.2, 1)
    h = h_ratio * particles.spacing
    ghosted = with_ghosts(particles, scene, kernel.support * h)
    dkernel = simulate.kernel_derivative(kernel, h, scene.dimension, True)
    return particles, ghosted, build_pairs(ghosted, dkernel, kernel.support * h), dkernel


def test_particle_positions_are_n_by_d_with_x_their_view(registry):
    particles, ghosted, _, _ = _ghosted_pairs(registry, layout="uniform")
    assert particles.positions.shape == (50, 1) and np.shares_memory(particles.x, particles.positions)
    assert np.array_equal(particles.x, 0.0 + (np.arange(50) + 0.5) * (1.0 / 50))  # the old cell centres
    m = ghosted.volume.size
    assert ghosted.positions.shape == (m, 1) and np.array_equal(ghosted.x[ghosted.real], particles.x)
    assert np.all(np.diff(ghosted.x) > 0)  # sorted, ghosts included


def test_pair_weights_in_1d_are_the_old_signed_weights(registry):
    _, ghosted, pairs, dkernel = _ghosted_pairs(registry)
    x, vol = ghosted.x, ghosted.volume
    old = dkernel(x[pairs.left] - x[pairs.right])  # W'_LR = dW/dr(x_L - x_R), odd in r
    assert np.array_equal(pairs.w_left, vol[pairs.right] * old)
    assert np.array_equal(pairs.w_right, -vol[pairs.left] * old)
    geometry = pairs.geometry
    assert geometry.normal.shape == (pairs.left.size, 1) and np.all(geometry.normal == 1.0)
    assert np.array_equal(geometry.distance, x[pairs.right] - x[pairs.left])
    assert np.array_equal(pairs.c_left, pairs.w_left) and np.all(pairs.c_right > 0)


def test_the_1d_loop_refuses_pairs_whose_normal_is_not_plus_x(registry, monkeypatch):
    from dataclasses import replace

    from swebench.core.errors import SwebenchError
    from swebench.core.geometry import PairGeometry
    from swebench.engine import simulate
    from swebench.engine.particles import check_flux_direction

    _, ghosted, pairs, _ = _ghosted_pairs(registry)
    check_flux_direction(pairs)
    reversed_first = PairGeometry.between(ghosted.positions, pairs.right[:1], pairs.left[:1])
    with pytest.raises(SwebenchError, match=r"pair 0 .* has the normal \[-1.\]; the 1D loop needs"):
        check_flux_direction(replace(pairs, geometry=reversed_first))
    # The engine checks the pairs it gives the loop.
    build = simulate.build_pairs

    def swapped(*args):
        built = build(*args)
        return replace(built, geometry=PairGeometry.between(args[0].positions, built.right, built.left))

    monkeypatch.setattr(simulate, "build_pairs", swapped)
    with pytest.raises(SwebenchError, match="normal to be \\+x"):
        run(RunConfig(scene="dam-break", scheme="sph-wb", n=20, steps=1), registry)


def test_a_kernel_without_the_scene_s_dimension_is_refused_in_one_message():
    from swebench.core.errors import ConfigError
    from swebench.core.registry import load_registry

    registry = load_registry()  # its own: the contract tests run on every registered kernel
    cubic = registry.get("kernel", "cubic-spline").obj
    registry.add_kernel("planar-only", cubic.theta, cubic.dtheta, support=cubic.support,
                        normalisation={2: cubic.normalisation[2]}, reference="test fixture")
    with pytest.raises(ConfigError, match="kernel 'planar-only' has no normalisation in dimension 1 "
                                          r"\(scene 'dam-break'\); it declares dimensions 2"):
        run(RunConfig(scene="dam-break", scheme="sph-wb", kernel="planar-only", n=20, steps=1), registry)
