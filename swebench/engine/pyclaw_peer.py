"""Clawpack's PyClaw classic as a peer scheme: any scene it can run, a :class:`RunResult`.

PyClaw (Ketcheson et al. (2012) SIAM J. Sci. Comput. 34(4) C210-C231) is the wave-propagation
method of LeVeque: first order (Godunov), or second order with a TVD limiter on the waves,
with an f-wave Riemann solver that puts the bathymetry source into the waves (Bale, LeVeque,
Mitran & Rossmanith (2002) SIAM J. Sci. Comput. 24(3) 955-978; George (2008) J. Comput. Phys.
227(6) 3089-3113). It is an optional extra: ``pip install "shallowbench[pyclaw]"`` compiles
Fortran and needs gfortran.

The run mirrors the engine's cells: n cells on the scene's domain, the topography and initial
state at the cell centres, the scene's boundaries as PyClaw ghost cells (inflow and
subcritical outflow by the engine's rule, ``_common.py`` ``apply_boundaries``), the run's
CFL number and final time. PyClaw's Courant number is max|s| dt / dx over the Riemann solver's
wave speeds s (Roe and Einfeldt speeds, which bound |u| + sqrt(gh) of both sides), the engine's
is max(|u| + sqrt(gh)) dt / dx over the cells: the same rule up to the choice of speeds. PyClaw
sets each dt from the previous step's Courant number (``cfl_desired``) and takes the step
again, shorter, when it exceeded ``cfl_max`` = max(1, cfl).
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import sys
import tempfile
import time

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.result import Fields, RunResult
from swebench.core.scene import Scene
from swebench.engine.simulate import DEPTH_TOL, DRY_TOL, STATUS_REASONS, finished_result, run_cost

#: PyClaw's TVD limiters by the run's ``limiter`` name.
LIMITERS = {"minmod": "minmod", "superbee": "superbee", "vanleer": "vanleer", "mc": "MC"}
NUM_GHOST = 2
MISSING = 'PyClaw is not installed: pip install "shallowbench[pyclaw]" (it compiles Fortran and needs gfortran)'


class _Stopped(Exception):
    """PyClaw's time loop met a non-finite state or Courant number (NaN or inf)."""


def import_pyclaw():
    """``(clawpack.pyclaw, clawpack.riemann)``, or one ConfigError saying how to install them."""
    # The Fortran solvers' warnings must reach file descriptor 1 while it is redirected
    # (see _fortran_output), not at exit from gfortran's buffer: read when the runtime loads.
    os.environ.setdefault("GFORTRAN_UNBUFFERED_PRECONNECTED", "y")
    # PyClaw opens its log file 'pyclaw.log' in the working directory on import: keep it
    # out of the user's folder.
    with contextlib.chdir(tempfile.gettempdir()):
        try:
            from clawpack import pyclaw, riemann
        except ImportError:
            raise ConfigError(MISSING) from None
    return pyclaw, riemann


def pyclaw_available() -> bool:
    """Whether Clawpack is installed (found, not imported: registering stays cheap)."""
    try:
        return importlib.util.find_spec("clawpack") is not None
    except (ImportError, ValueError):  # ValueError: sys.modules["clawpack"] is None
        return False


def simulate_pyclaw(config, scene: Scene, registry, riemann_solver: str) -> RunResult:
    """Run PyClaw classic with ``riemann_solver`` (a module of ``clawpack.riemann``) on the
    resolved ``config``: order 1, or order 2 with the config's limiter."""
    t0 = time.perf_counter()
    pyclaw, riemann = import_pyclaw()
    n = config.n
    dx = scene.length / n
    domain = pyclaw.Domain(pyclaw.Dimension(*scene.domain, n, name="x"))
    state = pyclaw.State(domain, 2, 1)
    xc = state.grid.x.centers
    h0, q0, z0 = scene.initial_state(xc)
    scale = float(np.max(h0)) or 1.0  # the depth scale of the engine's tolerances
    dry_tol = DRY_TOL * scale
    state.aux[0, :] = z0
    state.q[0, :], state.q[1, :] = h0, q0
    state.problem_data.update(grav=scene.g, dry_tolerance=dry_tol, sea_level=0.0)
    solver = _solver(pyclaw, getattr(riemann, riemann_solver), config, scene, dry_tol)
    retaken = _guard(solver)
    solver.dt_initial = _first_dt(h0, q0, scene.g, dx, config.cfl, dry_tol)
    claw = _controller(pyclaw, pyclaw.Solution(state, domain), solver, config)
    t1 = time.perf_counter()
    c1 = time.process_time()
    stop, printed = _run(claw)
    c2 = time.process_time()
    t2 = time.perf_counter()

    final = claw.solution.state  # PyClaw replaces state.q when it takes a step again
    fields = Fields(xc.copy(), final.q[0].copy(), final.q[1].copy(), z0.copy(), np.full(n, dx))
    steps = int(solver.status["numsteps"])
    cost = run_cost(t0, t1, t1, t2, steps, n, (n + 1) / n, [final.q, final.aux])
    cost["cpu_loop"] = c2 - c1
    ok, reason, fail_x = _outcome(stop, config, claw.solution.t, fields, DEPTH_TOL * scale)
    closed = scene.left.kind in ("wall", "periodic") and scene.right.kind in ("wall", "periodic")
    result = finished_result(config, scene, fields, cost, ok=ok, t_reached=float(claw.solution.t), h0=h0,
                             volume=np.full(n, dx), reason=reason, fail_x=fail_x,
                             boundary_mass=0.0 if closed else None)
    result.diagnostics.update(_diagnostics(solver, retaken, printed))
    return result


def _controller(pyclaw, solution, solver, config):
    claw = pyclaw.Controller()
    claw.solution = solution
    claw.solver = solver
    claw.output_format = None  # nothing written to disk
    claw.keep_copy = False
    claw.verbosity = 0
    claw.num_output_times = 1
    # A fixed number of steps: PyClaw stops at max_steps before an unreachable final time.
    claw.tfinal = 1e300 if config.steps else config.t_end
    return claw


def _diagnostics(solver, retaken: dict, printed: str) -> dict:
    """Steps taken again, PyClaw's dt range and largest Courant number, and the augmented
    solver's warnings of negative depths it set to zero."""
    # PyClaw's status starts at +-inf and records dt from the second step on.
    status = {key: float(solver.status[key]) for key in ("dtmin", "dtmax", "cflmax")}
    status = {key: value if math.isfinite(value) else math.nan for key, value in status.items()}
    return {"dt_reductions": retaken["rejected"], "dt_min": status["dtmin"], "dt_max": status["dtmax"],
            "cfl_max": status["cflmax"], "negative_inputs": printed.count("Negative input")}


def _solver(pyclaw, riemann_module, config, scene: Scene, dry_tol: float):
    solver = pyclaw.ClawSolver1D(riemann_module)
    solver.kernel_language = "Fortran"
    solver.fwave = True  # both solvers return f-waves, the bathymetry source inside them
    solver.num_waves = 2
    solver.num_eqn = 2
    solver.num_ghost = NUM_GHOST
    solver.order = config.order
    if config.order == 2:
        solver.limiters = getattr(pyclaw.limiters.tvd, LIMITERS[config.limiter])
    solver.cfl_desired = config.cfl
    solver.cfl_max = max(1.0, config.cfl)
    solver.max_steps = config.steps or config.max_steps
    for side, boundary in (("lower", scene.left), ("upper", scene.right)):
        kind, user_bc = _boundary(pyclaw, boundary, side, scene, dry_tol)
        getattr(solver, f"bc_{side}")[0] = kind
        getattr(solver, f"aux_bc_{side}")[0] = pyclaw.BC.periodic if boundary.kind == "periodic" else pyclaw.BC.extrap
        if user_bc is not None:
            setattr(solver, f"user_bc_{side}", user_bc)
    return solver


def _boundary(pyclaw, boundary, side: str, scene: Scene, dry_tol: float):
    """PyClaw's BC for one side, and the ghost-cell function of a custom one."""
    simple = {"wall": pyclaw.BC.wall, "transmissive": pyclaw.BC.extrap, "periodic": pyclaw.BC.periodic}
    if boundary.kind in simple:
        return simple[boundary.kind], None
    if boundary.kind not in ("inflow", "outflow"):
        raise ConfigError(f"scene {scene.name!r}: the {side} boundary is {boundary.kind!r}, which the PyClaw "
                          "peers do not implement; they take inflow, outflow, wall, transmissive, periodic")
    ghosts = slice(0, NUM_GHOST) if side == "lower" else slice(-NUM_GHOST, None)
    edge = NUM_GHOST if side == "lower" else -NUM_GHOST - 1
    g = scene.g

    def inflow(state, dim, t, qbc, auxbc, num_ghost):
        qbc[0, ghosts] = qbc[0, edge]
        qbc[1, ghosts] = boundary.discharge

    def outflow(state, dim, t, qbc, auxbc, num_ghost):
        hb, qb = qbc[0, edge], qbc[1, edge]
        ub = qb / hb if hb > dry_tol else 0.0
        # The prescribed depth holds only while the outflow is subcritical (the engine's rule).
        qbc[0, ghosts] = boundary.depth if ub * ub < g * hb else hb
        qbc[1, ghosts] = qb

    return pyclaw.BC.custom, inflow if boundary.kind == "inflow" else outflow


def _guard(solver) -> dict:
    """Stop at a non-finite state (PyClaw would go on, or retake the step until max_steps);
    returns the count of steps taken again, updated as the solver runs."""
    count = {"rejected": 0}

    def accept_reject_step(state):
        cfl = solver.cfl.get_cached_max()
        # A NaN depth need not show in the Courant number: Fortran's min/max drop NaN speeds.
        if not (math.isfinite(cfl) and math.isfinite(float(state.q.sum()))):
            raise _Stopped()
        if cfl > solver.cfl_max:
            count["rejected"] += 1
            return False
        return True

    solver.accept_reject_step = accept_reject_step
    return count


def _first_dt(h, q, g, dx, cfl, dry_tol) -> float:
    """The engine's CFL rule on the initial state, so that PyClaw's first step is not a guess."""
    u = np.where(h > dry_tol, q / np.where(h > dry_tol, h, 1.0), 0.0)
    speed = float(np.max(np.abs(u) + np.sqrt(g * h)))
    return cfl * dx / speed if speed > 0 else 1.0


def _run(claw) -> tuple[str | None, str]:
    """Run PyClaw: (``None`` when it returned, else why it stopped; what its Fortran printed)."""
    with _fortran_output() as printed:
        try:
            claw.run()
        except _Stopped:
            return "non-finite", printed()
        except Exception as exc:  # PyClaw raises plain Exceptions (too many steps, CFL settings)
            return ("max-steps" if "Maximum number of timesteps" in str(exc) else f"PyClaw stopped: {exc}"), printed()
        return None, printed()


@contextlib.contextmanager
def _fortran_output():
    """Collect what the Fortran solvers write to file descriptor 1 ('Negative input: ...'),
    which would otherwise mix with a command's CSV on stdout."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        try:
            def printed() -> str:
                sys.stdout.flush()
                sink.flush()
                sink.seek(0)
                return sink.read().decode(errors="replace")
            yield printed
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def _outcome(stop, config, t, fields, depth_tol) -> tuple[bool, str, float | None]:
    """(ok, reason, fail_x) of PyClaw's run: a failure of the loop, or negative or
    non-finite depths in the final state (PyClaw does not check them)."""
    bad = ~np.isfinite(fields.h) | ~np.isfinite(fields.q)
    negative = fields.h < -depth_tol
    if negative.any():
        return False, STATUS_REASONS[3], float(fields.x[np.argmin(np.where(bad, np.inf, fields.h))])
    if bad.any() or stop == "non-finite":
        return False, STATUS_REASONS[2], float(fields.x[np.argmax(bad)]) if bad.any() else None
    if stop == "max-steps":
        return (True, "", None) if config.steps else (False, STATUS_REASONS[4], None)
    if stop is not None:
        return False, stop, None
    if not config.steps and t < config.t_end * (1 - 1e-12):
        return False, f"PyClaw stopped at t = {t:.6g} before t_end = {config.t_end:.6g}", None
    return True, "", None
