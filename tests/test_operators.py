"""Pair operators (run key ``operator``): the default ``sph`` is the talk's scheme unchanged,
``renormalised`` is ``renormalise = true``, and ``consistent`` (closed, linearly consistent,
antisymmetric, positive faces) keeps the lake at rest and makes the dam break converge on
jittered particles."""

import textwrap

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError, PluginError, SwebenchError
from swebench.core.registry import load_registry
from swebench.engine.particles import apply_operator, operator_defects
from swebench.kit.checks import check
from swebench.kit.checks.operator import antisymmetry, defect, operator_pairs, positivity
from swebench.runner.run import run

from test_well_balanced import lake_deviation

JIT30 = dict(layout="jittered", jitter=0.3, seed=1)


def op(registry, name):
    return registry.get("operator", name).obj


def _run(registry, **config):
    result = run(RunConfig(**config), registry)
    assert result.ok, result.reason
    return result


# -- the kind and the run key ------------------------------------------------------------------

def test_the_three_builtin_operators_are_registered_with_their_properties(registry):
    props = {name: registry.get("operator", name).properties for name in registry.names("operator")}
    assert set(props) >= {"sph", "renormalised", "consistent"}
    assert all(props["consistent"][key] for key in ("conservative", "closed", "consistent", "positive"))
    assert not props["sph"]["closed"] and not props["renormalised"]["conservative"]


def test_an_operator_with_the_wrong_signature_is_refused(tmp_path):
    plugin = tmp_path / "badop.py"
    plugin.write_text(textwrap.dedent('''
        import swebench
        def two(c_left, c_right):
            """Too few arguments."""
            return c_left, c_right
        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_operator("bad", two, conservative=True, closed=False, consistent=False, reference="none")
    '''))
    with pytest.raises(PluginError, match="operator 'bad'.*takes 2 arguments; a operator function takes 7"):
        load_registry([str(plugin)])


def test_sph_is_the_default_and_leaves_the_pairs_untouched(registry):
    ghosted, raw, pairs = operator_pairs(registry, op(registry, "sph"), **JIT30)
    assert pairs is raw
    config = RunConfig(scene="dam-break", scheme="sph-wb", n=60, h_ratio=1.5, **JIT30)
    assert config.resolve(registry).operator == "sph"
    default, explicit = _run(registry, **config.as_dict()), _run(registry, **dict(config.as_dict(), operator="sph"))
    assert np.array_equal(default.fields.h, explicit.fields.h) and np.array_equal(default.fields.q, explicit.fields.q)


def test_renormalise_true_is_operator_renormalised(registry):
    base = dict(scene="dam-break", scheme="sph-wb", n=60, h_ratio=1.5, **JIT30)
    by_flag = RunConfig(renormalise=True, **base).resolve(registry)
    by_name = RunConfig(operator="renormalised", **base).resolve(registry)
    assert (by_flag.operator, by_flag.renormalise) == (by_name.operator, by_name.renormalise) == ("renormalised", True)
    assert RunConfig(operator="consistent", **base).resolve(registry).renormalise is False
    a, b = _run(registry, renormalise=True, **base), _run(registry, operator="renormalised", **base)
    assert np.array_equal(a.fields.q, b.fields.q)


@pytest.mark.parametrize("values, message", [
    (dict(renormalise=True, operator="consistent"), "renormalise = true is operator = 'renormalised'"),
    (dict(renormalise=False, operator="renormalised"), "renormalise = false is set"),
    (dict(operator="nope"), "unknown operator 'nope'"),
])
def test_contradictory_or_unknown_operators_are_one_clear_error(registry, values, message):
    with pytest.raises((ConfigError, PluginError), match=message):
        RunConfig(scene="dam-break", scheme="sph-wb", n=50, **values).resolve(registry)


def test_operator_is_a_particle_key(registry):
    with pytest.raises(ConfigError, match="operator is set, but scheme 'hydrostatic-upwind' works on cells"):
        RunConfig(scene="dam-break", scheme="hydrostatic-upwind", n=50, operator="consistent").resolve(registry)


def test_an_operator_returning_the_wrong_shape_is_an_error(registry):
    ghosted, raw, _ = operator_pairs(registry, op(registry, "sph"))
    with pytest.raises(SwebenchError, match="one per pair"):
        apply_operator(lambda *args: (args[3][:-1], args[4]), raw, ghosted, periodic=False)


# -- the consistent operator's properties --------------------------------------------------------

@pytest.mark.parametrize("kernel", ["cubic-spline", "wendland-talk"])
@pytest.mark.parametrize("h_ratio", [1.0, 1.5, 2.0])
@pytest.mark.parametrize("jitter", [0.0, 0.1, 0.3])
def test_consistent_faces_are_antisymmetric_closed_consistent_and_positive(registry, kernel, h_ratio, jitter):
    layout = dict(n=200, kernel=kernel, h_ratio=h_ratio, layout="jittered" if jitter else "uniform",
                  jitter=jitter, seed=1)
    consistent = op(registry, "consistent")
    assert antisymmetry(registry, consistent, **layout).value <= 1e-15
    assert defect(registry, consistent, 0, **layout).value <= 1e-9
    assert defect(registry, consistent, 1, **layout).value <= 1e-9
    assert positivity(registry, consistent, **layout).value >= 0.0


def test_raw_sph_is_neither_closed_nor_consistent_on_jittered_particles(registry):
    # Measured: closure defect 0.19, consistency defect 0.18 (cubic spline, h = 1.5 dx, ±30 %).
    sph = op(registry, "sph")
    assert defect(registry, sph, 0, **JIT30).value > 0.1 and defect(registry, sph, 1, **JIT30).value > 0.1


def test_faces_keep_the_floor_where_they_can_and_are_dropped_only_at_h_equal_dx(registry):
    consistent = op(registry, "consistent")
    # h = 1.5 dx: every face stays at least 5 % of the SPH face (measured: 0.52).
    assert positivity(registry, consistent, **JIT30).value >= 0.05
    # h = dx on a jittered set: the nearest-neighbour faces (finite volumes) are the only closed
    # consistent ones, so the few second-neighbour faces are dropped (0), never negative.
    ghosted, raw, pairs = operator_pairs(registry, consistent, h_ratio=1.0, **JIT30)
    face = ghosted.volume[pairs.left] * pairs.c_left
    nearest = pairs.right - pairs.left == 1
    assert np.all(face[~nearest] == 0.0) and (~nearest).any()
    assert np.allclose(face[nearest], 0.5, rtol=0, atol=1e-12)


def test_mirror_and_periodic_image_pairs_get_one_face(registry):
    consistent = op(registry, "consistent")
    for scene_name in ("closed-bump", "flat-periodic"):
        scene = registry.get("scene", scene_name).obj
        result = _run(registry, scene=scene_name, scheme="sph-wb", n=60, h_ratio=1.5, steps=1, operator="consistent",
                      **JIT30)
        assert result.diagnostics["closure_defect"] < 1e-9, scene.name
    # At a wall the pairs (mirror of k, i) and (mirror of i, k) are one face seen twice.
    from swebench.engine.particles import build_pairs, faces, lattice, with_ghosts
    from swebench.engine.simulate import kernel_derivative

    scene = registry.get("scene", "closed-bump").obj
    k = registry.get("kernel", "cubic-spline").obj
    particles = lattice(scene, 60, **JIT30)
    h = 1.5 * particles.spacing
    ghosted = with_ghosts(particles, scene, k.support * h)
    raw = build_pairs(ghosted, kernel_derivative(k, h, 1, True), k.support * h)
    face = faces(ghosted, raw, periodic=False)
    assert face.max() + 1 < face.size  # some pairs share a face
    pairs = apply_operator(consistent, raw, ghosted, periodic=False)
    value = ghosted.volume[pairs.left] * pairs.c_left
    for f in np.unique(face):
        assert np.ptp(value[face == f]) <= 1e-15 * value[face == f].max()


def test_constraints_that_cannot_be_met_are_one_clear_error(registry, monkeypatch):
    from swebench.plugins import operators

    monkeypatch.setattr(operators, "TOLERANCE", -1.0)  # no residual is small enough
    with pytest.raises(ConfigError, match="operator consistent: closure and consistency cannot be met .*increase h_ratio"):
        run(RunConfig(scene="dam-break", scheme="sph-wb", n=50, h_ratio=1.5, operator="consistent"), registry)


# -- well-balanced on any cloud, conservation ---------------------------------------------------

@pytest.mark.parametrize("scene", ["lake-immersed", "lake-wavy"])
def test_consistent_operator_keeps_the_lake_at_rest_on_jittered_particles(registry, scene):
    q_max, surface = lake_deviation(registry, steps=1000, scene=scene, scheme="sph-wb", n=100, h_ratio=1.5,
                                    operator="consistent", **JIT30)
    assert q_max <= 1e-12 and surface <= 1e-12
    # The raw SPH operator amplifies round-off there (measured |q| 0.14 and 4.9 after 1000 steps).
    q_raw, _ = lake_deviation(registry, steps=1000, scene=scene, scheme="sph-wb", n=100, h_ratio=1.5, **JIT30)
    assert q_raw > 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["lake-immersed", "lake-wavy"])
def test_consistent_operator_keeps_the_lake_at_rest_for_ten_thousand_steps(registry, scene):
    q_max, surface = lake_deviation(registry, steps=10_000, scene=scene, scheme="sph-wb", n=100, h_ratio=1.5,
                                    operator="consistent", **JIT30)
    assert q_max <= 1e-12 and surface <= 1e-12


def test_closure_keeps_xbar_in_the_neighbour_range(registry):
    # Why raw SPH blows up at rest: without closure N_i = sum_j c_ij X_ij^2 keeps X_i^2 sum_j c_ij
    # while D_i = sum_j c_ij (X_ij - X_i) -> 0, so X-bar = N_i / (2 D_i) leaves the neighbours'
    # range by 10^3-10^4 and the source amplifies round-off; closed sums make N_i ~ 2 X_i D_i.
    config = dict(scene="lake-wavy", scheme="sph-wb", n=100, h_ratio=1.5, steps=1, **JIT30)
    raw = _run(registry, **config).diagnostics
    closed = _run(registry, operator="consistent", **config).diagnostics
    assert raw["xbar_max_excursion"] > 10.0
    assert closed["xbar_max_excursion"] < 1e-2


def test_consistent_operator_conserves_mass_in_a_closed_box(registry):
    result = _run(registry, scene="closed-bump", scheme="sph-wb", n=100, h_ratio=1.5, operator="consistent", **JIT30)
    f = result.fields
    h0, _, _ = registry.get("scene", "closed-bump").obj.initial_state(f.x)
    assert abs(np.sum(f.volume * f.h) - np.sum(f.volume * h0)) <= 1e-13 * np.sum(f.volume * h0)
    assert abs(result.metrics["mass_balance"]) <= 1e-13


# -- convergence and diagnostics ---------------------------------------------------------------

def test_consistent_operator_makes_the_dam_break_converge_on_jittered_particles(registry):
    # Measured L1(h): 0.0954, 0.0549, 0.0309 (EOC 0.80, 0.83); raw SPH 0.144, 0.137, 0.164.
    config = dict(scene="dam-break", scheme="sph-wb", h_ratio=1.5, **JIT30)
    errors = [_run(registry, n=n, operator="consistent", **config).metrics["l1_h"] for n in (100, 400)]
    assert np.log2(errors[0] / errors[1]) / 2 >= 0.78
    raw = [_run(registry, n=n, **config).metrics["l1_h"] for n in (100, 400)]
    assert np.log2(raw[0] / raw[1]) / 2 < 0.2


def test_consistent_operator_cures_the_first_moment_stall_on_lattices(registry):
    # Wendland at h = dx has first moment 15/16: L1(h) stalls near 0.065 with raw SPH.
    config = dict(scene="dam-break", scheme="sph-wb", kernel="wendland-talk", h_ratio=1.0)
    errors = [_run(registry, n=n, operator="consistent", **config).metrics["l1_h"] for n in (100, 400)]
    assert np.log2(errors[0] / errors[1]) / 2 >= 0.78


def test_every_particle_run_reports_the_operator_defects(registry):
    row = _run(registry, scene="dam-break", scheme="sph-wb", n=60, h_ratio=1.5, steps=2, **JIT30).row()
    ghosted, _, pairs = operator_pairs(registry, op(registry, "sph"), n=60, **JIT30)
    real = np.zeros(ghosted.x.size, dtype=bool)
    real[ghosted.real] = True
    expected = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)
    assert (row["diag_closure_defect"], row["diag_consistency_defect"]) == expected
    assert row["diag_closure_defect"] > 0.1
    cells = _run(registry, scene="dam-break", scheme="hydrostatic-upwind", n=60, steps=2).row()
    assert "diag_closure_defect" not in cells


def test_the_battery_fails_an_operator_that_breaks_its_declared_closure(tmp_path):
    plugin = tmp_path / "fakeop.py"
    plugin.write_text(textwrap.dedent('''
        import swebench
        def raw(positions, volume, geometry, c_left, c_right, constrained, face):
            """The SPH coefficients, falsely declared closed."""
            return c_left, c_right
        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_operator("fake-closed", raw, conservative=True, closed=True, consistent=False,
                                  reference="none")
    '''))
    report = check(load_registry([str(plugin)]), "operator", "fake-closed")
    assert not report.ok
    assert {c.name for c in report.failed} >= {"closure[jittered 30 %]"}


# -- the fast build (issue #12, item 4) ----------------------------------------------------------

def _faces_by_unique_columns(ghosted, pairs, periodic):
    """The former numbering of faces, np.unique(axis=1) on stacked (a, b[, side]) columns."""
    identity = np.arange(ghosted.x.size)
    identity[ghosted.ghost] = ghosted.mirror
    a, b = identity[pairs.left], identity[pairs.right]
    if periodic:
        key = np.stack((a, b))
    else:
        ghost_side = np.full(ghosted.x.size, -1)
        ghost_side[ghosted.ghost] = ghosted.side
        side = np.maximum(ghost_side[pairs.left], ghost_side[pairs.right])
        key = np.stack((np.minimum(a, b), np.maximum(a, b), side))
    return np.unique(key, axis=1, return_inverse=True)[1].ravel()


@pytest.mark.parametrize("periodic", [False, True])
def test_integer_face_keys_number_the_faces_as_the_stacked_columns_did(registry, periodic):
    from swebench.engine.particles import faces

    ghosted, raw, _ = operator_pairs(registry, op(registry, "sph"), n=300, **JIT30)
    assert np.array_equal(faces(ghosted, raw, periodic), _faces_by_unique_columns(ghosted, raw, periodic))


@pytest.mark.parametrize("layout", [dict(layout="jittered", jitter=0.1, seed=1), JIT30], ids=["10%", "30%"])
def test_banded_cholesky_and_sparse_lu_give_the_same_faces(registry, monkeypatch, layout):
    # The banded solve (1D normal matrix, half-bandwidth 7 at h = 1.5 dx) against the sparse
    # LU of before. Not to 1e-12: M M^T has eigenvalues down to 1e-16 of the largest, and
    # refinement stops where the residual stalls, so round-off moves the faces by ~1e-10
    # (measured 1.6e-10 at N = 200; 1e-3 at N = 2000, ±30 %, between any two formulations).
    from swebench.plugins import operators

    consistent = op(registry, "consistent")
    ghosted, _, banded = operator_pairs(registry, consistent, n=200, **layout)
    monkeypatch.setattr(operators, "MAX_BAND", -1)  # every system to the sparse LU
    _, _, general = operator_pairs(registry, consistent, n=200, **layout)
    gap = np.abs(banded.c_left - general.c_left).max() / np.abs(general.c_left).max()
    assert 0.0 < gap <= 1e-8
    real = np.zeros(ghosted.x.size, dtype=bool)
    real[ghosted.real] = True
    for pairs in (banded, general):
        assert max(operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)) <= 1e-9


@pytest.mark.parametrize("kernel, n", [("quintic-spline", 200), ("gaussian", 800)])
def test_wide_kernels_at_h_equal_dx_on_30_percent_jitter_get_a_consistent_operator(registry, kernel, n):
    # Support 3 dx: the quintic spline's first solve stops at residual 1.1e-9 with faces at
    # the support's edge at -1.5e8 c0 (clipping them cures it); the Gaussian's at 1.3e-9 with
    # every face positive (refinement under the 1e-14 shift stalls; RETRY_SHIFT converges).
    layout = dict(n=n, kernel=kernel, h_ratio=1.0, **JIT30)
    consistent = op(registry, "consistent")
    assert defect(registry, consistent, 0, **layout).value <= 1e-9
    assert defect(registry, consistent, 1, **layout).value <= 1e-9
    assert positivity(registry, consistent, **layout).value >= 0.0


# -- studies with the operator as a swept key (issue #12, item 5) --------------------------------

def test_the_talks_table_and_the_stability_map_tell_operators_apart(registry):
    import pandas as pd

    from swebench.analysis import stability
    from swebench.analysis.tables import paper_table

    base = dict(scene="goutal-tf", scheme="sph-wb", flux="hll", kernel="cubic-spline", h_ratio=1.5, n=200,
                l2dx_q=0.02, status="ok")
    runs = pd.DataFrame([dict(base, operator=name, layout=layout, jitter=jitter, l2_q=0.08, linf_q=0.03)
                         for name in ("sph", "consistent") for layout, jitter in (("uniform", 0.0), ("jittered", 0.3))])
    table = paper_table(runs)
    assert len(table) == 4 and {"operator", "layout", "jitter"} <= set(table.columns)  # equal errors, four rows
    assert sorted(table["operator"]) == ["consistent", "consistent", "sph", "sph"]
    names = {stability.stability_of(RunConfig(scene="lake-immersed", scheme="sph-wb", n=20, steps=1, h_ratio=1.5,
                                              operator=name, **JIT30), registry)["combination"]
             for name in ("sph", "consistent")}
    assert len(names) == 2 and any("operator=consistent" in name for name in names)
