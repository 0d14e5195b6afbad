"""The run key ``threads``: the threaded loops give the serial loops' results bit for bit,
bad values are refused, and studies keep threads x jobs within the cores.

Compiling with Numba's parallel=True is slow: the default suite compiles one threaded
combination (sph-wb on the dam break, whose serial loop other tests compile anyway); the
2D cells and the other variants run with -m slow.
"""

from __future__ import annotations

import logging
import os
from dataclasses import replace

import numba
import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.engine import codegen
from swebench.runner.combinations import combination_label, combination_of
from swebench.runner.execute import jobs_within_cores, run_study
from swebench.runner.run import run
from swebench.runner.study import load_study

two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="Numba starts fewer than 2 threads here")


def serial_and_threaded(registry, **config):
    """The run of ``config`` on one thread and on two."""
    return [run(RunConfig.from_dict({**config, "threads": threads}), registry) for threads in (1, 2)]


def assert_bit_identical(serial, threaded):
    """Same final fields to the bit, same outcome and diagnostics, same mass balance."""
    assert (serial.status, serial.reason, serial.t_reached) == (threaded.status, threaded.reason, threaded.t_reached)
    for name in ("h", "q", "hv"):
        a, b = getattr(serial.fields, name), getattr(threaded.fields, name)
        if a is not None:
            assert np.array_equal(a, b), name
    assert serial.diagnostics == threaded.diagnostics
    assert serial.metrics["mass_balance"] == threaded.metrics["mass_balance"]
    assert (serial.cost["loop_threads"], threaded.cost["loop_threads"]) == (1, 2)


# -- the engine ------------------------------------------------------------------------------

def test_one_thread_compiles_the_serial_loop_and_more_the_parallel_one(registry):
    """PARALLEL = False binds prange to range and compiles without parallel=True: the serial
    loop of before. (Building a module compiles nothing yet: cheap.)"""
    flags = {"HX_VARIABLES": False, "DRY": False, "HYDROSTATIC_RECONSTRUCTION": True, "STAGES": 1, "BETA": (1.0,)}
    hll_flux = registry.get("flux", "hll").obj
    serial = codegen.build(("_common.py", "_rotated_flux.py", "_fv2d_loop.py"), {"flux": hll_flux}, flags)
    threaded = codegen.build(("_common.py", "_rotated_flux.py", "_fv2d_loop.py"), {"flux": hll_flux},
                             {**flags, "PARALLEL": True})
    assert serial.prange is range and not serial.cell_pass_2d.targetoptions.get("parallel")
    assert threaded.prange is numba.prange and threaded.cell_pass_2d.targetoptions["parallel"] is True
    assert not threaded.fv2d_run.targetoptions.get("parallel")  # the driver loop itself stays serial


@two_threads
def test_threaded_particles_equal_the_serial_loop_bit_for_bit(registry):
    """sph-wb on 5000 particles (three chunks of pairs and particles): every field, the
    diagnostics and the mass balance are the serial run's to the bit; mass is exact."""
    serial, threaded = serial_and_threaded(registry, scene="dam-break", scheme="sph-wb", n=5000, steps=8)
    assert serial.status == "ok"
    assert_bit_identical(serial, threaded)
    assert abs(threaded.metrics["mass_balance"]) < 1e-14


@two_threads
@pytest.mark.slow
@pytest.mark.parametrize("config", [
    dict(scene="oblique-riemann-2d", scheme="hydrostatic-upwind", n=40, steps=30),
    dict(scene="lake-island-2d", scheme="hydrostatic-upwind", n=30, steps=30),
    dict(scene="goutal-tf-2d", scheme="hydrostatic-reconstruction", n=40, steps=30, integrator="ssp-rk2"),
], ids=lambda c: f"{c['scene']}-{c['scheme']}")
def test_threaded_2d_cells_equal_the_serial_loop_bit_for_bit(registry, config):
    """The 2D cell loop row by row on two threads: fields (h, hu, hv), diagnostics, mass."""
    serial, threaded = serial_and_threaded(registry, **config)
    assert serial.status == "ok"
    assert_bit_identical(serial, threaded)
    assert abs(threaded.metrics["mass_balance"]) < 1e-13


@two_threads
@pytest.mark.slow
@pytest.mark.parametrize("config", [
    dict(scene="ritter", scheme="hydrostatic-upwind", n=5000, steps=40),
    dict(scene="dam-break", scheme="hydrostatic-reconstruction", n=5000, steps=20, reconstruction="minmod",
         integrator="ssp-rk2"),
    dict(scene="dam-break", scheme="sph-wb", n=5000, steps=10, reconstruction="minmod", integrator="ssp-rk2"),
    dict(scene="lake-emerged", scheme="sph-fwave", n=5000, steps=10),
], ids=lambda c: f"{c['scene']}-{c['scheme']}-{c.get('integrator', 'euler')}")
def test_threaded_1d_variants_equal_the_serial_loop_bit_for_bit(registry, config):
    """1D cells (Euler, MUSCL with SSP-RK2) and particles (MUSCL-SPH, f-wave pairs)."""
    serial, threaded = serial_and_threaded(registry, **config)
    assert serial.status == "ok"
    assert_bit_identical(serial, threaded)


@two_threads
@pytest.mark.parametrize("config", [
    dict(scene="dam-break", scheme="sph-wb", n=5000, cfl=1.9, steps=200),  # fails in the second of three chunks
    pytest.param(dict(scene="oblique-riemann-2d", scheme="hydrostatic-upwind", n=40, cfl=2.0, steps=200),
                 marks=pytest.mark.slow),
], ids=lambda c: c["scheme"])
def test_a_threaded_run_fails_at_the_serial_runs_particle_or_cell(registry, config):
    """The first bad particle (cell) is found in their order, whichever thread met it: a
    run that fails reports the serial run's place, time and reason."""
    serial, threaded = serial_and_threaded(registry, **config)
    assert serial.status == "failed" and "negative depth" in serial.reason
    assert (serial.reason, serial.fail_x) == (threaded.reason, threaded.fail_x)
    assert serial.diagnostics == threaded.diagnostics


# -- the run key -----------------------------------------------------------------------------

@pytest.mark.parametrize("value", [0, -2, 1.5, "2", True, None])
def test_threads_must_be_a_positive_integer(value):
    with pytest.raises(ConfigError, match=r"run: threads = .* is invalid; threads must be a positive integer"):
        RunConfig.from_dict({"scene": "dam-break", "scheme": "sph-wb", "n": 10, "threads": value})


def test_more_threads_than_cores_and_threads_of_a_serial_scheme_are_refused(registry):
    cores = os.cpu_count() or 1
    too_many = RunConfig.from_dict({"scene": "dam-break", "scheme": "sph-wb", "n": 10, "threads": cores + 1})
    with pytest.raises(ConfigError, match=rf"threads = {cores + 1} is more than the {cores} cores.*between 1 and"):
        too_many.resolve(registry)
    peer = RunConfig.from_dict({"scene": "dam-break", "scheme": "pyclaw-augmented", "n": 10, "threads": 2})
    with pytest.raises(ConfigError, match=r"scheme 'pyclaw-augmented' runs on one thread; use threads = 1.*sph-wb"):
        peer.resolve(registry)


def test_more_threads_than_numba_starts_are_refused_before_compiling(monkeypatch):
    """NUMBA_NUM_THREADS below the cores (set in the environment) bounds threads too."""
    from swebench.engine.simulate import thread_flags

    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    config = RunConfig.from_dict({"scene": "dam-break", "scheme": "sph-wb", "n": 10, "threads": 2})
    with pytest.raises(ConfigError, match=r"threads = 2, but Numba starts at most 1 threads here \(NUMBA_NUM_THREADS\)"):
        thread_flags(config)
    assert thread_flags(replace(config, threads=1)) == {"PARALLEL": False}


def test_threads_are_named_in_labels_only_when_not_one():
    assert combination_label({"scheme": "sph-wb", "threads": 1, "order": 1}, ["scheme", "threads", "order"]) \
        == "sph-wb order=1"
    assert combination_label({"scheme": "sph-wb", "threads": 2}, ["scheme", "threads"]) == "sph-wb threads=2"
    assert combination_of({"scheme": "sph-wb", "threads": 1}, ["threads"]) == "sph-wb"
    assert combination_of({"scheme": "sph-wb", "threads": 2}, ["threads"]) == "sph-wb threads=2"


# -- studies ---------------------------------------------------------------------------------

def test_jobs_are_lowered_so_that_threads_times_jobs_fit_the_cores(caplog):
    with caplog.at_level(logging.WARNING, logger="swebench.run"):
        assert jobs_within_cores(4, 1, cores=4) == 4
        assert jobs_within_cores(1, 4, cores=4) == 1
        assert not caplog.records
        assert jobs_within_cores(4, 2, cores=4) == 2
        assert jobs_within_cores(3, 3, cores=2) == 1
    assert [r.getMessage() for r in caplog.records] == [
        "jobs = 4 runs of up to threads = 2 would start 8 threads on 4 cores: running 2 at a time "
        "(threads x jobs <= cores)",
        "jobs = 3 runs of up to threads = 3 would start 9 threads on 2 cores: running 1 at a time "
        "(threads x jobs <= cores)"]


def test_a_study_of_threaded_runs_does_not_oversubscribe(tmp_path, registry, monkeypatch, caplog):
    """Two runs of threads = 2 with -j 2 on two cores: one at a time, in this process (a
    lambda run_fn could not go to worker processes), with the warning."""
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    path = tmp_path / "threaded.toml"
    path.write_text('name = "threaded"\n[[sweep]]\nscene = "dam-break"\nscheme = "sph-wb"\nn = [10, 20]\n'
                    'threads = 2\nsteps = 1\n')
    seen = []

    def record(config, registry):
        from swebench.core.result import RunResult

        seen.append((config.threads, os.getpid()))
        return RunResult(config=config.as_dict(), status="ok")

    with caplog.at_level(logging.WARNING, logger="swebench.run"):
        df = run_study(load_study(path), registry, run_fn=record, jobs=2)
    assert list(df["status"]) == ["ok", "ok"]
    assert seen == [(2, os.getpid())] * 2
    assert any("would start 4 threads on 2 cores: running 1 at a time" in r.getMessage() for r in caplog.records)


@two_threads
def test_the_thread_benchmark_reports_wall_time_per_step_and_speedup(registry):
    """``swebench bench --threads 2`` rows, on a small run (the combination above)."""
    from swebench.analysis.bench import thread_speedups

    rows = thread_speedups(registry, 2, budget=5e4, repeat=1, runs=(("dam-break", "sph-wb", 5000),))
    assert [(r["benchmark"], r["threads"], r["cells"], r["steps"]) for r in rows] == \
        [("thread_speedup", 1, 5000, 10), ("thread_speedup", 2, 5000, 10)]
    assert rows[0]["speedup"] == 1.0
    assert rows[1]["speedup"] == rows[0]["wall_per_step_s"] / rows[1]["wall_per_step_s"]
    assert all(r["wall_per_step_s"] > 0 and r["cpu_per_step_s"] > 0 for r in rows)


@two_threads
def test_swebench_run_threads_sets_every_run(tmp_path, monkeypatch):
    """``swebench run STUDY --threads 2``: every row has threads = 2 and ran on two threads;
    ``--threads 0`` is refused by the command line (exit 2)."""
    import pandas as pd

    from swebench.cli.main import main

    monkeypatch.chdir(tmp_path)
    path = tmp_path / "one.toml"
    path.write_text('name = "one"\n[[sweep]]\nscene = "dam-break"\nscheme = "sph-wb"\nn = 5000\nsteps = 2\n')
    assert main(["run", str(path), "--threads", "2", "--no-store", "-q", "-o", str(tmp_path / "one.csv")]) == 0
    row = pd.read_csv(tmp_path / "one.csv").iloc[0]
    assert (row["threads"], row["loop_threads"], row["status"]) == (2, 2, "ok")
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(path), "--threads", "0", "--no-store"])
    assert exit_.value.code == 2
