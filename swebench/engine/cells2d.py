"""The finite-volume schemes on 2D Cartesian cells (docs/numerics.md, "Two dimensions on cells").

The hydrostatic upwind scheme (Berthon & Foucher 2012) and the hydrostatic reconstruction
(Audusse et al. 2004), dimension by dimension, with the 1D flux, pair-average and source
plugins applied in each face's direction (``_rotated_flux.py``). The same scheme names run
here when the scene is 2D (``plugins/schemes.py``); everything else is the 1D simulator's:
the compile-time flags, the integrator's weights, the chunked driver and the result.
"""

from __future__ import annotations

import time

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.result import Fields
from swebench.core.scene import BOUNDARY_KINDS, Scene, cell_grid
from swebench.engine import codegen, memory
from swebench.engine.simulate import (DEPTH_TOL, DRY_TOL, N_DIAG, STATUS_REASONS, _compile, _depth_scale, _drive,
                                      _halvings, _integrator_flags, _stop, finished_result,
                                      hydrostatic_cell_plugins, loop_threads, refuse_second_order_in_2d, run_cost,
                                      thread_flags)

TEMPLATES = ("_common.py", "_rotated_flux.py", "_fv2d_loop.py")


def simulate_cells_2d(config, scene: Scene, registry, reconstruction: bool = False):
    """A finite-volume scheme on the scene's box: n cells along its longest side, one ghost
    layer per edge, hydrostatic upwind or (``reconstruction``) hydrostatic reconstruction."""
    if scene.dimension != 2:
        raise ConfigError(f"simulate_cells_2d: scene {scene.name!r} is {scene.dimension}D, not 2D")
    refuse_second_order_in_2d(config, scene, "MUSCL", "cells")
    t0 = time.perf_counter()
    plugins, flags = hydrostatic_cell_plugins(config, scene, registry, reconstruction)
    flags["HYDROSTATIC_RECONSTRUCTION"] = reconstruction
    flags.update(_integrator_flags(config, registry))
    flags.update(thread_flags(config))
    (nx, ny), (dx, dy), (xc, yc) = cell_grid(scene.domain, config.n)
    check_memory_2d(nx, ny, flags["STAGES"], config.n)
    grid = CellGrid(nx, ny, scene)
    x, y = np.meshgrid(xc, yc, indexing="ij")
    h0, hu0, hv0, z0 = scene.initial_state(x.ravel(), y.ravel())
    U = np.zeros((3, grid.size))
    for m, values in enumerate((h0, hu0, hv0)):
        U[m, grid.real] = values
    z = grid.with_ghosts(z0)
    kinds, values = edge_codes(scene)
    scale = _depth_scale(h0, z0, flags["HX_VARIABLES"])
    t1 = time.perf_counter()

    module = codegen.build(TEMPLATES, plugins, flags, compiled=config.compiled)
    stages = flags["STAGES"]
    P, FX, FY, NEW = np.zeros((6, grid.size)), np.zeros((5, grid.size)), np.zeros((5, grid.size)), np.zeros((3, grid.size))
    START = np.zeros((3, grid.size if stages > 1 else 0))
    diag = np.zeros(N_DIAG)
    head = [U, z, nx, ny, dx, dy, kinds, values, scene.g, config.cfl]
    args = head + [*_stop(config), DRY_TOL * scale, DEPTH_TOL * scale, config.steady_tol or 0.0, _halvings(config),
                   P, FX, FY, NEW, START, diag]
    _compile(module.fv2d_run, args, diag)
    t2 = time.perf_counter()
    n_cells = nx * ny
    with loop_threads(config):
        cpu_loop = _drive(module.fv2d_run, args, len(head) + 2, diag, 3 * n_cells, config.t_end, n_cells)
    t3 = time.perf_counter()

    area = np.full(n_cells, dx * dy)
    positions = np.column_stack([x.ravel(), y.ravel()])
    fields = Fields(positions[:, 0].copy(), U[0, grid.real].copy(), U[1, grid.real].copy(), z0.copy(), area,
                    hv=U[2, grid.real].copy(), positions=positions)
    faces_per_cell = ((nx + 1) * ny + nx * (ny + 1)) / n_cells
    cost = run_cost(t0, t1, t2, t3, int(diag[0]), n_cells, faces_per_cell, args, cpu_loop, threads=config.threads)
    return _result(config, scene, fields, diag, cost, grid, h0, area)


def check_memory_2d(nx: int, ny: int, stages: int, n: int) -> None:
    """Refuse, before it allocates, a 2D run whose arrays do not fit in the available memory
    (the runner's check gives the same estimate, ``memory.cell_bytes_2d``; this one also
    guards a direct call of the simulator)."""
    loop = memory.cell_bytes_2d(nx, ny, stages)
    available = memory.available_bytes()
    if available is not None and memory.PEAK_FACTOR * loop > available:
        raise ConfigError(f"run: n = {n} gives {nx} x {ny} cells, which need about "
                          f"{memory.PEAK_FACTOR * loop / 2**20:,.0f} MB, more than the {available / 2**20:,.0f} MB "
                          "of memory available (MemAvailable); use a smaller n")


class CellGrid:
    """The flat layout of the (nx + 2) x (ny + 2) cells (cell (i, j) at i (ny + 2) + j, the
    real ones 1..nx by 1..ny): where the real cells are, and the ghost layer of a field."""

    def __init__(self, nx: int, ny: int, scene: Scene):
        self.nx, self.ny = nx, ny
        self.size = (nx + 2) * (ny + 2)
        i, j = np.meshgrid(np.arange(1, nx + 1), np.arange(1, ny + 1), indexing="ij")
        self.real = (i * (ny + 2) + j).ravel()  # in the order of the real cells (x-major)
        self.periodic = (scene.left.kind == "periodic", scene.bottom.kind == "periodic")

    def with_ghosts(self, real_values: np.ndarray) -> np.ndarray:
        """A field (the topography) on all cells: the ghosts take their mirror's value (the
        cell across a periodic axis, otherwise the edge cell), the corners the nearest real one."""
        inner = real_values.reshape(self.nx, self.ny)
        rows = (inner[-1:], inner, inner[:1]) if self.periodic[0] else (inner[:1], inner, inner[-1:])
        full = np.concatenate(rows, axis=0)
        columns = (full[:, -1:], full, full[:, :1]) if self.periodic[1] else (full[:, :1], full, full[:, -1:])
        return np.concatenate(columns, axis=1).ravel().copy()

    def cell_of(self, k: int) -> int:
        """The index among the real cells of flat cell k."""
        i, j = divmod(int(k), self.ny + 2)
        return (i - 1) * self.ny + (j - 1)


def edge_codes(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The loop's boundary description: kind codes and prescribed values of the edges left,
    right, bottom, top (an inflow's discharge or an outflow's depth)."""
    sides = scene.boundaries
    kinds = np.array([BOUNDARY_KINDS.index(side.kind) for side in sides], dtype=np.int64)
    values = np.array([side.discharge if side.kind == "inflow" else side.depth if side.kind == "outflow" else 0.0
                       for side in sides], dtype=float)
    return kinds, values


def _result(config, scene, fields, diag, cost, grid, h0, area):
    """As simulate._result, with the failing cell's (x, y) in the reason."""
    status_code = int(diag[2])
    ok = status_code == 1 or (status_code == 4 and config.steps is not None)
    fail_x = reason_where = None
    if not ok and status_code in (2, 3):
        cell = grid.cell_of(diag[3])
        x, y = fields.positions[cell]
        fail_x, reason_where = float(x), f"(x, y) = ({x:.6g}, {y:.6g})"
    reason = STATUS_REASONS.get(status_code, f"unknown status {status_code}")
    if status_code == 3:
        reason = (f"negative depth at {reason_where}, t = {float(diag[1]):.6g} after {int(diag[4])} time-step "
                  f"halvings (max_dt_halvings = {config.max_dt_halvings})")
    elif status_code == 2:
        reason = f"{reason} at {reason_where}, t = {float(diag[1]):.6g}"
    result = finished_result(config, scene, fields, cost, ok=ok, t_reached=float(diag[1]), h0=h0, volume=area,
                             reason=reason, fail_x=fail_x, boundary_mass=float(diag[7]),
                             metrics={"residual": float(diag[11])})
    result.diagnostics.update(dt_reductions=int(diag[4]), clamped_depths=int(diag[8]),
                              dt_min=float(diag[9]) if diag[0] else float("nan"), dt_max=float(diag[10]))
    return result
