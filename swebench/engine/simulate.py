"""Run a resolved configuration on particles (hybrid SPH-FV) or cells (finite volumes).

Each simulator assembles only what the scene needs (ghost layers for its boundary kinds,
dry-state handling if it has dry areas), compiles the combination's loop once (cached on
disk), runs it, and returns a :class:`swebench.result.RunResult`.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager

import logging

import numba
import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.geometry import coordinates
from swebench.core.metrics import errors_against_exact
from swebench.core.result import Fields, RunResult
from swebench.core.scene import Scene
from swebench.engine import codegen
from swebench.engine.particles import (apply_operator, boundary_codes, build_pairs, cell_centres, check_flux_direction,
                                       ghost_pairs, lattice, neighbours, operator_defects, pair_moments, with_ghosts)

STATUS_REASONS = {
    1: "",
    2: "non-finite value (NaN or inf)",
    3: "negative depth",
    4: "maximum number of steps reached",
    5: "time step vanished",
}
N_DIAG = 12
LOG = logging.getLogger("swebench.run")
DRY_TOL = 1e-10  # relative to the depth scale: below it the velocity is taken as 0
DEPTH_TOL = 1e-13  # relative: negative depths this small are round-off and set to 0


def _plugins(config, registry):
    flux = registry.get("flux", config.flux).obj
    pair = registry.get("average", config.pair_average).obj
    source = registry.get("source", config.source)
    return flux, pair, source


def _flags(scene: Scene, source_entry) -> dict:
    return {"HX_VARIABLES": source_entry.properties["variables"] == "HX", "DRY": bool(scene.dry)}


def thread_flags(config) -> dict:
    """The compile-time flag PARALLEL of a run with more than one thread (the threaded
    loops, docs/architecture.md "Threads"); a run of one thread compiles the serial loop.
    Refuses more threads than Numba can start (NUMBA_NUM_THREADS, by default the cores)."""
    threads = getattr(config, "threads", 1)
    available = numba.config.NUMBA_NUM_THREADS
    if threads > available:
        raise ConfigError(f"run: threads = {threads}, but Numba starts at most {available} threads here "
                          f"(NUMBA_NUM_THREADS); threads must be between 1 and {available}")
    return {"PARALLEL": threads > 1}


@contextmanager
def loop_threads(config):
    """Numba's thread count set to the run's ``threads`` while its loop runs (restored
    after: a worker process may run other runs next)."""
    threads = getattr(config, "threads", 1)
    previous = numba.get_num_threads()
    numba.set_num_threads(threads if threads > 1 else previous)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def _integrator_flags(config, registry) -> dict:
    """The integrator's Shu-Osher weights as the loops' compile-time constants (the weight
    of U^n in a stage is 1 - beta, as the registry checks)."""
    integrator = registry.get("integrator", config.integrator).obj
    return {"STAGES": integrator.stages, "BETA": integrator.beta}


def reconstruction_plugins(config, registry) -> tuple[dict, dict]:
    """The run's reconstruction as the loops take it: the role ``limited_slope`` bound only
    when it reconstructs (order 2), and the compile-time flag RECONSTRUCT, so that a
    first-order run compiles the same loop as before reconstructions existed."""
    name = config.reconstruction or "none"
    entry = registry.get("reconstruction", name)
    second_order = entry.properties["order"] > 1
    return ({"limited_slope": entry.obj} if second_order else {}), {"RECONSTRUCT": second_order}


def _stage_arrays(config, registry, size: int) -> list:
    """Where a multi-stage step keeps U^n = (h, q): empty for a one-stage integrator (Euler
    copies nothing)."""
    stages = registry.get("integrator", config.integrator).obj.stages
    return [np.zeros(size if stages > 1 else 0) for _ in range(2)]


def _depth_scale(h, z, hx: bool) -> float:
    return float(np.max(h + z if hx else h)) or 1.0


def simulate_particles(config, scene: Scene, registry, fwave: str | None = None) -> RunResult:
    """The hybrid SPH-FV scheme (spec sections 3-4) with any kernel, flux, averages and source;
    with ``fwave`` ("trapezoidal" or "bernoulli", the pair's Psi) the fluctuation scheme on
    the same pairs instead (docs/numerics.md, section 14)."""
    t0 = time.perf_counter()
    if fwave is None:
        plugins, flags = _particle_plugins(config, scene, registry)
    else:
        plugins, flags = _particle_fwave_flags(config, scene, fwave)
    kernel = registry.get("kernel", config.kernel).obj
    if scene.dimension not in kernel.normalisation:
        declared = ", ".join(map(str, sorted(kernel.normalisation)))
        raise ConfigError(f"kernel {config.kernel!r} has no normalisation in dimension {scene.dimension} "
                          f"(scene {scene.name!r}); it declares dimensions {declared}")

    particles = lattice(scene, config.n, config.layout, config.jitter, config.seed)
    h_len = config.h_ratio * particles.spacing
    radius = kernel.support * h_len
    ghosted = with_ghosts(particles, scene, radius)
    x = ghosted.x
    h0, q0, z0 = scene.initial_state(*coordinates(ghosted.positions[ghosted.real]))
    z = scene.topography_at(*coordinates(ghosted.positions))
    z[ghosted.ghost] = z[ghosted.mirror]
    h = np.zeros_like(x)
    q = np.zeros_like(x)
    h[ghosted.real], q[ghosted.real] = h0, q0

    dkernel = kernel_derivative(kernel, h_len, scene.dimension, config.compiled)
    pairs = build_pairs(ghosted, dkernel, radius)
    # Before the pair moments: the X-bar average and the source then take the operator's
    # coefficients, as the flux sum does, and the lake at rest stays exact on any particle set.
    operator = registry.get("operator", _operator_name(config)).obj
    pairs = apply_operator(operator, pairs, ghosted, periodic=scene.left.kind == "periodic")
    defects = _particle_quality(pairs, ghosted)
    check_flux_direction(pairs)
    s1, sabs, dz = pair_moments(x.size, pairs, z)
    nb = neighbours(pairs, ghosted.real)
    ghost_pair, ghost_weight = ghost_pairs(pairs, ghosted)
    kinds, values = boundary_codes(scene)
    flags.update(neighbour_layout(nb))
    flags.update(_integrator_flags(config, registry))
    slope, reconstruct = reconstruction_plugins(config, registry)
    _refuse_one_stage_muscl(config, registry, reconstruct["RECONSTRUCT"])
    flags.update(reconstruct)
    flags.update(thread_flags(config))
    scale = _depth_scale(h0, z0, flags["HX_VARIABLES"])
    t1 = time.perf_counter()

    templates = ("_common.py", "_fwave.py", "_sph_loop.py") if flags["FWAVE"] else ("_common.py", "_sph_loop.py")
    module = codegen.build(templates, {**plugins, **slope}, flags, compiled=config.compiled)
    m, n_pairs = x.size, pairs.left.size
    scratch = [np.zeros(m) for _ in range(4)] + [np.zeros(n_pairs) for _ in range(4)] + [np.zeros(m), np.zeros(m)]
    scratch += _stage_arrays(config, registry, m)
    scratch += _muscl_arrays(reconstruct["RECONSTRUCT"], pairs, ghosted, scene)
    diag = np.zeros(N_DIAG)
    lo, hi = ghosted.real.start, ghosted.real.stop
    head = [h, q, z, lo, hi, pairs.left, pairs.right, s1, sabs, dz, nb.ptr, nb.pair, nb.other, nb.weight,
            ghost_pair, ghost_weight, ghosted.ghost, ghosted.mirror,
            ghosted.side, kinds, values, ghosted.edge, scene.g, config.cfl]
    args = head + [*_stop(config), DRY_TOL * scale, DEPTH_TOL * scale, config.steady_tol or 0.0,
                   _halvings(config), *scratch, diag]
    _compile(module.sph_run, args, diag)
    t2 = time.perf_counter()
    with loop_threads(config):
        cpu_loop = _drive(module.sph_run, args, len(head) + 2, diag, pairs.left.size + m, config.t_end, config.n)
    t3 = time.perf_counter()

    fields = Fields(x[lo:hi].copy(), h[lo:hi].copy(), q[lo:hi].copy(), z[lo:hi].copy(), ghosted.volume[lo:hi].copy())
    cost = run_cost(t0, t1, t2, t3, int(diag[0]), config.n, pairs.left.size / config.n, args, cpu_loop,
                    threads=config.threads)
    result = _result(config, scene, fields, diag, cost, lo, h0, ghosted.volume[lo:hi])
    result.diagnostics.update(defects)
    if flags["HX_VARIABLES"]:
        result.diagnostics["xbar_outside_range"] = int(diag[5])
        result.diagnostics["xbar_max_excursion"] = float(diag[6])
    return result


def _particle_plugins(config, scene: Scene, registry) -> tuple[dict, dict]:
    """The hybrid scheme's plugin functions by role, and its compile-time flags."""
    flux, pair, source_entry = _plugins(config, registry)
    xbar = registry.get("average", config.xbar_average).obj
    flags = _flags(scene, source_entry)
    flags.update(FWAVE=False, PSI_BERNOULLI=False)
    return {"flux": flux, "pair_average": pair, "xbar_average": xbar, "source": source_entry.obj}, flags


def _particle_fwave_flags(config, scene: Scene, psi: str) -> tuple[dict, dict]:
    """The fluctuation scheme on particles: no plugin functions (its pair term is the f-wave
    solver of _fwave.py), on (h, hu), with the pair's Psi (one of FWAVE_PSI) compiled in."""
    if psi not in FWAVE_PSI:
        raise ConfigError(f"f-wave scheme {config.scheme!r}: psi {psi!r} is not one of {', '.join(FWAVE_PSI)}")
    return {}, {"HX_VARIABLES": False, "DRY": bool(scene.dry), "FWAVE": True, "PSI_BERNOULLI": psi == "bernoulli"}


# How a ghost's gradient of (H, u, X) follows its mirror's, by boundary kind: a periodic
# ghost is a shifted copy (+1); a mirrored value has the mirrored gradient (-1), and a wall's
# negated discharge the same gradient (+1); inflow and outflow ghosts hold boundary data, not
# an extension of the solution: no slope (0).
GHOST_SLOPE_SIGNS = {"periodic": (1.0, 1.0, 1.0), "wall": (-1.0, 1.0, -1.0), "transmissive": (-1.0, -1.0, -1.0),
                     "inflow": (0.0, 0.0, 0.0), "outflow": (0.0, 0.0, 0.0)}


def _muscl_arrays(reconstruct: bool, pairs, ghosted, scene) -> list:
    """The MUSCL-SPH arrays of the loop: the pairs' x_R - x_L, the particles' gradients of
    (H, u, X) and u, and each ghost's gradient signs; empty without reconstruction (allocated
    only when RECONSTRUCT)."""
    if not reconstruct:
        return [np.zeros(0), np.zeros((0, 4)), np.zeros((0, 3))]
    kinds = (scene.left.kind, scene.right.kind)
    signs = np.array([GHOST_SLOPE_SIGNS[kinds[s]] for s in ghosted.side], dtype=float).reshape(-1, 3)
    return [pairs.geometry.distance.copy(), np.zeros((ghosted.x.size, 4)), signs]


def _operator_name(config) -> str:
    """The run's pair operator; a scheme without the key (a third-party one) keeps renormalise."""
    if config.operator is not None:
        return config.operator
    return "renormalised" if config.renormalise else "sph"


def _particle_quality(pairs, ghosted) -> dict:
    """The operator's closure and consistency defects at the real particles (row columns
    ``diag_closure_defect``, ``diag_consistency_defect``)."""
    real = np.zeros(ghosted.x.size, dtype=bool)
    real[ghosted.real] = True
    closure, consistency = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)
    return {"closure_defect": closure, "consistency_defect": consistency}


def simulate_cells(config, scene: Scene, registry, reconstruction: bool = False, fwave: str | None = None) -> RunResult:
    """A finite-volume scheme on n cells with one ghost cell per side: hydrostatic upwind
    (spec section 5); with ``reconstruction``, the hydrostatic reconstruction of Audusse
    et al. (2004) on (h, hu) with the run's flux (spec section 6); with ``fwave`` =
    "trapezoidal" or "bernoulli", the f-wave scheme with that topography term, second order
    with the run's reconstruction (docs/numerics.md, "Fluctuation (f-wave) schemes")."""
    t0 = time.perf_counter()
    templates = ("_common.py", "_fv_loop.py")
    if fwave is not None:
        plugins, flags = _fwave_plugins(config, registry, fwave)
        flags.update(HX_VARIABLES=False, DRY=bool(scene.dry))
        templates += ("_fwave.py",)
    else:
        plugins, flags = hydrostatic_cell_plugins(config, scene, registry, reconstruction)
    flags["FWAVE"] = fwave is not None
    flags["HYDROSTATIC_RECONSTRUCTION"] = reconstruction
    flags.update(_integrator_flags(config, registry))
    if fwave is None:  # the f-wave schemes' reconstruction is their wave correction (above)
        slope, slope_flags = reconstruction_plugins(config, registry)
        _refuse_one_stage_muscl(config, registry, slope_flags["RECONSTRUCT"])
        plugins.update(slope)
        flags.update(slope_flags)
    a, b = scene.domain.interval
    n = config.n
    xr, dx = cell_centres((a, b), n)
    x = np.concatenate(([xr[0] - dx], xr, [xr[-1] + dx]))
    h0, q0, z0 = scene.initial_state(xr)
    z = np.concatenate(([z0[0]], z0, [z0[-1]]))
    periodic = scene.left.kind == "periodic"
    mirror = np.array([n, 1] if periodic else [1, n], dtype=np.int64)
    if periodic:
        z[0], z[-1] = z0[-1], z0[0]
        x[0], x[-1] = xr[-1] - (b - a), xr[0] + (b - a)
    h = np.concatenate(([0.0], h0, [0.0]))
    q = np.concatenate(([0.0], q0, [0.0]))
    kinds, values = boundary_codes(scene)
    flags.update(thread_flags(config))
    scale = _depth_scale(h0, z0, flags["HX_VARIABLES"])
    t1 = time.perf_counter()

    module = codegen.build(templates, plugins, flags, compiled=config.compiled)
    scratch = [np.zeros(n + 2) for _ in range(4)] + [np.zeros(n + 1) for _ in range(4)] + [np.zeros(n + 2), np.zeros(n + 2)]
    if flags["FWAVE"] and flags["RECONSTRUCT"]:
        scratch += [np.zeros(n + 2), np.zeros(n + 2)]  # the second f-wave speeds' arrays (one Euler stage)
    else:
        scratch += _stage_arrays(config, registry, n + 2)
    muscl = flags["RECONSTRUCT"] and not flags["FWAVE"]
    scratch.append(np.zeros((4, n + 2 if muscl else 0)))  # R: MUSCL's velocities and slopes
    diag = np.zeros(N_DIAG)
    head = [h, q, z, dx, np.array([0, n + 1], dtype=np.int64), mirror, np.array([0, 1], dtype=np.int64), kinds,
            values, np.array([1, n], dtype=np.int64), scene.g, config.cfl]
    args = head + [*_stop(config), DRY_TOL * scale, DEPTH_TOL * scale, config.steady_tol or 0.0,
                   _halvings(config), *scratch, diag]
    _compile(module.fv_run, args, diag)
    t2 = time.perf_counter()
    with loop_threads(config):
        cpu_loop = _drive(module.fv_run, args, len(head) + 2, diag, 2 * n, config.t_end, n)
    t3 = time.perf_counter()

    fields = Fields(xr.copy(), h[1:-1].copy(), q[1:-1].copy(), z0.copy(), np.full(n, dx))
    cost = run_cost(t0, t1, t2, t3, int(diag[0]), n, (n + 1) / n, args, cpu_loop, threads=config.threads)
    return _result(config, scene, fields, diag, cost, 1, h0, np.full(n, dx))


FWAVE_PSI = ("trapezoidal", "bernoulli")


def hydrostatic_cell_plugins(config, scene: Scene, registry, reconstruction: bool) -> tuple[dict, dict]:
    """The plugins by role and the compile-time flags of a hydrostatic cell scheme, 1D or 2D:
    the flux alone on (h, hu) for the hydrostatic reconstruction, otherwise flux, pair average
    and source on the scene's variables."""
    if reconstruction:
        return {"flux": registry.get("flux", config.flux).obj}, {"HX_VARIABLES": False, "DRY": bool(scene.dry)}
    flux, pair, source_entry = _plugins(config, registry)
    return {"flux": flux, "pair_average": pair, "source": source_entry.obj}, _flags(scene, source_entry)


def refuse_second_order_in_2d(config, scene: Scene, scheme_order: str, discretisation: str) -> None:
    """One message for a second-order reconstruction asked of a 2D run (1D only for now)."""
    if (config.reconstruction or "none") != "none":
        raise ConfigError(f"reconstruction = {config.reconstruction!r}: second order ({scheme_order}) is implemented "
                          f"on 1D {discretisation} only; scene {scene.name!r} is 2D: use reconstruction = \"none\"")


def _fwave_plugins(config, registry, psi: str) -> tuple[dict, dict]:
    """The f-wave scheme's roles and flags: the topography term ``psi`` (one of FWAVE_PSI)
    and the run's reconstruction, whose limiter limits the waves of the second-order
    correction (a Lax-Wendroff-type step: one Euler stage only)."""
    if psi not in FWAVE_PSI:
        raise ConfigError(f"f-wave scheme {config.scheme!r}: psi {psi!r} is not one of {', '.join(FWAVE_PSI)}")
    plugins, flags = reconstruction_plugins(config, registry)
    if flags["RECONSTRUCT"] and registry.get("integrator", config.integrator).obj.stages > 1:
        raise ConfigError(f"scheme {config.scheme!r}: reconstruction = {config.reconstruction!r} is the wave-propagation "
                          f"correction, second order in one Euler stage; integrator {config.integrator!r} is not "
                          "allowed with it (use integrator = \"euler\", or reconstruction = \"none\" with any integrator)")
    flags["PSI_BERNOULLI"] = psi == "bernoulli"
    return plugins, flags


def _refuse_one_stage_muscl(config, registry, second_order: bool) -> None:
    """A reconstruction needs an integrator of order 2 or more: with the Euler step the scheme
    is first order in time, and is unstable on smooth flows (docs/numerics.md, "Second order
    on cells")."""
    integrator = registry.get("integrator", config.integrator)
    if second_order and integrator.properties["order"] < 2:
        raise ConfigError(f"run: reconstruction = {config.reconstruction!r} is second order in space, but integrator = "
                          f"{config.integrator!r} is of order {integrator.properties['order']}; set integrator = "
                          "\"ssp-rk2\" (or \"ssp-rk3\"), or reconstruction = \"none\"")


def neighbour_layout(nb) -> dict:
    """Compile-time facts of the neighbour lists that let the loop skip work.

    NB_WIDTH: the number of pairs of every particle when it is the same for all (any
    lattice), so that the neighbour loop unrolls; 0 otherwise. NEAREST_LATTICE: real
    particle r's pairs are r and r + 1 (nearest neighbours on a lattice), so the pair index
    needs no lookup. Both are read from the lists, never assumed from the configuration.
    """
    counts = np.diff(nb.ptr)
    width = int(counts[0]) if counts.size and np.all(counts == counts[0]) else 0
    nearest = width == 2 and np.array_equal(nb.pair, np.arange(counts.size).repeat(2) + np.tile([0, 1], counts.size))
    return {"NB_WIDTH": width, "NEAREST_LATTICE": bool(nearest)}


def _halvings(config) -> int:
    return -1 if config.max_dt_halvings is None else config.max_dt_halvings


def _stop(config) -> tuple[float, int, int]:
    """(t_end, max_steps, stop_step) for the loop: a fixed number of steps ignores t_end;
    stop_step is set by :func:`_drive` for each chunk."""
    return (math.inf, config.steps, 0) if config.steps else (config.t_end, config.max_steps, 0)


CHUNK_WORK = 5e7  # pair-steps per call of the loop: about a second
STATUS_EVERY = 5.0  # seconds between status lines of a long run


def _drive(loop, args, stop_index, diag, work_per_step, t_end, n) -> float:
    """Call the compiled loop in chunks until it stops, logging a status line now and then;
    return the process CPU time it took (unlike wall time, not inflated by other processes).

    Returning to Python between chunks lets Ctrl-C through and reports progress, at a cost
    of one call per ~1e8 pair-steps.
    """
    chunk = max(1, int(CHUNK_WORK / max(work_per_step, 1.0)))
    started = last = time.perf_counter()
    cpu_started = time.process_time()
    while True:
        args[stop_index] = int(diag[0]) + chunk
        loop(*args)
        if int(diag[2]) != 0:
            return time.process_time() - cpu_started
        now = time.perf_counter()
        if now - last >= STATUS_EVERY:
            last = now
            steps, t = int(diag[0]), float(diag[1])
            percent = f"{100 * t / t_end:.1f} %" if math.isfinite(t_end) else f"step {steps}"
            LOG.info("t = %.6g (%s), dt = %.3g, %.1f ns per particle-step", t, percent, float(diag[10]),
                     1e9 * (now - started) / (n * max(steps, 1)))


def _compile(loop, args, diag) -> None:
    """Compile (or load from the disk cache) the loop for these argument types, so that the
    time loop's wall time excludes it."""
    if isinstance(loop, numba.core.registry.CPUDispatcher):
        loop.compile(tuple(numba.typeof(a) for a in args))
    diag[:] = 0.0


def kernel_derivative(kernel, h_len: float, dim: int, compiled: bool):
    """dW/dr of the kernel with smoothing length h_len, vectorised over r (compiled)."""
    c = kernel.normalisation[dim] / h_len ** (dim + 1)
    module = codegen.build(("_kernel.py",), {"dtheta": kernel.dtheta}, {}, compiled=compiled)

    def dkernel(r):
        out = np.empty_like(r)
        module.kernel_derivative(r, h_len, c, out)
        return out

    return dkernel


def run_cost(t0, t1, t2, t3, steps, n, pairs_per_particle, loop_args, cpu_loop=math.nan, threads=1) -> dict:
    """Wall times (setup, compilation or cache load, time loop), the time loop's process CPU
    time (of all its threads), cost per particle-step, the memory the loop works on (every
    array it is given), the process's peak memory, and the threads the loop ran on."""
    loop = t3 - t2
    memory = sum(a.nbytes for a in loop_args if isinstance(a, np.ndarray))
    return {"steps": steps, "wall_setup": t1 - t0, "wall_compile": t2 - t1, "wall_loop": loop,
            "wall_total": t3 - t0, "cpu_loop": cpu_loop, "ns_per_particle_step": 1e9 * loop / (n * steps) if steps else math.nan,
            "pairs_per_particle": pairs_per_particle, "memory_mb": memory / 2**20,
            "max_rss_mb": max_rss_mb(), "loop_threads": threads}


def max_rss_mb() -> float:
    """The process's peak resident memory so far (MB): an upper bound of this run's peak (a
    worker process also holds the runs before it)."""
    try:
        import resource
    except ImportError:  # not on POSIX
        return math.nan
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _result(config, scene, fields, diag, cost, offset, h0, volume) -> RunResult:
    status_code = int(diag[2])
    ok = status_code == 1 or (status_code == 4 and config.steps is not None)
    fail_x = float(fields.x[int(diag[3]) - offset]) if not ok and status_code in (2, 3) else None
    reason = STATUS_REASONS.get(status_code, f"unknown status {status_code}")
    if status_code == 3:  # where and when, and what would have hidden it
        reason = (f"negative depth at x = {fail_x:.6g}, t = {float(diag[1]):.6g} after {int(diag[4])} time-step "
                  f"halvings (max_dt_halvings = {config.max_dt_halvings})")
    result = finished_result(config, scene, fields, cost, ok=ok, t_reached=float(diag[1]), h0=h0, volume=volume,
                             reason=reason, fail_x=fail_x, boundary_mass=float(diag[7]),
                             metrics={"residual": float(diag[11])})
    result.diagnostics.update(dt_reductions=int(diag[4]), clamped_depths=int(diag[8]),
                              dt_min=float(diag[9]) if diag[0] else math.nan, dt_max=float(diag[10]))
    return result


def finished_result(config, scene, fields, cost, *, ok, t_reached, h0, volume, reason="", fail_x=None,
                    boundary_mass=0.0, metrics=None) -> RunResult:
    """The result of a finished or failed run: status, mass balance (the mass change less
    ``boundary_mass``, what entered through the boundaries, relative to the initial mass;
    NaN for ``boundary_mass=None``), the scheme's own ``metrics``, and the errors against
    the scene's exact solution."""
    result = RunResult(config=config.as_dict(), status="ok" if ok else "failed", reason=reason,
                       t_reached=t_reached, cost=cost)
    if not ok:
        result.fail_time = t_reached
        result.fail_x = fail_x
    mass0 = float(np.sum(volume * h0))
    mass1 = float(np.sum(fields.volume * fields.h))
    known = mass0 and boundary_mass is not None
    result.metrics["mass_balance"] = (mass1 - mass0 - boundary_mass) / mass0 if known else math.nan
    result.metrics.update(metrics or {})
    result.fields = fields
    if ok and scene.exact is not None:
        result.metrics.update(errors_against_exact(scene, fields, result.t_reached))
    return result
