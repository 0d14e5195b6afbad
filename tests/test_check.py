"""The plugin authoring kit: the conformance battery (``swebench check``), its pytest plugin,
and a third-party flux used end to end, as a file and as an installed package."""

from __future__ import annotations

import argparse
import csv
import importlib
import importlib.metadata
import importlib.util
import os
import re
import subprocess
import sys
import textwrap

import pytest

from swebench.kit import checks
from swebench.kit.checks import FAILED, NOT_DECLARED, PASSED, SKIPPED, check, cmd_check
from swebench.core.registry import KINDS, load_registry
from swebench.kit.testing import assert_conforms

BUILTIN = load_registry()
# A peer scheme whose optional package is missing skips its battery (tests/test_peers.py).
BUILTINS = [(kind, e.name) for kind in KINDS for e in BUILTIN.entries(kind)
            if e.origin.startswith("shallowbench ") and e.properties.get("available", True)]


def check_args(kind, name, plugins=()):
    return argparse.Namespace(kind=kind, name=name, plugin=[str(p) for p in plugins])


def swebench(*args, cwd):
    return subprocess.run([sys.executable, "-m", "swebench", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


# -- (a) every built-in plugin passes its battery ------------------------------------------------

# A flux's battery compiles a loop for every source, average and scheme it is paired with
# (about 20 s from an empty cache). The default suite runs that battery on third-party fluxes
# (tests/test_readme.py's example, the installed package below), and test_fluxes.py /
# test_well_balanced.py check every built-in flux's contracts and lake at rest; the built-in
# fluxes' whole batteries run with -m slow.
FULL_BATTERY_FLUXES = ()
# The f-wave schemes' batteries: the cells' Bernoulli one in the default suite (the others
# share its pair term; tests/test_fwave_particles.py runs the particle loops), all with -m slow.
SLOW_SCHEMES = ("fwave", "sph-fwave", "sph-fwave-bernoulli")
# Batteries whose loops other default tests compile and run (tests/test_integrators.py,
# tests/test_well_balanced.py): whole, with -m slow only (the 5-minute budget of the suite).
SLOW_BATTERIES = (("integrator", "ssp-rk2"), ("integrator", "ssp-rk3"), ("average", "centred"),
                  ("average", "pointwise"), ("source", "pointwise-fv"), ("source", "pointwise-sph"),
                  ("source", "naive-sph"))
BATTERY_CASES = [pytest.param(kind, name, id=f"{kind}-{name}",
                              marks=[pytest.mark.slow] if (kind == "flux" and name not in FULL_BATTERY_FLUXES)
                              or (kind == "scheme" and name in SLOW_SCHEMES)
                              or (kind, name) in SLOW_BATTERIES else [])
                 for kind, name in BUILTINS]


@pytest.mark.parametrize("kind, name", BATTERY_CASES)
def test_every_builtin_passes_the_battery(kind, name):
    report = check(BUILTIN, kind, name)
    assert report.ok, report.format()
    assert report.checks and all(c.outcome in (PASSED, NOT_DECLARED) for c in report.checks), report.format()


def test_report_prints_a_table_with_every_check():
    report = check(BUILTIN, "kernel", "cubic-spline")
    text = report.format()
    assert text.splitlines()[0].startswith("kernel cubic-spline, from shallowbench (entry point")
    assert re.search(r"^check\s+result\s+measured\s+tolerance$", text, re.M)
    for c in report.checks:
        assert re.search(rf"^{re.escape(c.name)}\s+{c.outcome}\s+\S", text, re.M), c.name
    assert text.rstrip().endswith("all declared properties hold")


@pytest.mark.slow  # two whole batteries (Roe's flux, the naive source): 30 s from an empty cache
def test_an_undeclared_property_is_a_measurement_not_a_failure():
    # Roe's flux is not declared positive and is not: its positivity checks are reported with
    # the measured value. The naive SPH source is not declared conservative, and is not on
    # jittered particles.
    roe = check(BUILTIN, "flux", "roe")
    step = roe["positivity-one-step"]
    assert step.outcome == NOT_DECLARED and not step.declared and step.measured < -1e-14
    naive = check(BUILTIN, "source", "naive-sph")
    momentum = naive["momentum[raised-periodic, sph-wb, jittered]"]
    assert momentum.outcome == NOT_DECLARED and momentum.measured > 1e-3
    assert roe.ok and naive.ok
    assert cmd_check(check_args("flux", "roe")) == 0


# -- (b) broken plugins fail, and the report names what failed --------------------------------------

BROKEN = '''
    import math
    import swebench
    from swebench.plugins.fluxes import flux_hll, flux_roe
    from swebench.plugins.sources import naive_sph


    def lopsided(h_l, q_l, h_r, q_r, g):
        """Rusanov with the left state's speed only: consistent, but not mirror-symmetric."""
        u_l = q_l / h_l if h_l > 1e-12 else 0.0
        u_r = q_r / h_r if h_r > 1e-12 else 0.0
        a = abs(u_l) + math.sqrt(g * max(h_l, 0.0))
        f_l, f_r = q_l * u_l + 0.5 * g * h_l * h_l, q_r * u_r + 0.5 * g * h_r * h_r
        return 0.5 * (q_l + q_r) - 0.5 * a * (h_r - h_l), 0.5 * (f_l + f_r) - 0.5 * a * (q_r - q_l)


    def inconsistent(h_l, q_l, h_r, q_r, g):
        """HLL with the pressure term 1 % too large."""
        f_h, f_q = flux_hll(h_l, q_l, h_r, q_r, g)
        return f_h, f_q + 0.005 * g * 0.5 * (h_l * h_l + h_r * h_r)


    @swebench.hookimpl
    def swebench_register(registry):
        registry.add_flux("lopsided", lopsided, positive=False, reference="a test fixture")
        registry.add_flux("inconsistent", inconsistent, positive=False, reference="a test fixture")
        # The built-in functions, claiming what they do not have.
        registry.add_flux("roe-claims-positive", flux_roe, positive=True, reference="a test fixture")
        registry.add_source("naive-claims-conservative", naive_sph, discretisation="particles",
                            variables="HX", well_balanced=True, conservative=True, reference="a test fixture")
'''


@pytest.fixture(scope="module")
def broken_plugin(tmp_path_factory):
    path = tmp_path_factory.mktemp("broken") / "broken_plugins.py"
    path.write_text(textwrap.dedent(BROKEN))
    return path


@pytest.mark.parametrize("kind, name, failed", [
    ("flux", "lopsided", ["mirror-symmetry", "dry-states", "rotational-invariance"]),  # both dry: (q_l + q_r)/2 != 0
    ("flux", "inconsistent", ["consistency", "sonic-consistency"]),
    ("flux", "roe-claims-positive", ["positivity-one-step", "positivity-near-dry"]),
    ("source", "naive-claims-conservative", ["momentum[raised-periodic, sph-wb, jittered]"]),
])
def test_a_broken_plugin_fails_and_the_report_names_the_check(broken_plugin, capsys, kind, name, failed):
    assert cmd_check(check_args(kind, name, [broken_plugin])) == 1
    out = capsys.readouterr().out
    assert out.startswith(f"{kind} {name}, from file ") and "broken_plugins.py" in out
    for check_name in failed:
        assert re.search(rf"^{re.escape(check_name)}\s+failed\s", out, re.M), out
    assert f"FAILED: {', '.join(failed)}" in out


def test_a_failed_flux_contract_skips_the_engine_runs(broken_plugin):
    report = check(load_registry([str(broken_plugin)]), "flux", "lopsided")
    assert [c.name for c in report.failed] == ["mirror-symmetry", "dry-states", "rotational-invariance"]
    engine = [c for c in report.checks if c.name.startswith(("mass[", "lake-at-rest[", "stoker["))]
    assert engine and all(c.outcome == SKIPPED for c in engine)


def test_an_unknown_name_is_a_plugin_error():
    from swebench.core.errors import PluginError

    with pytest.raises(PluginError, match="unknown flux 'hlll'.*Did you mean 'hll'"):
        cmd_check(check_args("flux", "hlll"))


def test_a_check_that_raises_fails_with_the_exception_named():
    def raising(h_l, q_l, h_r, q_r, g):
        raise ZeroDivisionError("on purpose")

    measure = checks._evaluate(checks.Item("consistency", True, lambda: checks.flux_consistency(raising)))
    assert measure.outcome == FAILED and "ZeroDivisionError: on purpose" in measure.detail


# -- the pytest plugin ------------------------------------------------------------------------------

def test_assert_conforms_passes_a_good_plugin_and_names_a_failure(broken_plugin):
    assert assert_conforms("kernel", "gaussian").ok
    with pytest.raises(AssertionError, match=r"(?s)flux 'lopsided' does not conform.*FAILED: mirror-symmetry, dry-states, rotational-invariance"):
        assert_conforms("flux", "lopsided", plugins=[str(broken_plugin)])


def test_the_fixture_is_registered_through_the_pytest11_entry_point(swebench_check):
    assert swebench_check is assert_conforms
    assert any(ep.value == "swebench.kit.testing" for ep in importlib.metadata.entry_points(group="pytest11"))


# -- (c) and (d): a third-party flux end to end -------------------------------------------------------

MYFLUX = '''
    import math
    import swebench


    def flux_rusanov_copy(h_l, q_l, h_r, q_r, g):
        """Local Lax-Friedrichs flux; a side with h <= 1e-12 is dry (u = q = 0). Rusanov (1961)."""
        q_l = q_l if h_l > 1e-12 else 0.0
        q_r = q_r if h_r > 1e-12 else 0.0
        u_l = q_l / h_l if h_l > 1e-12 else 0.0
        u_r = q_r / h_r if h_r > 1e-12 else 0.0
        a = max(abs(u_l) + math.sqrt(g * h_l), abs(u_r) + math.sqrt(g * h_r))
        f_l, f_r = q_l * u_l + 0.5 * g * h_l * h_l, q_r * u_r + 0.5 * g * h_r * h_r
        return 0.5 * (q_l + q_r) - 0.5 * a * (h_r - h_l), 0.5 * (f_l + f_r) - 0.5 * a * (q_r - q_l)


    @swebench.hookimpl
    def swebench_register(registry):
        registry.add_flux("my-rusanov", flux_rusanov_copy, positive=True, reference="Rusanov (1961)")
'''

STUDY = '''
    name = "with_my_flux"
    [defaults]
    scene = "dam-break"
    flux = "my-rusanov"
    n = 100
    [[sweep]]
    scheme = ["sph-wb", "hydrostatic-upwind"]
'''

DIST = "swebench-e2e-myflux"
MODULE = "swebench_e2e_myflux"  # a name nothing else in the environment uses


def assert_study_ran(tmp_path, proc):
    assert proc.returncode == 0, proc.stderr
    with open(tmp_path / "out.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["scheme"] for r in rows) == ["hydrostatic-upwind", "sph-wb"]
    for row in rows:
        assert row["status"] == "ok" and row["flux"] == "my-rusanov", row
        assert float(row["l1_h"]) < 0.15  # Rusanov on the talk's dam break, N = 100: ~0.12


def test_a_flux_in_one_file_runs_in_a_study(tmp_path):
    (tmp_path / "myflux.py").write_text(textwrap.dedent(MYFLUX))
    (tmp_path / "study.toml").write_text(textwrap.dedent(STUDY))
    proc = swebench("run", "study.toml", "--plugin", "myflux.py", "-o", "out.csv", "-j", "1", cwd=tmp_path)
    assert_study_ran(tmp_path, proc)


def _pip(*args):
    return subprocess.run([sys.executable, "-m", "pip", *args, "--quiet", "--disable-pip-version-check"],
                          capture_output=True, text=True, timeout=300)


def _can_build_without_isolation() -> bool:
    # setuptools builds wheels itself from 70.1 on; before, it needs the `wheel` package
    # (a fresh Python 3.11 venv has setuptools 65 and no wheel).
    try:
        import setuptools
    except ImportError:
        return False
    version = tuple(int(p) for p in re.findall(r"\d+", setuptools.__version__)[:2])
    return version >= (70, 1) or importlib.util.find_spec("wheel") is not None


@pytest.fixture
def installed_package(tmp_path, monkeypatch):
    """A tiny package with the flux and an entry point, pip-installed into a folder of its own
    that this process and its subprocesses put first on their path (the test environment's
    site-packages is left alone, so that tests running beside this one see no extra plugin)."""
    package = tmp_path / "pkg"
    package.mkdir()
    (package / f"{MODULE}.py").write_text(textwrap.dedent(MYFLUX))
    (package / "pyproject.toml").write_text(textwrap.dedent(f'''
        [build-system]
        requires = ["setuptools>=61"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "{DIST}"
        version = "0.1"

        [project.entry-points."swebench.plugins"]
        myflux = "{MODULE}"

        [tool.setuptools]
        py-modules = ["{MODULE}"]
    '''))
    site = tmp_path / "site"
    isolation = ["--no-build-isolation"] if _can_build_without_isolation() else []
    proc = _pip("install", "--no-deps", "--target", str(site), *isolation, str(package))
    assert proc.returncode == 0, proc.stderr
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])))
    importlib.invalidate_caches()
    try:
        yield package
    finally:
        sys.modules.pop(MODULE, None)
        importlib.invalidate_caches()


def _cli_has_check() -> bool:
    from swebench.cli.main import build_parser

    try:
        build_parser().parse_args(["check", "flux", "hll"])
    except SystemExit:
        return False
    return True


def test_an_installed_package_registers_checks_and_runs(installed_package, tmp_path, capsys):
    entry = load_registry().get("flux", "my-rusanov")
    normalised = re.sub(r"[-_.]+", "-", entry.origin.lower())
    assert normalised.startswith(f"{DIST} (entry point myflux = {MODULE.replace('_', '-')})"), entry.origin

    if _cli_has_check():
        proc = swebench("check", "flux", "my-rusanov", cwd=tmp_path)
        status, out = proc.returncode, proc.stdout + proc.stderr
    else:  # until `check` is wired into the command line, the same function in-process
        status = cmd_check(check_args("flux", "my-rusanov"))
        out = capsys.readouterr().out
    assert status == 0, out
    assert "all declared properties hold" in out and f"from {entry.origin}" in out

    (tmp_path / "study.toml").write_text(textwrap.dedent(STUDY))
    proc = swebench("run", "study.toml", "-o", "out.csv", "-j", "1", cwd=tmp_path)
    assert_study_ran(tmp_path, proc)

    # The package tests itself in one line, with the installed pytest plugin.
    (tmp_path / "test_myflux.py").write_text(textwrap.dedent('''
        from swebench.kit.testing import assert_conforms

        def test_myflux():
            assert_conforms("flux", "my-rusanov")

        def test_myflux_with_the_fixture(swebench_check):
            swebench_check("flux", "my-rusanov")
    '''))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_myflux.py"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 passed" in proc.stdout


def test_pair_average_range_catches_an_average_outside_its_pair():
    from swebench.kit.checks import pair_average_range

    assert pair_average_range(lambda f_h, x_l, H_l, x_r, H_r: (x_l if f_h > 0 else x_r, H_l if f_h > 0 else H_r)).ok
    extrapolating = pair_average_range(lambda f_h, x_l, H_l, x_r, H_r: (1.5 * x_l - 0.5 * x_r, H_l))
    assert not extrapolating.ok and "X = (" in extrapolating.detail


# -- progress ----------------------------------------------------------------------------------------

def test_check_prints_one_progress_line_per_check_and_q_silences_it(capsys):
    from swebench.cli.main import main

    assert main(["check", "kernel", "gaussian"]) == 0
    captured = capsys.readouterr()
    report = check(BUILTIN, "kernel", "gaussian")
    lines = captured.err.splitlines()
    assert len(lines) == len(report.checks)
    for i, (line, c) in enumerate(zip(lines, report.checks), 1):
        assert re.fullmatch(rf"swebench check: \[ ?{i}/{len(report.checks)}\] {re.escape(c.name)}: "
                            rf"{c.outcome} \(\d+\.\d s\)", line), line
    assert captured.out.rstrip().endswith("all declared properties hold")
    assert main(["check", "kernel", "gaussian", "-q"]) == 0
    assert capsys.readouterr().err == ""
