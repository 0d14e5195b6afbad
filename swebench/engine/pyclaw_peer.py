"""Peer solvers timed on the same case as swebench: Clawpack's PyClaw (optional extra).

PyClaw's classic solver with the f-wave Riemann solver for shallow water over bathymetry
(Fortran), first order (no limiter), on the Goutal-Maurel transcritical bump with the same
N, CFL and final time, with inflow discharge and subcritical outflow height as ghost-cell
boundaries. Install with ``pip install "shallowbench[pyclaw]"`` (compiles Fortran: needs
gfortran). Reference: Ketcheson et al. (2012) PyClaw, SIAM J. Sci. Comput. 34(4) C210-C231;
George (2008) J. Comput. Phys. 227 (the bathymetry f-wave solver).
"""

from __future__ import annotations

import time

import numpy as np

from swebench.core.errors import SwebenchError


def pyclaw_bump(n: int = 200, t_end: float = 600.0, cfl: float = 0.45, q_in: float = 1.53,
                h_out: float = 0.66, g: float = 9.81) -> dict:
    """Run PyClaw on the transcritical bump; returns steps, wall time and per-step cost."""
    try:
        from clawpack import pyclaw, riemann
    except ImportError as exc:
        raise SwebenchError("PyClaw is not installed: pip install \"shallowbench[pyclaw]\" "
                            "(it compiles Fortran and needs gfortran)") from exc

    solver = pyclaw.ClawSolver1D(riemann.shallow_bathymetry_fwave_1D)
    solver.kernel_language = "Fortran"
    solver.order = 1
    solver.limiters = pyclaw.limiters.tvd.minmod
    solver.fwave = True
    solver.num_waves = 2
    solver.num_eqn = 2
    solver.cfl_desired = cfl
    solver.cfl_max = 1.0
    solver.max_steps = 10**8
    solver.bc_lower[0] = pyclaw.BC.custom
    solver.bc_upper[0] = pyclaw.BC.custom
    solver.aux_bc_lower[0] = pyclaw.BC.extrap
    solver.aux_bc_upper[0] = pyclaw.BC.extrap

    def inflow(state, dim, t, qbc, auxbc, num_ghost):
        qbc[0, :num_ghost] = qbc[0, num_ghost]
        qbc[1, :num_ghost] = q_in

    def outflow(state, dim, t, qbc, auxbc, num_ghost):
        h, q = qbc[0, -num_ghost - 1], qbc[1, -num_ghost - 1]
        subcritical = (q / h) ** 2 < g * h if h > 0 else True
        qbc[0, -num_ghost:] = h_out if subcritical else h
        qbc[1, -num_ghost:] = q

    solver.user_bc_lower = inflow
    solver.user_bc_upper = outflow

    x = pyclaw.Dimension(0.0, 25.0, n, name="x")
    domain = pyclaw.Domain(x)
    state = pyclaw.State(domain, 2, 1)
    xc = state.grid.x.centers
    z = np.where((xc > 8) & (xc < 12), 0.2 - 0.05 * (xc - 10) ** 2, 0.0)
    state.aux[0, :] = z
    state.problem_data["grav"] = g
    state.problem_data["dry_tolerance"] = 1e-3
    state.problem_data["sea_level"] = 0.0
    state.q[0, :] = np.maximum(h_out - z, 0.0)
    state.q[1, :] = 0.0

    claw = pyclaw.Controller()
    claw.tfinal = t_end
    claw.num_output_times = 1
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = solver
    claw.output_format = None
    claw.keep_copy = True
    claw.verbosity = 0
    start = time.perf_counter()
    claw.run()
    wall = time.perf_counter() - start
    steps = solver.status["numsteps"]
    if abs(claw.frames[-1].t - t_end) > 1e-9 * t_end:
        raise SwebenchError(f"PyClaw stopped at t = {claw.frames[-1].t} before t_end = {t_end}")
    q_final = claw.frames[-1].state.q[1, :]
    error = q_final - q_in
    return {"peer": "pyclaw classic, shallow_bathymetry_fwave_1D, order 1", "n": n, "steps": steps,
            "wall_s": wall, "us_per_step": 1e6 * wall / steps, "ns_per_cell_step": 1e9 * wall / (steps * n),
            "l2_q": float(np.sqrt(np.sum(error**2))), "linf_q": float(np.abs(error).max())}
