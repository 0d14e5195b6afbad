"""The 2D particle loop's changes for speed (docs/numerics.md, section 19, "The cost per
pair at n = 400 and the threads"): U and NEW swapped instead of copied. Its results are
those of the loop before, bit for bit, against fields saved from that loop in
``tests/data/sph2d_reference.npz`` (written by running this file with the loop before):
any later change for speed must keep them or say why not.

The default cases use the 2D particle loop the default suite compiles anyway (HLL, Euler,
no dry areas, a square lattice at h = dx); two stages, dry areas on a jittered set, inflow
and outflow edges and a failing run are ``slow``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.engine import simulate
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
    """The driver resumes the loop about every 5 steps here (CHUNK_WORK): after each call the
    state is back in U whichever buffer the swaps left it in, and the run is the saved one."""
    name, config, _ = CASES[0]
    monkeypatch.setattr(simulate, "CHUNK_WORK", 5 * (40 * 40 * 5))  # ~ (pairs + particles) per step
    assert outcome(config, registry).tobytes() == np.load(REFERENCE)[name].tobytes()


if __name__ == "__main__":  # python tests/test_sph2d_speed.py: write the reference (from the loop before)
    registry = load_registry()
    np.savez_compressed(sys.argv[1] if len(sys.argv) > 1 else REFERENCE,
                        **{name: outcome(config, registry) for name, config, _ in CASES})
