"""The 2D particle loop's threads and memory (issue #13, "Speed"): the threaded passes give the
serial loop's results bit for bit, a run that does not fit is refused before anything is
allocated, and the memory estimate is that of the loop's arrays.

Compiling with parallel=True is slow: the default suite compiles one threaded 2D particle
combination (the oblique dam break's, whose serial loop test_sph2d compiles anyway); the
other variants run with -m slow.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.engine import codegen, memory
from swebench.engine import particles2d_run as p2run
from swebench.runner.run import estimate_loop_bytes, run

two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="Numba starts fewer than 2 threads here")


def serial_and_threaded(registry, **config):
    return [run(RunConfig.from_dict({"scheme": "sph-wb", **config, "threads": threads}), registry)
            for threads in (1, 2)]


def assert_bit_identical(serial, threaded):
    assert (serial.status, serial.reason, serial.t_reached) == (threaded.status, threaded.reason, threaded.t_reached)
    for name in ("h", "q", "hv"):
        assert np.array_equal(getattr(serial.fields, name), getattr(threaded.fields, name)), name
    assert serial.diagnostics == threaded.diagnostics
    assert serial.metrics["mass_balance"] == threaded.metrics["mass_balance"]
    assert (serial.cost["loop_threads"], threaded.cost["loop_threads"]) == (1, 2)


# -- threads -----------------------------------------------------------------------------------

def test_one_thread_compiles_the_serial_2d_particle_loop_and_more_the_parallel_one(registry):
    """Building a module compiles nothing yet: cheap."""
    plugins = {"flux": registry.get("flux", "hll").obj}
    serial = codegen.build(p2run.TEMPLATES, plugins, {})
    threaded = codegen.build(p2run.TEMPLATES, plugins, {"PARALLEL": True})
    for name in ("pair_pass_2d", "threaded_particle_pass_2d"):
        assert not getattr(serial, name).targetoptions.get("parallel")
        assert getattr(threaded, name).targetoptions["parallel"] is True
    assert not threaded.sph2d_run.targetoptions.get("parallel")  # the driver loop stays serial


@pytest.mark.slow  # compiling the parallel 2D loop costs ~15 s cold; tests/test_threads.py keeps a threaded 1D check by default
@two_threads
def test_threaded_2d_particles_equal_the_serial_loop_bit_for_bit(registry):
    """The oblique dam break on 70 x 70 particles (three chunks of particles, ten of pairs):
    fields (h, hu, hv), diagnostics and mass balance to the bit; mass exact; the cost row
    records the threads the loop ran on."""
    serial, threaded = serial_and_threaded(registry, scene="oblique-riemann-2d", n=70, steps=6)
    assert serial.status == "ok" and np.abs(serial.fields.q).max() > 0.1  # the water moved
    assert serial.cost["pairs_per_particle"] * 70 * 70 > 4 * 2048  # CHUNK (_common.py) pairs
    assert_bit_identical(serial, threaded)
    assert abs(threaded.metrics["mass_balance"]) < 1e-14


@two_threads
@pytest.mark.slow
@pytest.mark.parametrize("config", [
    dict(scene="oblique-riemann-2d", n=70, steps=6, integrator="ssp-rk2"),
    dict(scene="lake-island-2d", n=70, steps=20, layout="jittered", jitter=0.3, h_ratio=1.5),
    dict(scene="goutal-sf-2d", n=600, steps=20),
], ids=lambda c: f"{c['scene']}-{c.get('integrator', 'euler')}-{c.get('layout', 'uniform')}")
def test_threaded_2d_particle_variants_equal_the_serial_loop_bit_for_bit(registry, config):
    """Two stages, an irregular set with dry areas (no fixed width: the CSR loop), inflow and outflow."""
    serial, threaded = serial_and_threaded(registry, **config)
    assert serial.status == "ok"
    assert_bit_identical(serial, threaded)


@two_threads
@pytest.mark.slow
def test_a_threaded_2d_particle_run_fails_at_the_serial_runs_particle(registry):
    """The island at cfl = 2 fails at step 49 at (0.78, 0.95), particle 54 x 70 + 66 in the
    second of three chunks: the first bad particle is found in their order."""
    serial, threaded = serial_and_threaded(registry, scene="lake-island-2d", n=70, cfl=2.0, steps=200)
    assert serial.status == "failed" and "negative depth at (x, y)" in serial.reason
    assert (serial.reason, serial.fail_x) == (threaded.reason, threaded.fail_x)
    assert serial.diagnostics == threaded.diagnostics


@two_threads
@pytest.mark.slow  # sets up 10^5 particles; tests/test_threads.py checks the benchmark's rows by default
def test_the_thread_benchmark_has_a_2d_particle_row_of_100000_particles(registry):
    """``swebench bench --threads N`` times sph-wb on 320 x 320 particles; here the rows of a
    small run of the same loop (the combination above), on one thread and on two."""
    from swebench.analysis.bench import THREAD_RUNS, thread_speedups

    assert ("oblique-riemann-2d", "sph-wb", 320) in THREAD_RUNS  # 102,400 particles
    rows = thread_speedups(registry, 2, budget=5e4, repeat=1, runs=(("oblique-riemann-2d", "sph-wb", 70),))
    assert [(r["benchmark"], r["scheme"], r["threads"], r["cells"], r["steps"]) for r in rows] == \
        [("thread_speedup", "sph-wb", 1, 4900, 10), ("thread_speedup", "sph-wb", 2, 4900, 10)]
    assert all(r["wall_per_step_s"] > 0 and r["cpu_per_step_s"] > 0 for r in rows)


# -- memory ------------------------------------------------------------------------------------

def test_a_2d_particle_run_that_does_not_fit_is_refused_before_its_set_up(registry, monkeypatch):
    """10^6 particles at h = 1.5 dx need about 2 x 1260 MiB: refused with 1000 MB available, in
    one message, before the lattice is laid out."""
    def no_set_up(*args, **kwargs):
        raise AssertionError("the particles were set up")

    monkeypatch.setattr(memory, "available_bytes", lambda: 1000 * 2**20)
    monkeypatch.setattr(p2run.particles2d, "lattice", no_set_up)
    config = RunConfig(scene="oblique-riemann-2d", scheme="sph-wb", n=1000, h_ratio=1.5, steps=1)
    with pytest.raises(ConfigError, match=r"run: n = 1000 needs about 2,[0-9]{3} MB \(1,[0-9]{3} MB of arrays in the "
                                          r"time loop of scheme 'sph-wb'.* more than the 1,000 MB"):
        run(config, registry)


def test_a_million_2d_particles_need_under_1_3_gib_at_h_1_5_dx_and_under_550_mib_at_h_dx():
    """The loop's arrays from the lattice counts: 72 bytes per pair and 12 per neighbour entry
    (its weight and a 32-bit index) instead of 72 + 2 x 40 = 152 per pair: 1897 MiB before at
    h = 1.5 dx, 735 MiB at h = dx."""
    def mib(h_ratio):
        return memory.loop_bytes("particles", 1000, 2.0, h_ratio, extent=(1.0, 1.0)) / 2**20

    assert 1200 < mib(1.5) < 1300 and 500 < mib(1.0) < 550


@pytest.mark.slow
@pytest.mark.parametrize("choices", [dict(h_ratio=1.5), dict(layout="hexagonal", h_ratio=1.5, integrator="ssp-rk2")],
                         ids=["square-1.5", "hexagonal-rk2"])
def test_the_2d_particle_estimate_is_within_5_percent_of_the_loops_arguments_at_larger_h(registry, choices):
    config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=30, steps=2, **choices)
    result = run(config, registry)
    assert estimate_loop_bytes(config, registry) / 2**20 == pytest.approx(result.cost["memory_mb"], rel=0.05)


def test_neighbour_entries_are_32_bit_where_they_fit():
    assert p2run.index_dtype(2 * 12 * 10**6) == np.int32
    assert p2run.index_dtype(2**31) == np.int64
