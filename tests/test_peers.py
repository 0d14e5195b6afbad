"""The PyClaw peer schemes (plugins/peers.py, swebench/engine/pyclaw_peer.py).

The first tests always run: the schemes are registered and listed, a run without Clawpack
fails with one message, ``order`` and ``limiter`` are checked, the paper table keeps the
peer's rows. The tests marked ``pyclaw`` run PyClaw and are skipped without Clawpack
(``pip install -e ".[test,pyclaw]"``, then ``python -m pytest -m pyclaw tests/test_peers.py``).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from swebench.analysis.tables import paper_table
from swebench.cli.main import main
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.core.registry import load_registry
from swebench.engine.pyclaw_peer import import_pyclaw
from swebench.kit.checks import SKIPPED, check
from swebench.runner.formats import to_markdown
from swebench.runner.run import run

PEERS = ("pyclaw-fwave", "pyclaw-augmented")
REGISTRY = load_registry()


def pyclaw():
    """clawpack.pyclaw, imported as the peers import it (its log file kept out of the working
    folder); skips the test when Clawpack is not importable."""
    pytest.importorskip("clawpack", reason="Clawpack is not installed (extra [pyclaw])")
    try:
        return import_pyclaw()[0]
    except ConfigError as exc:
        pytest.skip(str(exc))


def peer_run(**config):
    pyclaw()
    return run(RunConfig(**config), REGISTRY)


# -- always run -----------------------------------------------------------------------------

def test_swebench_plugins_lists_the_peer_schemes():
    out = subprocess.run([sys.executable, "-m", "swebench", "plugins", "--kind", "scheme"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for name in PEERS:
        assert name in out.stdout
        assert REGISTRY.get("scheme", name).properties["discretisation"] == "cells"


@pytest.fixture
def no_clawpack(monkeypatch):
    """Clawpack made unimportable, as on a machine without the extra."""
    for module in [m for m in sys.modules if m == "clawpack" or m.startswith("clawpack.")]:
        monkeypatch.delitem(sys.modules, module)
    monkeypatch.setitem(sys.modules, "clawpack", None)


@pytest.mark.parametrize("scheme", PEERS)
def test_a_run_without_clawpack_says_how_to_install_it(no_clawpack, scheme):
    with pytest.raises(ConfigError, match=r'^PyClaw is not installed: pip install "shallowbench\[pyclaw\]"'):
        run(RunConfig(scene="goutal-sf", scheme=scheme, n=20), REGISTRY)


def test_the_cli_prints_the_missing_clawpack_as_one_line(no_clawpack, capsys, tmp_path):
    study = tmp_path / "peer.toml"
    study.write_text('name = "peer"\n[[sweep]]\nscene = "goutal-sf"\nscheme = "pyclaw-fwave"\nn = 20\n')
    assert main(["run", str(study), "--no-store", "-q", "--executor", "serial", "-o", str(tmp_path / "out.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swebench: error: ") and "PyClaw is not installed" in err and "\n" not in err


def test_without_clawpack_the_peers_register_and_their_battery_skips(no_clawpack):
    registry = load_registry()
    assert not registry.broken
    for name in PEERS:
        entry = registry.get("scheme", name)
        assert entry.properties["available"] is False
        report = check(registry, "scheme", name)
        assert report.checks and all(c.outcome == SKIPPED for c in report.checks), report.format()
        assert "needs the optional package 'clawpack'" in report.format()


@pytest.mark.parametrize("key, value, allowed", [
    ("order", 3, "1 or 2"), ("order", 1.0, "1 or 2"), ("order", True, "1 or 2"),
    ("limiter", "van-leer", "one of minmod, superbee, vanleer, mc"), ("limiter", 2, "one of minmod, superbee, vanleer, mc"),
])
def test_order_and_limiter_are_checked(key, value, allowed):
    with pytest.raises(ConfigError, match=f"{key} = .* is invalid; {key} must be {allowed}"):
        RunConfig.from_dict({"scene": "goutal-sf", "scheme": "pyclaw-fwave", "n": 20, key: value})


def test_the_peers_resolve_order_and_limiter():
    first = RunConfig(scene="goutal-sf", scheme="pyclaw-fwave", n=20).resolve(REGISTRY)
    assert (first.order, first.limiter, first.flux, first.source) == (1, None, None, None)
    second = RunConfig(scene="goutal-sf", scheme="pyclaw-augmented", n=20, order=2).resolve(REGISTRY)
    assert (second.order, second.limiter) == (2, "mc")
    minmod = RunConfig(scene="goutal-sf", scheme="pyclaw-fwave", n=20, order=2, limiter="minmod").resolve(REGISTRY)
    assert minmod.limiter == "minmod"


@pytest.mark.parametrize("config, message", [
    ({"scheme": "hydrostatic-upwind", "order": 2}, "order is set, but scheme 'hydrostatic-upwind' takes no order"),
    ({"scheme": "sph-wb", "limiter": "mc"}, "limiter is set, but scheme 'sph-wb' takes no limiter"),
    ({"scheme": "pyclaw-fwave", "limiter": "mc"}, "limiter = 'mc' is set with order = 1"),
    ({"scheme": "pyclaw-fwave", "order": 1, "limiter": "minmod"}, "a limiter applies to order 2 only"),
    ({"scheme": "pyclaw-fwave", "flux": "hll"}, "flux is set, but scheme 'pyclaw-fwave' takes no flux \\(it takes: none\\)"),
    ({"scheme": "pyclaw-augmented", "source": "berthon-foucher"}, "takes no source"),
    ({"scheme": "pyclaw-fwave", "kernel": "cubic-spline"}, "works on cells, not particles"),
])
def test_keys_a_scheme_does_not_take_are_refused(config, message):
    with pytest.raises(ConfigError, match=message):
        RunConfig(scene="goutal-sf", n=20, **config).resolve(REGISTRY)


def test_the_paper_table_keeps_peer_rows_with_empty_paper_columns():
    df = pd.DataFrame([
        {"scene": "goutal-sf", "scheme": "sph-wb", "label": None, "n": 200, "l2_q": 0.1, "linf_q": 0.03,
         "l2dx_q": 0.01, "status": "ok"},
        {"scene": "goutal-sf", "scheme": "pyclaw-fwave", "label": None, "order": 1, "n": 200, "l2_q": 1e-12,
         "linf_q": 1e-13, "l2dx_q": 1e-13, "status": "ok"},
        {"scene": "goutal-sf", "scheme": "pyclaw-fwave", "label": None, "order": 2, "limiter": "mc", "n": 200,
         "l2_q": 2e-12, "linf_q": 2e-13, "l2dx_q": 2e-13, "status": "ok"},
    ])
    table = paper_table(df)
    assert list(table.scheme) == ["sph-wb", "pyclaw-fwave", "pyclaw-fwave order 2 mc"]
    assert table.paper_l2.iloc[1:].isna().all() and table.l2.iloc[1] == 1e-12
    header, _, _, peer_line, _ = to_markdown(table).splitlines()
    cells = dict(zip((c.strip() for c in header.split("|")), (c.strip() for c in peer_line.split("|"))))
    assert cells["scheme"] == "pyclaw-fwave" and cells["l2"] == "1.00E-12"
    assert cells["paper_l2"] == cells["paper_linf"] == cells["dev_l2"] == cells["dev_linf"] == ""


# -- with Clawpack ------------------------------------------------------------------------------

@pytest.mark.pyclaw
def test_subcritical_bump_first_order_fwave_keeps_the_discharge():
    # The measurement: N = 200, t = 600 s, CFL 0.45, first-order f-wave.
    result = peer_run(scene="goutal-sf", scheme="pyclaw-fwave", n=200)
    assert result.ok, result.reason
    assert result.t_reached == pytest.approx(600.0, rel=1e-12)
    assert np.abs(result.q - 4.42).max() < 1e-10
    assert result.metrics["l1_h"] == pytest.approx(1.56e-5, rel=0.02)
    cost = result.cost
    assert cost["steps"] > 1000 and cost["wall_loop"] > 0 and cost["cpu_loop"] > 0
    assert cost["wall_total"] >= cost["wall_loop"]
    assert cost["ns_per_particle_step"] == pytest.approx(1e9 * cost["wall_loop"] / (200 * cost["steps"]))
    assert math.isnan(result.metrics["mass_balance"])  # open domain: boundary fluxes are not known


@pytest.mark.pyclaw
@pytest.mark.slow
def test_second_order_mc_converges_at_second_order_on_the_subcritical_bump():
    # Measured: L1(h) = 5.739e-5 (N = 100), 4.066e-6 (N = 400): EOC 1.91. At this steady
    # state every f-wave vanishes, so order 1 reaches the same fields (to 1e-13) and EOC.
    errors = [peer_run(scene="goutal-sf", scheme="pyclaw-fwave", n=n, order=2).metrics["l1_h"] for n in (100, 400)]
    eoc = math.log(errors[0] / errors[1]) / math.log(4)
    assert eoc >= 1.8, errors
    assert errors == pytest.approx([5.739e-5, 4.066e-6], rel=0.01)


@pytest.mark.pyclaw
@pytest.mark.parametrize("scheme", PEERS)
def test_order_two_is_more_accurate_on_a_dam_break(scheme):
    # Measured at N = 100: L1(h) 0.063 -> 0.019 (f-wave), 0.068 -> 0.024 (augmented).
    first, second = (peer_run(scene="dam-break", scheme=scheme, n=100, order=order).metrics["l1_h"]
                     for order in (1, 2))
    assert second < first / 2.5, (first, second)


@pytest.mark.pyclaw
@pytest.mark.parametrize("scheme", PEERS)
@pytest.mark.parametrize("order", [1, 2])
def test_the_immersed_lake_stays_at_rest(scheme, order):
    result = peer_run(scene="lake-immersed", scheme=scheme, n=80, order=order, steps=200)
    assert result.ok, result.reason
    assert np.abs(result.q).max() < 1e-12
    assert np.abs(result.h + result.z - 0.5).max() < 1e-12
    assert abs(result.metrics["mass_balance"]) < 1e-13  # a closed box


@pytest.mark.pyclaw
@pytest.mark.parametrize("scheme", PEERS)
def test_the_stoker_dam_break_converges(scheme):
    errors = [peer_run(scene="dam-break", scheme=scheme, n=n).metrics["l1_h"] for n in (100, 400)]
    assert errors[0] < 0.15 and errors[1] < errors[0] / 2.0, errors


@pytest.mark.pyclaw
def test_too_many_steps_is_a_failed_run_with_its_reason():
    result = peer_run(scene="goutal-sf", scheme="pyclaw-fwave", n=50, max_steps=10)
    assert result.status == "failed" and result.reason == "maximum number of steps reached"
    assert result.cost["steps"] == 10 and result.t_reached < 600.0 and result.fail_time == result.t_reached


@pytest.mark.pyclaw
def test_a_fixed_number_of_steps_is_a_finished_run():
    result = peer_run(scene="dam-break", scheme="pyclaw-augmented", n=50, steps=20)
    assert result.ok and result.cost["steps"] == 20 and 0 < result.t_reached < 0.05


@pytest.mark.pyclaw
def test_the_fwave_solver_fails_on_a_dry_bed_and_says_why():
    # Its Roe average (sqrt(hl) ul + sqrt(hr) ur) / (sqrt(hl) + sqrt(hr)) is 0/0 between two
    # dry cells: a NaN at the first step, reported as a failed run, not a silent result.
    result = peer_run(scene="ritter", scheme="pyclaw-fwave", n=100)
    assert result.status == "failed" and result.reason == "non-finite value (NaN or inf)"
    assert result.fail_time == 0.0 and result.fail_x is not None


@pytest.mark.pyclaw
def test_the_augmented_solver_runs_wet_dry_scenes():
    lake = peer_run(scene="lake-emerged", scheme="pyclaw-augmented", n=80, steps=200)
    assert lake.ok and np.abs(lake.q).max() < 1e-12 and abs(lake.metrics["mass_balance"]) < 1e-13
    ritter = peer_run(scene="ritter", scheme="pyclaw-augmented", n=200, order=2)
    assert ritter.ok and ritter.metrics["l1_h"] < 0.01, ritter.metrics


@pytest.mark.pyclaw
def test_the_solvers_warnings_are_counted_and_kept_off_stdout(tmp_path):
    # In a fresh process: gfortran buffers its output and would print it at exit, into a
    # command's CSV on stdout.
    pyclaw()
    code = ("from swebench.core.config import RunConfig; from swebench.core.registry import load_registry; "
            "from swebench.runner.run import run; "
            "r = run(RunConfig(scene='ritter', scheme='pyclaw-augmented', n=200, order=2), load_registry()); "
            "print('warnings', r.diagnostics['negative_inputs'])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["warnings", "60"]  # measured: 60 depths set to zero


@pytest.mark.pyclaw
@pytest.mark.parametrize("h_edge, q_edge, ghost_h", [(0.5, 0.5, 0.66), (0.1, 1.0, 0.1)])
def test_the_outflow_ghost_cells_follow_the_engines_rule(h_edge, q_edge, ghost_h):
    # Subcritical (Fr = 0.45): the prescribed depth; supercritical (Fr = 10): extrapolated.
    from swebench.core.scene import Boundary
    from swebench.engine.pyclaw_peer import NUM_GHOST, _boundary

    pyclaw_module = pyclaw()
    scene = REGISTRY.get("scene", "goutal-tf").obj
    kind, outflow = _boundary(pyclaw_module, Boundary("outflow", depth=0.66), "upper", scene, 1e-10)
    assert kind == pyclaw_module.BC.custom
    qbc = np.zeros((2, 5 + 2 * NUM_GHOST))
    qbc[:, -NUM_GHOST - 1] = h_edge, q_edge
    outflow(None, None, 0.0, qbc, None, NUM_GHOST)
    assert np.all(qbc[0, -NUM_GHOST:] == ghost_h) and np.all(qbc[1, -NUM_GHOST:] == q_edge)
    _, inflow = _boundary(pyclaw_module, Boundary("inflow", discharge=1.53), "lower", scene, 1e-10)
    qbc[:, NUM_GHOST] = 0.4, 0.2
    inflow(None, None, 0.0, qbc, None, NUM_GHOST)
    assert np.all(qbc[0, :NUM_GHOST] == 0.4) and np.all(qbc[1, :NUM_GHOST] == 1.53)


@pytest.mark.pyclaw
def test_importing_pyclaw_leaves_no_log_in_the_working_folder(tmp_path):
    pyclaw()
    out = subprocess.run([sys.executable, "-c", "from swebench.engine.pyclaw_peer import import_pyclaw; import_pyclaw()"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.pyclaw
def test_bench_times_the_peer_scheme_beside_ours():
    from swebench.analysis.bench import peer_comparison

    pyclaw()
    rows = peer_comparison(REGISTRY, n=40)
    assert [r["scheme"] for r in rows] == ["pyclaw-fwave", "hydrostatic-upwind", "sph-wb"]
    direct = run(RunConfig(scene="goutal-tf", scheme="pyclaw-fwave", n=40), REGISTRY)
    assert rows[0]["steps"] == direct.cost["steps"] and rows[0]["cpu_s"] > 0
    assert all(r["speedup_over_peer"] > 0 for r in rows[1:])


@pytest.mark.pyclaw
def test_a_boundary_kind_the_peers_do_not_implement_is_refused_with_one_message():
    from types import SimpleNamespace

    from swebench.engine.pyclaw_peer import _boundary

    pyclaw_module = pyclaw()
    scene = REGISTRY.get("scene", "goutal-tf").obj
    with pytest.raises(ConfigError, match="the lower boundary is 'tidal', which the PyClaw peers do not implement; "
                                          "they take inflow, outflow, wall, transmissive, periodic"):
        _boundary(pyclaw_module, SimpleNamespace(kind="tidal"), "lower", scene, 1e-10)


@pytest.mark.pyclaw
@pytest.mark.parametrize("scene", ["flat-periodic", "closed-bump"])
def test_closed_and_periodic_domains_keep_their_mass(scene):
    result = peer_run(scene=scene, scheme="pyclaw-fwave", n=100, order=2)
    assert result.ok and abs(result.metrics["mass_balance"]) < 1e-13
