"""The 2D cell loop made cheaper per face (docs/numerics.md, section 20, "The cost per
face"): the axis normals compiled into the face passes, the hydrostatic reconstruction's
velocities once per cell, U and NEW swapped instead of copied, the upwind tangential
velocity selected instead of branched on (checked against rotated_flux face by face too). Its results are those of the
loop before, bit for bit (the sign of zero included), against fields saved from that loop in
``tests/data/fv2d_reference.npz`` (written by running this file with the loop before).

The default cases use the two 2D loops the default suite compiles anyway (hydrostatic
upwind + HLL, without and with dry cells); the hydrostatic reconstruction, the
multi-stage integrator and other fluxes are ``slow``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.engine import codegen, simulate
from swebench.runner.run import run

REFERENCE = Path(__file__).parent / "data" / "fv2d_reference.npz"

#: (name, config, slow): walls, periodic, transmissive, inflow/outflow edges, dry cells, both
#: schemes, Euler and SSP-RK2, three fluxes; a few dozen steps at small n, odd and even
#: numbers of steps (the state ends in either buffer).
CASES = [
    ("oblique-hu", dict(scene="oblique-riemann-2d", scheme="hydrostatic-upwind", n=24, steps=40), False),
    ("island-hu", dict(scene="lake-island-2d", scheme="hydrostatic-upwind", n=20, steps=41), False),
    ("leveque-hu", dict(scene="leveque-hump-2d", scheme="hydrostatic-upwind", n=24, steps=25), False),
    ("leveque-hr", dict(scene="leveque-hump-2d", scheme="hydrostatic-reconstruction", n=24, steps=40), True),
    ("goutal-tf-hr-rk2", dict(scene="goutal-tf-2d", scheme="hydrostatic-reconstruction", n=40, steps=41,
                              integrator="ssp-rk2"), True),
    ("goutal-sf-hu-rk2", dict(scene="goutal-sf-2d", scheme="hydrostatic-upwind", n=40, steps=40,
                              integrator="ssp-rk2"), True),
    ("thacker-hr", dict(scene="thacker-2d", scheme="hydrostatic-reconstruction", n=24, steps=33), True),
    ("dam-hu-rusanov", dict(scene="circular-dam-break-2d", scheme="hydrostatic-upwind", n=24, steps=30,
                            flux="rusanov"), True),
    ("island-hr-hlle", dict(scene="lake-island-2d", scheme="hydrostatic-reconstruction", n=20, steps=41,
                            flux="hlle"), True),
]


def outcome(config: dict, registry) -> np.ndarray:
    """The run's fields (h, hu, hv) and its step count, time and smallest and largest dt."""
    result = run(RunConfig(**config), registry)
    assert result.status == "ok", result.reason
    f = result.fields
    d = result.diagnostics
    return np.concatenate([f.h, f.q, f.hv, [result.cost["steps"], result.t_reached, d["dt_min"], d["dt_max"]]])


@pytest.mark.parametrize("name, config", [
    pytest.param(name, config, marks=[pytest.mark.slow] if slow else [], id=name) for name, config, slow in CASES])
def test_the_2d_cell_loop_gives_the_saved_fields_bit_for_bit(registry, name, config):
    """Every field, the steps and the time steps equal those of the loop before, bit for bit:
    the same floats with the same signs of zero (compared as bytes)."""
    expected = np.load(REFERENCE)[name]
    got = outcome(config, registry)
    assert got.shape == expected.shape
    assert np.array_equal(got, expected), f"largest difference {np.max(np.abs(got - expected)):.3g}"
    assert got.tobytes() == expected.tobytes(), "the fields differ in the sign of a zero"


def test_a_run_in_chunks_of_odd_length_gives_the_saved_fields(registry, monkeypatch):
    """The driver resumes the loop every 7 steps here (CHUNK_WORK): after each call the state
    is back in U whichever buffer the swaps left it in, and the run is the saved one."""
    name, config, _ = CASES[2]
    cells = 24 * 12
    monkeypatch.setattr(simulate, "CHUNK_WORK", 7 * 3 * cells)
    got = outcome(config, registry)
    assert got.tobytes() == np.load(REFERENCE)[name].tobytes()


@pytest.mark.parametrize("flux_name", ["hll", "rusanov", "hlle"])
def test_the_axis_flux_is_rotated_flux_to_the_bit_with_the_upwind_side_selected(registry, flux_name):
    """axis_flux (both sides' tangential velocities, the upwind one selected) gives
    rotated_flux's three numbers with n = (1, 0) and (0, 1) byte for byte, on states with
    either sign of the mass flux, signed zeros, dry and nearly dry sides (plain Python: the
    generated module uncompiled, the same IEEE arithmetic, nothing to compile)."""
    flags = {"HX_VARIABLES": False, "DRY": True, "HYDROSTATIC_RECONSTRUCTION": True, "STAGES": 1, "BETA": (1.0,)}
    module = codegen.build(("_common.py", "_rotated_flux.py", "_fv2d_loop.py"),
                           {"flux": registry.get("flux", flux_name).obj}, flags, compiled=False)
    rng = np.random.default_rng(13)
    depths = np.concatenate([rng.uniform(0.0, 2.0, 300), [0.0, 1e-14, 1e-9]])
    discharges = np.concatenate([rng.normal(0.0, 1.0, 300), rng.normal(0.0, 1e-16, 50), [0.0, -0.0]])
    signs = set()
    for _ in range(1500):
        h_l, h_r = rng.choice(depths, 2)
        qx_l, qy_l, qx_r, qy_r = rng.choice(discharges, 4)
        for along_x, n in ((True, (1.0, 0.0)), (False, (0.0, 1.0))):
            if rng.random() < 0.3:  # still water along n: f_h = 0, either sign of the tangential velocity
                h_r = h_l
                qx_l, qx_r = (rng.choice([0.0, -0.0], 2) if along_x else (qx_l, qx_r))
                qy_l, qy_r = (rng.choice([0.0, -0.0], 2) if not along_x else (qy_l, qy_r))
            got = module.axis_flux(along_x, h_l, qx_l, qy_l, h_r, qx_r, qy_r, 9.81, 1e-12)
            expected = module.rotated_flux(h_l, qx_l, qy_l, h_r, qx_r, qy_r, *n, 9.81, 1e-12)
            assert np.array(got).tobytes() == np.array(expected).tobytes(), (along_x, h_l, qx_l, qy_l, h_r, qx_r, qy_r)
            signs.add(np.sign(got[0]))
    assert {-1.0, 1.0} <= signs  # both upwind sides were taken


if __name__ == "__main__":  # python tests/test_fv2d_speed.py: write the reference (from the loop before)
    registry = load_registry()
    np.savez(sys.argv[1] if len(sys.argv) > 1 else REFERENCE,
             **{name: outcome(config, registry) for name, config, _ in CASES})
