"""The 2D particle loop's sweep (docs/numerics.md, section 19, "The sweep"): each pair's
values computed just before the particles that read them, into a small ring, instead of an
array of every pair's. Its results are those of the loop before, bit for bit, against
fields saved from that loop in ``tests/data/sph2d_reference.npz`` (written by running this
file with the loop before); the ring is large enough for every particle's pairs, and the
loop's memory at 10^6 particles and h = 1.5 dx fits the issue's 1 GB.

The default cases use the 2D particle loop the default suite compiles anyway (HLL, Euler,
no dry areas, a square lattice at h = dx); two stages, dry areas on a jittered set, inflow
and outflow edges and a failing run are ``slow``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import SwebenchError
from swebench.core.geometry import Domain
from swebench.core.registry import load_registry
from swebench.engine import memory, particles2d, simulate
from swebench.engine import particles2d_run as p2run
from swebench.runner.run import run

REFERENCE = Path(__file__).parent / "data" / "sph2d_reference.npz"

#: (name, config, slow): walls and periodic edges, transmissive edges over a bump, two
#: stages, a jittered set with dry areas (no fixed width), inflow and outflow, a run that
#: fails (negative depth: the place and time are compared too).
CASES = [
    ("oblique", dict(scene="oblique-riemann-2d", n=40, steps=21), False),
    ("leveque", dict(scene="leveque-hump-2d", n=40, steps=30), False),
    ("oblique-rk2", dict(scene="oblique-riemann-2d", n=40, steps=20, integrator="ssp-rk2"), True),
    ("island-jittered", dict(scene="lake-island-2d", n=30, steps=20, layout="jittered", jitter=0.3, h_ratio=1.5),
     True),
    ("goutal-sf", dict(scene="goutal-sf-2d", n=200, steps=20), True),
    ("oblique-fails", dict(scene="oblique-riemann-2d", n=40, cfl=2.0, steps=200), True),
]


def outcome(config: dict, registry) -> np.ndarray:
    """The run's fields (h, hu, hv), steps, time, time steps, diagnostics and mass balance
    (and, for a failed run, where it failed), as one array of floats."""
    result = run(RunConfig.from_dict({"scheme": "sph-wb", **config}), registry)
    f, d = result.fields, result.diagnostics
    numbers = [result.cost["steps"], result.t_reached, d["dt_min"], d["dt_max"], d["dt_reductions"],
               d["clamped_depths"], d.get("xbar_outside_range", 0), d.get("xbar_max_excursion", 0.0),
               result.metrics["mass_balance"], float(result.status == "ok"),
               result.fail_x if result.fail_x is not None else -1.0]
    return np.concatenate([f.h, f.q, f.hv, numbers])


@pytest.mark.parametrize("name, config", [
    pytest.param(name, config, marks=[pytest.mark.slow] if slow else [], id=name) for name, config, slow in CASES])
def test_the_2d_particle_loop_gives_the_saved_fields_bit_for_bit(registry, name, config):
    """Every field, the steps, the time steps, the diagnostics and the mass balance equal
    those of the loop before, bit for bit (compared as bytes: the signs of zeros too)."""
    expected = np.load(REFERENCE)[name]
    got = outcome(config, registry)
    assert got.shape == expected.shape
    assert np.array_equal(got, expected), f"largest difference {np.max(np.abs(got - expected)):.3g}"
    assert got.tobytes() == expected.tobytes(), "the fields differ in the sign of a zero"


def test_a_run_in_chunks_of_odd_length_gives_the_saved_fields(registry, monkeypatch):
    """The driver resumes the loop about every 5 steps here (CHUNK_WORK): the run is the saved one."""
    name, config, _ = CASES[0]
    monkeypatch.setattr(simulate, "CHUNK_WORK", 5 * (40 * 40 * 5))  # ~ (pairs + particles) per step
    assert outcome(config, registry).tobytes() == np.load(REFERENCE)[name].tobytes()


def lattice_pairs(n: int, h_ratio: float, layout: str = "square", jitter: float = 0.0):
    """The set-up of a walled unit square with the cubic spline (no compiled loop)."""
    domain = Domain((0.0, 0.0), (1.0, 1.0))
    edges = dict.fromkeys(particles2d.EDGES, "wall")
    particles = particles2d.lattice(domain, n, layout, jitter, 3, particles2d.periodic_axes(edges))
    kernel = load_registry().get("kernel", "cubic-spline").obj
    h_len = h_ratio * particles.spacing
    ghosted = particles2d.with_ghosts(particles, domain, edges, kernel.support * h_len)
    pairs = particles2d.build_pairs(ghosted, particles2d.kernel_derivative(kernel, h_len, "cubic-spline"),
                                    kernel.support * h_len)
    return pairs, particles.positions.shape[0]


@pytest.mark.parametrize("layout, jitter, h_ratio", [("square", 0.0, 1.0), ("square", 0.3, 1.5), ("hexagonal", 0.0, 1.0)])
def test_the_ring_holds_every_pair_a_particle_reads_and_is_about_a_row(layout, jitter, h_ratio):
    """Replaying the sweep's order of computing (blocks of SWEEP_BLOCK from any start) on
    the set-up's pairs: when particle i is updated, each of its pairs is among the last
    `size` computed, and the ring is far smaller than the pairs (a few rows')."""
    pairs, n_real = lattice_pairs(40, h_ratio, layout, jitter)
    nb_ptr, nb, _ = p2run.neighbour_entries(pairs, n_real)
    block = 16
    pair_ptr, reach, size = p2run.pair_ring(pairs.left, nb_ptr, nb, n_real, block)
    assert size & (size - 1) == 0 and size < pairs.left.size / 4
    assert np.array_equal(pair_ptr[:-1], np.searchsorted(pairs.left, np.arange(n_real)))
    for lo in (0, 7, n_real // 2):
        done = reach[lo]
        for b0 in range(lo, n_real, block):
            b1 = min(n_real, b0 + block)
            done = max(done, pair_ptr[b1])  # computed: reach[lo] ... done - 1
            for i in range(b0, b1):
                read = nb[nb_ptr[i]:nb_ptr[i + 1]] >> 1
                assert read.min() >= max(reach[lo], done - size) and read.max() < done, (lo, i)


def test_pairs_out_of_order_are_refused():
    pairs, n_real = lattice_pairs(12, 1.0)
    nb_ptr, nb, _ = p2run.neighbour_entries(pairs, n_real)
    with pytest.raises(SwebenchError, match="sorted by their left end"):
        p2run.pair_ring(pairs.left[::-1].copy(), nb_ptr, nb, n_real, 16)


def test_a_million_particles_at_h_1_5_dx_fit_1_gb():
    """Issue #13's memory target: 10^6 particles on the unit square, h = 1.5 dx, the cubic
    spline (section 20: 1260 MiB while every pair's five values were stored)."""
    counts = memory.ParticleCounts2D.estimate((1.0, 1.0), 1000, 2.0 * 1.5, "square", 0.0)
    assert memory.particle_bytes_2d(counts) < 2**30


if __name__ == "__main__":  # python tests/test_sph2d_sweep.py: write the reference (from the loop before)
    registry = load_registry()
    np.savez_compressed(sys.argv[1] if len(sys.argv) > 1 else REFERENCE,
                        **{name: outcome(config, registry) for name, config, _ in CASES})
