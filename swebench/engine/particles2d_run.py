"""The hybrid SPH-FV scheme ``sph-wb`` on 2D particles (docs/numerics.md, "The hybrid scheme in
two dimensions").

The set-up is ``particles2d``'s (lattice, ghosts one support radius deep, cKDTree pairs, the
run's pair operator); this module turns it into the arrays of the loop template
``_sph2d_loop.py`` (every 1D flux in the pair's normal direction through ``_rotated_flux.py``,
the X-bar average and the source per component of the vector weights w_j grad W_ij), runs it
with the 1D simulator's driver and returns a result with the particles' positions.
"""

from __future__ import annotations

import time

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.geometry import coordinates, point_label
from swebench.core.result import Fields
from swebench.core.scene import Scene
from swebench.engine import codegen, particles2d
from swebench.engine.cells2d import edge_codes
from swebench.engine.particles import ParticleSet, apply_operator
from swebench.engine.simulate import (DEPTH_TOL, DRY_TOL, N_DIAG, STATUS_REASONS, _compile, _depth_scale, _drive,
                                      _flags, _halvings, _integrator_flags, _operator_name, _particle_quality,
                                      _plugins, _stop, finished_result, loop_threads, refuse_second_order_in_2d,
                                      run_cost, thread_flags)

TEMPLATES = ("_common.py", "_rotated_flux.py", "_sph2d_loop.py")
#: The run key ``layout`` on 2D particles: the lattice, and whether ``jitter`` applies (in 1D
#: jitter applies to "jittered" only, as here to the square lattice).
LAYOUTS_2D = {"uniform": ("square", False), "jittered": ("square", True), "hexagonal": ("hexagonal", True)}


#: The frames of the X-bar components: "gradient" (the scheme's: at +-45 degrees to D), "axes"
#: (x and y; round-off grows where D's component vanishes: kept to measure it).
XBAR_FRAMES = ("gradient", "axes")


def simulate_particles_2d(config, scene: Scene, registry, particles: ParticleSet | None = None,
                          xbar_frame: str = "gradient"):
    """``sph-wb`` on the scene's box: n particles along its longest side on the run's layout
    (or the given real ``particles``, e.g. a rotated lattice, with their volumes), any kernel
    with a 2D normalisation, flux, pair and X-bar averages, source, operator and integrator;
    the X-bar average and the source per component of ``xbar_frame`` (one of XBAR_FRAMES)."""
    if xbar_frame not in XBAR_FRAMES:
        raise ConfigError(f"xbar_frame {xbar_frame!r} is unknown; allowed: {', '.join(XBAR_FRAMES)}")
    if scene.dimension != 2:
        raise ConfigError(f"simulate_particles_2d: scene {scene.name!r} is {scene.dimension}D, not 2D")
    refuse_second_order_in_2d(config, scene, "MUSCL-SPH", "particles")
    t0 = time.perf_counter()
    plugins, flags = _plugins_2d(config, scene, registry)
    flags["XBAR_FRAME_GRADIENT"] = xbar_frame == "gradient"
    kernel = registry.get("kernel", config.kernel).obj
    edges = {name: side.kind for name, side in zip(particles2d.EDGES, scene.boundaries)}
    if particles is None:
        particles = _lattice(config, scene, edges)
    h_len = config.h_ratio * particles.spacing
    radius = kernel.support * h_len
    ghosted = particles2d.with_ghosts(particles, scene.domain, edges, radius)
    pairs = particles2d.build_pairs(ghosted, particles2d.kernel_derivative(kernel, h_len, config.kernel), radius)
    # The operator's coefficients before every sum, as in 1D: the lake at rest stays exact.
    operator = registry.get("operator", _operator_name(config)).obj
    pairs = apply_operator(operator, pairs, ghosted, periodic=False)
    defects = _particle_quality(pairs, ghosted)
    n = particles.positions.shape[0]
    h0, hu0, hv0, z0 = scene.initial_state(*coordinates(particles.positions))
    U = np.zeros((3, ghosted.positions.shape[0]))
    U[0, :n], U[1, :n], U[2, :n] = h0, hu0, hv0
    z = np.concatenate((z0, z0[ghosted.mirror]))  # a ghost's topography is its particle's
    nb_ptr, nb, nb_w = neighbour_entries(pairs, n)
    flags["NB_WIDTH"] = uniform_width(nb_ptr)
    S = fixed_sums(pairs, z, ghosted.positions.shape[0])
    ghost_pair, ghost_weight = inflow_pairs(pairs, ghosted, n)
    _, values = edge_codes(scene)
    scale = _depth_scale(h0, z0, flags["HX_VARIABLES"])
    t1 = time.perf_counter()

    module = codegen.build(TEMPLATES, plugins, flags, compiled=config.compiled)
    size = ghosted.positions.shape[0]
    P, NEW = np.zeros((6, size)), np.zeros((3, size))
    START = np.zeros((3, size if flags["STAGES"] > 1 else 0))
    diag = np.zeros(N_DIAG)
    index = index_dtype(2 * pairs.left.size + 1)
    normal = pairs.geometry.normal
    head = [U, z, n, pairs.left, pairs.right, normal[:, 0].copy(), normal[:, 1].copy(), np.zeros((pairs.left.size, 5)),
            ghosted.ghost,
            ghosted.mirror, ghosted.kind.astype(np.int64), ghosted.edge.astype(np.int64), values, ghost_pair,
            ghost_weight, nb_ptr.astype(index), nb.astype(index), nb_w, S, scene.g, config.cfl]
    args = head + [*_stop(config), DRY_TOL * scale, DEPTH_TOL * scale, config.steady_tol or 0.0,
                   _halvings(config), P, NEW, START, diag]
    n_pairs = pairs.left.size
    with loop_threads(config):
        _compile(module.sph2d_run, args, diag)
        t2 = time.perf_counter()
        cpu_loop = _drive(module.sph2d_run, args, len(head) + 2, diag, n_pairs + size, config.t_end, n)
    t3 = time.perf_counter()

    positions = particles.positions.copy()
    fields = Fields(positions[:, 0].copy(), U[0, :n].copy(), U[1, :n].copy(), z0.copy(), particles.volume.copy(),
                    hv=U[2, :n].copy(), positions=positions)
    cost = run_cost(t0, t1, t2, t3, int(diag[0]), n, n_pairs / n, args, cpu_loop, threads=config.threads)
    result = _result(config, scene, fields, diag, cost, h0)
    result.diagnostics.update(defects)
    if flags["HX_VARIABLES"]:
        result.diagnostics["xbar_outside_range"] = int(diag[5])
        result.diagnostics["xbar_max_excursion"] = float(diag[6])
    return result


def _plugins_2d(config, scene, registry) -> tuple[dict, dict]:
    """The plugin functions by role and the compile-time flags of the 2D particle loop."""
    flux, pair, source_entry = _plugins(config, registry)
    plugins = {"flux": flux, "pair_average": pair, "xbar_average": registry.get("average", config.xbar_average).obj,
               "source": source_entry.obj}
    flags = _flags(scene, source_entry)
    flags.update(_integrator_flags(config, registry))
    flags.update(thread_flags(config))
    return plugins, flags


def _lattice(config, scene, edges) -> ParticleSet:
    """The run's particle set: ``layout`` "uniform" (square lattice), "jittered" (the square
    lattice moved by ±jitter Δx) or "hexagonal" (jittered too if jitter > 0)."""
    if config.layout not in LAYOUTS_2D:
        raise ConfigError(f"layout {config.layout!r} on 2D particles (scene {scene.name!r}) is unknown; allowed: "
                          f"{', '.join(LAYOUTS_2D)}")
    lattice, jitters = LAYOUTS_2D[config.layout]
    jitter = (config.jitter or 0.0) if jitters else 0.0
    return particles2d.lattice(scene.domain, config.n, lattice, jitter, config.seed, particles2d.periodic_axes(edges))


def neighbour_entries(pairs, n_real: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each real particle's neighbour entries, ordered by the other particle (CSR): (ptr, entry,
    w) with entry = 2 p + side, side 0 where the particle is pair p's L and 1 where it is its
    R, and the signed coefficient w = c_left at L, -c_right at R (the weight of the pair's
    normal fluxes, given in the direction n_LR). The normal and the other particle are the
    pair's (pair_rows, pl, pr)."""
    index = np.arange(pairs.left.size)
    owner = np.concatenate((pairs.left, pairs.right))
    other = np.concatenate((pairs.right, pairs.left))
    entry = np.concatenate((2 * index, 2 * index + 1))
    weight = np.concatenate((pairs.c_left, -pairs.c_right))
    keep = owner < n_real
    order = np.lexsort((other[keep], owner[keep]))
    counts = np.bincount(owner[keep], minlength=n_real)
    ptr = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    return ptr, entry[keep][order].astype(np.int64), weight[keep][order]


def uniform_width(ptr: np.ndarray) -> int:
    """NB_WIDTH: the entries of every real particle when it is the same for all (a lattice with
    ghosts that continue it), so that the compiled neighbour loop unrolls; 0 otherwise."""
    counts = np.diff(ptr)
    return int(counts[0]) if counts.size and np.all(counts == counts[0]) else 0


#: The largest count that 32-bit indices number (entries are 2 p + side).
INT32_LIMIT = 2**31 - 1


def index_dtype(entries: int):
    """int32 for the neighbour pointers and entries where every one fits (half the memory of
    int64), int64 otherwise. (The pair ends stay int64: 32-bit ones made the pair pass
    slower, measured: docs/numerics.md, section 19.)"""
    return np.int32 if entries <= INT32_LIMIT else np.int64


def fixed_sums(pairs, z: np.ndarray, size: int) -> np.ndarray:
    """(7, size): per particle sum_j c_ij n_ij (2), sum_j |c_ij n_ij,k| (2),
    sum_j c_ij (Z_j - Z_i) n_ij (2), the 1D pair_moments per component, and sum_j |c_ij| (the
    X-bar guard's scale in a frame that is not the axes')."""
    S = np.zeros((7, size))
    normal = pairs.geometry.normal
    dz = z[pairs.right] - z[pairs.left]
    for end, c, sign in ((pairs.left, pairs.c_left, 1.0), (pairs.right, pairs.c_right, -1.0)):
        vector = sign * c[:, None] * normal  # c_ij n_ij at this end
        for k in range(2):
            np.add.at(S[k], end, vector[:, k])
            np.add.at(S[2 + k], end, np.abs(vector[:, k]))
            np.add.at(S[4 + k], end, sign * dz * vector[:, k])
        np.add.at(S[6], end, np.abs(c))
    return S


def inflow_pairs(pairs, ghosted, n_real: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of a real particle with a ghost, and the weight of each in the mass rate
    into the real set: -2 V_i w_i (X G_h)_p, w_i the pair's signed coefficient at the real
    particle i (+c_left at L, -c_right at R)."""
    left_ghost = pairs.left >= n_real
    right_ghost = pairs.right >= n_real
    index = np.nonzero(left_ghost ^ right_ghost)[0]
    volume = ghosted.volume
    weight = np.where(left_ghost[index], -2.0 * volume[pairs.right[index]] * -pairs.c_right[index],
                      -2.0 * volume[pairs.left[index]] * pairs.c_left[index])
    return index.astype(np.int64), weight


def _result(config, scene, fields, diag, cost, h0):
    """As simulate._result, with the failing particle's (x, y) in the reason."""
    status_code = int(diag[2])
    ok = status_code == 1 or (status_code == 4 and config.steps is not None)
    fail_x = where = None
    if not ok and status_code in (2, 3):
        i = int(diag[3])
        fail_x, where = float(fields.positions[i, 0]), point_label(fields.coordinates, i)
    reason = STATUS_REASONS.get(status_code, f"unknown status {status_code}")
    if status_code == 3:
        reason = (f"negative depth at {where}, t = {float(diag[1]):.6g} after {int(diag[4])} time-step "
                  f"halvings (max_dt_halvings = {config.max_dt_halvings})")
    elif status_code == 2:
        reason = f"{reason} at {where}, t = {float(diag[1]):.6g}"
    result = finished_result(config, scene, fields, cost, ok=ok, t_reached=float(diag[1]), h0=h0,
                             volume=fields.volume, reason=reason, fail_x=fail_x, boundary_mass=float(diag[7]),
                             metrics={"residual": float(diag[11])})
    result.diagnostics.update(dt_reductions=int(diag[4]), clamped_depths=int(diag[8]),
                              dt_min=float(diag[9]) if diag[0] else float("nan"), dt_max=float(diag[10]))
    return result
