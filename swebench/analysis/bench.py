"""Benchmarks: what a particle-step costs, how it scales, and what the talk's table costs.

Every number is measured here, on this machine, and printed as CSV so that runs of
different commits can be compared (``swebench bench > before.csv``). Timed unit tests are
not used for performance; this is the place.
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd

from swebench.core.config import RunConfig
from swebench.core.errors import SwebenchError
from swebench.core.scene import cell_grid
from swebench.engine.simulate import max_rss_mb
from swebench.runner import options
from swebench.runner.run import run

SCENE = "goutal-tf"  # a transient over the bump: every branch of the loop is exercised


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def steps_for(n: int, budget: float = 2e7) -> int:
    """Enough steps for a stable timing: about ``budget`` particle-steps, at least 20 steps."""
    return max(20, int(budget / n))


def step_cost(registry, scheme: str, n: int, h_ratio: float | None = None, budget: float = 2e7,
              repeat: int = 3, **choices) -> dict:
    """Best-of-``repeat`` cost per particle-step of one scheme (compiled, after a warm-up),
    with the run ``choices`` (e.g. reconstruction, integrator) given."""
    extra = dict(choices, **({"h_ratio": h_ratio} if h_ratio is not None else {}))
    config = RunConfig(scene=SCENE, scheme=scheme, n=n, steps=steps_for(n, budget), **extra)
    run(RunConfig(scene=SCENE, scheme=scheme, n=min(n, 200), steps=5, **extra), registry)  # compile/load once
    best = None
    for _ in range(repeat):
        result = run(config, registry)
        if not result.ok:
            raise RuntimeError(f"benchmark run failed: {result.reason}")
        if best is None or result.cost["ns_per_particle_step"] < best.cost["ns_per_particle_step"]:
            best = result
    cost = best.cost
    return {"benchmark": "step_cost", "scheme": scheme, "n": n, "h_ratio": h_ratio or "",
            "pairs_per_particle": round(cost["pairs_per_particle"], 3), "steps": cost["steps"],
            "ns_per_particle_step": cost["ns_per_particle_step"], "wall_setup": cost["wall_setup"],
            "memory_mb": cost["memory_mb"], "max_rss_mb": cost["max_rss_mb"],
            **({"choices": " ".join(f"{k}={v}" for k, v in sorted(choices.items()))} if choices else {})}


def _bump(n: int):
    a, b = 0.0, 25.0
    dx = (b - a) / n
    x = a + (np.arange(n) + 0.5) * dx
    z = np.where((x > 8) & (x < 12), 0.2 - 0.05 * (x - 10) ** 2, 0.0)
    return dx, z


#: Which hand-fused loop each built-in scheme (with its defaults) is measured against.
FUSED_FOR = {"hydrostatic-upwind": "hand-fused hydrostatic-upwind", "sph-wb": "hand-fused sph-wb nearest"}
#: Built-in schemes timed without a fused loop of their own.
OTHER_SCHEMES = ("hydrostatic-reconstruction",)
#: ``--orders``: each scheme's first-order step against its second-order one (MUSCL needs a
#: two-stage integrator; the f-wave schemes' limited waves are second order in one Euler stage).
ORDER_PAIRS = {"hydrostatic-upwind": {"reconstruction": "mc", "integrator": "ssp-rk2"},
               "hydrostatic-reconstruction": {"reconstruction": "mc", "integrator": "ssp-rk2"},
               "sph-wb": {"reconstruction": "mc", "integrator": "ssp-rk2"},
               "fwave": {"reconstruction": "mc"}, "fwave-bernoulli": {"reconstruction": "mc"}}
#: ``--orders``: first-order schemes without a second-order variant, timed for the table.
FIRST_ORDER_ONLY = ("sph-fwave", "sph-fwave-bernoulli")


def order_costs(registry, n: int, budget: float) -> list[dict]:
    """Rows ``order_cost``: each scheme at first order (Euler) and at second order, with the
    second-order step's cost relative to the first-order one (``ratio_to_first_order``)."""
    rows = []
    for scheme, second in ORDER_PAIRS.items():
        first = dict(step_cost(registry, scheme, n, budget=budget), benchmark="order_cost", order=1)
        other = dict(step_cost(registry, scheme, n, budget=budget, **second), benchmark="order_cost", order=2)
        other["ratio_to_first_order"] = other["ns_per_particle_step"] / first["ns_per_particle_step"]
        rows += [first, other]
    for scheme in FIRST_ORDER_ONLY:
        rows.append(dict(step_cost(registry, scheme, n, budget=budget), benchmark="order_cost", order=1))
    return rows


def fused_reference_cost(n: int, budget: float = 2e7, repeat: int = 3, scheme: str = "hydrostatic-upwind") -> dict:
    """Cost per particle-step of a hand-fused loop of the same first-order scheme (HLL on W,
    the scheme's default source and averages, the bump's boundaries; for sph-wb the cubic
    spline with h = dx, nearest neighbours): the floor a plugin-composed loop is measured
    against."""
    from swebench.engine.fused import fused_hydrostatic_upwind, fused_sph_nearest

    dx, z = _bump(n)
    if scheme == "sph-wb":
        w = 0.5 / dx  # dx W'(-dx) of the cubic spline with h = dx
        def loop(h, q, steps):
            fused_sph_nearest(h, q, z, -w, w, steps, 9.81, 0.45, 1.53, 0.66)
    else:
        def loop(h, q, steps):
            fused_hydrostatic_upwind(h, q, z, dx, steps, 9.81, 0.45, 1.53, 0.66)
    steps = steps_for(n, budget)
    best = math.inf
    loop(np.maximum(0.66 - z, 0.0), np.zeros(n), 5)
    for _ in range(repeat):
        h, q = np.maximum(0.66 - z, 0.0), np.zeros(n)
        start = time.perf_counter()
        loop(h, q, steps)
        best = min(best, time.perf_counter() - start)
    return {"benchmark": "fused_reference", "scheme": FUSED_FOR[scheme], "n": n, "h_ratio": "",
            "pairs_per_particle": 1.0, "steps": steps, "ns_per_particle_step": 1e9 * best / (n * steps),
            "wall_setup": 0.0, "memory_mb": 5 * n * 8 / 2**20, "max_rss_mb": max_rss_mb()}


#: The 2D rows' scene: LeVeque's pulse over the elliptic hump (a 2:1 box, n cells along x):
#: after the first steps both axes' fluxes and sources work, as in the fused 2D loop.
SCENE_2D = "leveque-hump-2d"
#: ``--schemes-2d``'s default; a particle scheme with a 2D loop (sph-wb) takes the same rows.
SCHEMES_2D = ("hydrostatic-upwind", "hydrostatic-reconstruction")
#: Which hand-fused 2D loop each scheme is measured against.
FUSED_2D_FOR = {"hydrostatic-upwind": "hand-fused hydrostatic-upwind 2d"}


def fused_2d_state(registry, n: int):
    """The fused 2D loop's fields for SCENE_2D at n cells along its longest side: h, qx, qy, z
    as (nx + 2, ny + 2) arrays whose ghosts copy the edge cells, and dx, dy, g."""
    from swebench.core.scene import cell_grid

    scene = registry.get("scene", SCENE_2D).obj
    (nx, ny), (dx, dy), (xc, yc) = cell_grid(scene.domain, n)
    x, y = np.meshgrid(xc, yc, indexing="ij")
    fields = scene.initial_state(x.ravel(), y.ravel())
    h, qx, qy, z = (np.pad(np.asarray(a, dtype=float).reshape(nx, ny), 1, mode="edge") for a in fields)
    return h, qx, qy, z, dx, dy, scene.g


def per_pair(row: dict) -> float:
    """ns per pair (face) and step of a step-cost row."""
    return row["ns_per_particle_step"] / row["pairs_per_particle"]


def fused_reference_cost_2d(registry, n: int, budget: float = 2e7, repeat: int = 3) -> dict:
    """Cost per cell-step of the hand-fused 2D hydrostatic upwind loop on SCENE_2D (n cells
    along x, cfl 0.45): the 2D floor, as :func:`fused_reference_cost` is the 1D one."""
    from swebench.engine.fused import fused_hydrostatic_upwind_2d

    h, qx, qy, z, dx, dy, g = fused_2d_state(registry, n)
    nx, ny = h.shape[0] - 2, h.shape[1] - 2
    cells = nx * ny
    steps = steps_for(cells, budget)
    fused_hydrostatic_upwind_2d(h.copy(), qx.copy(), qy.copy(), z, dx, dy, 2, g, 0.45)  # compile/load once
    best = math.inf
    for _ in range(repeat):
        state = h.copy(), qx.copy(), qy.copy()
        start = time.perf_counter()
        fused_hydrostatic_upwind_2d(*state, z, dx, dy, steps, g, 0.45)
        best = min(best, time.perf_counter() - start)
    faces = ((nx + 1) * ny + nx * (ny + 1)) / cells
    row = {"benchmark": "fused_reference_2d", "scheme": FUSED_2D_FOR["hydrostatic-upwind"], "dimension": 2, "n": n,
           "cells": cells, "h_ratio": "", "pairs_per_particle": faces, "steps": steps,
           "ns_per_particle_step": 1e9 * best / (cells * steps), "wall_setup": 0.0,
           "memory_mb": 19 * (nx + 2) * (ny + 2) * 8 / 2**20, "max_rss_mb": max_rss_mb()}
    row["ns_per_pair_step"] = per_pair(row)
    return row


def step_cost_2d(registry, scheme: str, n: int, budget: float = 2e7, repeat: int = 3) -> list[dict]:
    """The generated 2D loop of ``scheme`` on SCENE_2D at n along x (row ``step_cost_2d``,
    per cell or particle and step, and per pair), and the same scheme's 1D loop on the 1D
    bench scene with as many cells or particles (row ``step_cost_1d``): the 2D row's
    ``ratio_2d_to_1d_per_pair`` is what a pair costs in 2D over what it costs in 1D."""
    config = RunConfig(scene=SCENE_2D, scheme=scheme, n=n, steps=5)
    try:
        probe = run(config, registry)  # compile or load once; its size gives the steps
    except SwebenchError as exc:
        raise SwebenchError(f"bench --schemes-2d {scheme}: scheme {scheme!r} cannot run the 2D scene "
                            f"{SCENE_2D!r}: {exc}") from None
    size = probe.fields.h.size
    best = None
    for _ in range(repeat):
        result = run(dataclasses.replace(config, steps=steps_for(size, budget)), registry)
        if not result.ok:
            raise RuntimeError(f"benchmark run failed: {result.reason}")
        if best is None or result.cost["ns_per_particle_step"] < best.cost["ns_per_particle_step"]:
            best = result
    cost = best.cost
    row = {"benchmark": "step_cost_2d", "scheme": scheme, "dimension": 2, "n": n, "cells": size, "h_ratio": "",
           "pairs_per_particle": round(cost["pairs_per_particle"], 3), "steps": cost["steps"],
           "ns_per_particle_step": cost["ns_per_particle_step"], "wall_setup": cost["wall_setup"],
           "memory_mb": cost["memory_mb"], "max_rss_mb": cost["max_rss_mb"]}
    row["ns_per_pair_step"] = cost["ns_per_particle_step"] / cost["pairs_per_particle"]
    line = dict(step_cost(registry, scheme, size, budget=budget, repeat=repeat), benchmark="step_cost_1d",
                dimension=1, cells=size)
    line["ns_per_pair_step"] = per_pair(line)
    row["ratio_2d_to_1d_per_pair"] = row["ns_per_pair_step"] / line["ns_per_pair_step"]
    return [row, line]


def bench_2d(registry, sizes=(50, 100, 200, 400), schemes=SCHEMES_2D, budget: float = 2e7,
             repeat: int = 3) -> list[dict]:
    """The 2D rows at each n: the fused 2D loop, then each scheme's 2D and 1D rows; a scheme
    with a fused 2D loop gets ``ratio_to_fused`` (its cell-step over the fused one's)."""
    rows = []
    for n in sizes:
        fused = fused_reference_cost_2d(registry, n, budget, repeat)
        rows.append(fused)
        for scheme in schemes:
            two, one = step_cost_2d(registry, scheme, n, budget, repeat)
            if scheme in FUSED_2D_FOR:
                two["ratio_to_fused"] = two["ns_per_particle_step"] / fused["ns_per_particle_step"]
            rows += [two, one]
    return rows


#: ``--setup-2d``: particles along each side of the unit square (10^4 ... 10^6 particles), the
#: layouts, and the kernel and h/dx (12 pairs per particle on the square lattice).
SETUP_2D_SIZES = (100, 316, 1000)
SETUP_2D_LAYOUTS = {"square": ("square", 0.0), "hexagonal": ("hexagonal", 0.0), "jittered": ("square", 0.3)}
SETUP_2D_KERNEL, SETUP_2D_H_RATIO = "cubic-spline", 1.5


#: The stages of ``--setup-2d``, in order.
SETUP_2D_STAGES = ("lattice_volumes", "ghosts", "neighbour_search", "pairs")


def _cpu_times() -> tuple[float, float]:
    """(user, system) CPU seconds of this process so far."""
    times = os.times()
    return times.user, times.system


def setup_2d_costs(registry, sizes=SETUP_2D_SIZES, layouts=tuple(SETUP_2D_LAYOUTS), repeat: int = 1) -> list[dict]:
    """Rows ``setup_2d``: the 2D particle set-up of the unit square with walls at n along a
    side, per stage (the lattice and its volumes, the ghosts, the neighbour search, the pairs'
    geometry and kernel coefficients: the functions a 2D particle run calls), in process CPU
    seconds, user + system (``cpu_*``, which other processes inflate far less than wall time)
    and system alone (``sys_*``: mostly first touches of fresh memory, which on a virtual
    machine can cost more than the arithmetic), and wall seconds (``wall_s``: all stages);
    best of ``repeat``."""
    from swebench.core.geometry import Domain
    from swebench.engine import particles2d as p2

    kernel = registry.get("kernel", SETUP_2D_KERNEL).obj
    unit, walls = Domain((0.0, 0.0), (1.0, 1.0)), dict(left="wall", right="wall", bottom="wall", top="wall")
    p2.setup(unit, walls, 10, kernel, SETUP_2D_H_RATIO, jitter=0.1, name=SETUP_2D_KERNEL)  # compile/load once
    rows = []
    for layout in layouts:
        lattice, jitter = SETUP_2D_LAYOUTS[layout]
        for n in sizes:
            best = None
            for _ in range(repeat):
                clock, wall = [_cpu_times()], time.perf_counter()
                particles = p2.run_lattice(unit, n, lattice, jitter, 0, walls)  # the set a run uses
                clock.append(_cpu_times())
                radius = kernel.support * SETUP_2D_H_RATIO * particles.spacing
                ghosted = p2.with_ghosts(particles, unit, walls, radius)
                clock.append(_cpu_times())
                left, right = p2.neighbour_pairs(ghosted.positions, ghosted.is_ghost, radius)
                clock.append(_cpu_times())
                dkernel = p2.kernel_derivative(kernel, SETUP_2D_H_RATIO * particles.spacing, SETUP_2D_KERNEL)
                pairs = p2.kernel_pairs_2d(ghosted.positions, ghosted.volume, left, right, dkernel)
                clock.append(_cpu_times())
                wall = time.perf_counter() - wall
                row = {"benchmark": "setup_2d", "scheme": layout, "dimension": 2, "n": n,
                       "particles": ghosted.real.stop, "ghosts": ghosted.ghost.size,
                       "pairs_per_particle": pairs.left.size / ghosted.real.stop}
                for stage, a, b in zip(SETUP_2D_STAGES, clock, clock[1:]):
                    row[f"cpu_{stage}"] = (b[0] - a[0]) + (b[1] - a[1])
                    row[f"sys_{stage}"] = b[1] - a[1]
                row.update(cpu_s=sum(row[f"cpu_{stage}"] for stage in SETUP_2D_STAGES),
                           sys_s=clock[-1][1] - clock[0][1], wall_s=wall, max_rss_mb=max_rss_mb())
                del particles, ghosted, left, right, pairs
                if best is None or row["cpu_s"] < best["cpu_s"]:
                    best = row
            rows.append(best)
    return rows


def table_wall_time(study_path: Path, jobs: int, cold: bool) -> dict:
    """Wall time of ``swebench table`` in a fresh process (with a fresh cache if ``cold``)."""
    env = dict(os.environ)
    if cold:
        import tempfile

        env["SWEBENCH_CACHE_DIR"] = tempfile.mkdtemp(prefix="swebench-cold-")
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "swebench", "table", str(study_path), "-j", str(jobs),
                          "--format", "csv", "--no-store", "-q"], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if out.returncode != 0:
        raise RuntimeError(f"swebench table failed: {out.stderr.strip()}")
    return {"benchmark": "table_cold" if cold else "table_warm", "scheme": "all", "n": 200, "h_ratio": "",
            "pairs_per_particle": "", "steps": "", "ns_per_particle_step": "", "wall_setup": "",
            "memory_mb": "", "max_rss_mb": "", "wall_s": wall, "jobs": jobs}


#: The peer timed by ``--pyclaw``: PyClaw's first-order f-wave scheme (plugins/peers.py).
PEER = "pyclaw-fwave"


def peer_comparison(registry, n: int = 200) -> list[dict]:
    """PyClaw against both schemes on the transcritical bump: every run through
    :func:`swebench.runner.run.run`, so the same N, CFL, final time and boundaries; best of two."""
    rows = []
    peer_wall = None
    for scheme in (PEER, "hydrostatic-upwind", "sph-wb"):
        run(RunConfig(scene=SCENE, scheme=scheme, n=n, steps=5), registry)  # compile, load or import once
        result = min((run(RunConfig(scene=SCENE, scheme=scheme, n=n), registry) for _ in range(2)),
                     key=lambda r: r.cost["wall_loop"])
        if not result.ok:
            raise SwebenchError(f"the {scheme} run of the PyClaw comparison failed: {result.reason}")
        cost = result.cost
        row = {"benchmark": "peer" if scheme == PEER else "versus_peer", "scheme": scheme, "n": n,
               "steps": cost["steps"], "ns_per_particle_step": cost["ns_per_particle_step"],
               "wall_s": cost["wall_loop"], "cpu_s": cost.get("cpu_loop", ""), "l2_q": result.metrics["l2_q"]}
        if scheme == PEER:
            peer_wall = cost["wall_loop"]
        else:
            row["speedup_over_peer"] = peer_wall / cost["wall_loop"]
        rows.append(row)
    return rows


def progress_line(row: dict) -> str:
    """One measurement as the progress line of ``swebench bench`` says it."""
    parts = [row["benchmark"], str(row.get("scheme", "")), f"n={row.get('n', '')}"]
    if row.get("h_ratio", ""):
        parts.append(f"h/dx={row['h_ratio']}")
    ns, wall = row.get("ns_per_particle_step", ""), row.get("wall_s", "")
    if row["benchmark"] == "setup_2d":
        return " ".join(parts + [f"{row['particles']} particles", f"{row['cpu_s']:.3g} s CPU",
                                 f"({row['sys_s']:.3g} s system)", f"{row['wall_s']:.3g} s wall"])
    if isinstance(ns, (int, float)) and row.get("dimension") == 2:
        parts.append(f"{ns:.4g} ns per cell-step, {row['ns_per_pair_step']:.4g} ns per pair-step")
    elif isinstance(ns, (int, float)):
        parts.append(f"{ns:.4g} ns per particle-step")
    elif isinstance(wall, (int, float)):
        parts.append(f"{wall:.4g} s")
    return " ".join(parts)


def run_benchmarks(registry, sizes=(100, 200, 400, 1600, 6400), neighbour_ratios=(1.0, 1.5, 2.0, 3.0),
                   study_path: Path | None = None, jobs: int | None = None, cold: bool = True,
                   budget: float = 2e7, pyclaw: bool = False, order_sizes=(), sizes_2d=(),
                   schemes_2d=SCHEMES_2D, setup_2d=()) -> pd.DataFrame:
    """The benchmark table: step costs per scheme and N, against the fused loop, per h/dx,
    the paper table's wall time (warm, and cold if asked), and the 2D rows at ``sizes_2d``
    (:func:`bench_2d`) and the 2D particle set-up at ``setup_2d`` particles per side."""
    rows = []

    def add(*measured):
        # A line per measurement on stderr: the whole table takes minutes, the CSV goes to stdout.
        for row in measured:
            rows.append(row)
            print(f"bench: {progress_line(row)}", file=sys.stderr, flush=True)

    for n in sizes:
        for scheme in ("hydrostatic-upwind", "sph-wb"):
            add(fused_reference_cost(n, budget, scheme=scheme))
            add(step_cost(registry, scheme, n, budget=budget))
        for scheme in OTHER_SCHEMES:  # no hand-fused loop of their own: ratio to the fused FV loop only
            add(step_cost(registry, scheme, n, budget=budget))
    for ratio in neighbour_ratios:
        add(step_cost(registry, "sph-wb", 200, h_ratio=ratio, budget=budget))
    for n in order_sizes:
        add(*order_costs(registry, n, budget))
    if sizes_2d:
        add(*bench_2d(registry, sizes_2d, schemes_2d, budget))
    if setup_2d:
        add(*setup_2d_costs(registry, setup_2d))
    if pyclaw:
        add(*peer_comparison(registry))
    if study_path is not None:
        jobs = jobs or os.cpu_count() or 1
        add(table_wall_time(study_path, jobs, cold=False))
        if cold:
            add(table_wall_time(study_path, jobs, cold=True))
    df = pd.DataFrame(rows)
    fused = {(r.scheme, r.n): r.ns_per_particle_step for r in df[df.benchmark == "fused_reference"].itertuples()}
    fv_floor = FUSED_FOR["hydrostatic-upwind"]
    # Against the same scheme's fused loop, and against the fused FV loop (the cheaper scheme).
    given = df["ratio_to_fused"] if "ratio_to_fused" in df else pd.Series("", index=df.index)  # the 2D rows'
    df["ratio_to_fused"] = [r.ns_per_particle_step / fused[(FUSED_FOR[r.scheme], r.n)]
                            if r.benchmark == "step_cost" and r.h_ratio == "" and r.scheme in FUSED_FOR
                            else ("" if pd.isna(mine) else mine) for r, mine in zip(df.itertuples(), given)]
    df["ratio_to_fused_fv"] = [r.ns_per_particle_step / fused[(fv_floor, r.n)]
                               if r.benchmark == "step_cost" and r.h_ratio == "" else "" for r in df.itertuples()]
    df["commit"] = commit()
    df["machine"] = machine()
    df["numba"] = numba.__version__
    return df


def scheme_names(text: str) -> tuple[str, ...]:
    """``--schemes-2d``: scheme names separated by commas."""
    names = tuple(part.strip() for part in text.split(",") if part.strip())
    if not names:
        import argparse

        raise argparse.ArgumentTypeError(f"expected scheme names separated by commas, got {text!r}")
    return names


def configure_parser(p) -> None:
    p.add_argument("--sizes", type=options.sizes, default=(100, 200, 400, 1600, 6400), metavar="N,N,...",
                   help="particle counts (default 100,200,400,1600,6400)")
    p.add_argument("--full", action="store_true", help="also N = 25600 ... 1000000 (slow)")
    p.add_argument("--table", metavar="STUDY.toml", default="studies/paper_table.toml",
                   help="study whose wall time is measured in a fresh process (default studies/paper_table.toml)")
    p.add_argument("--no-cold", action="store_true", help="skip the cold-start (empty cache) table timing")
    options.add_jobs_option(p)
    p.add_argument("--pyclaw", action="store_true",
                   help="also time the peer scheme pyclaw-fwave on the transcritical bump (optional extra [pyclaw])")
    p.add_argument("--orders", action="store_true",
                   help="also time each scheme's first- and second-order step at every size (rows order_cost, with "
                        "ratio_to_first_order)")
    p.add_argument("--budget", type=float, default=2e7, metavar="PARTICLE_STEPS",
                   help="particle-steps per timing (default 2e7)")
    p.add_argument("--dimension", choices=("1", "2", "all"), default="1",
                   help="which rows: 1 (default: the 1D rows and the table), 2 (the 2D rows only: fused 2D loop, "
                        "each --schemes-2d in 2D and in 1D at as many cells, per pair), or all")
    p.add_argument("--sizes-2d", type=options.sizes, default=(50, 100, 200, 400), metavar="N,N,...",
                   help=f"cells along the longest side of {SCENE_2D} for the 2D rows (default 50,100,200,400; "
                        "--full adds 800,1414: 10^6 cells)")
    p.add_argument("--schemes-2d", type=scheme_names, default=SCHEMES_2D, metavar="NAME,NAME,...",
                   help=f"schemes timed in 2D (default {','.join(SCHEMES_2D)})")
    p.add_argument("--setup-2d", action="store_true",
                   help="time the 2D particle set-up per stage instead (rows setup_2d only: 10^4, 10^5, 10^6 particles; "
                        "square, hexagonal and jittered lattices; process CPU seconds, user + system and system alone)")
    p.add_argument("-o", "--output", metavar="CSV", help="also write the CSV here")
    p.add_argument("--threads", type=options.positive_int, metavar="N",
                   help="time only the threaded loops: rows thread_speedup of a 2D cell run of 102,400 cells and 1D "
                        "runs of 10^5 particles and cells on 1 and on N threads (on a quiet machine)")


def cmd_bench(args) -> int:
    registry, _ = options.registry_for(args)
    if args.threads:
        return print_thread_table(registry, args)
    one, two = args.dimension in ("1", "all") and not args.setup_2d, args.dimension in ("2", "all") and not args.setup_2d
    sizes = tuple(args.sizes) + ((25600, 102400, 409600, 1000000) if args.full else ())
    sizes_2d = tuple(args.sizes_2d) + ((800, 1414) if args.full else ())
    table = Path(args.table)
    if one and not table.is_file():
        raise SwebenchError(f"--table {args.table}: no such study file (run from the project folder or give a path)")
    df = run_benchmarks(registry, sizes=sizes if one else (), neighbour_ratios=(1.0, 1.5, 2.0, 3.0) if one else (),
                        study_path=table if one else None, jobs=args.jobs, cold=not args.no_cold,
                        budget=args.budget, pyclaw=args.pyclaw and one,
                        order_sizes=tuple(args.sizes) if args.orders and one else (),
                        sizes_2d=sizes_2d if two else (), schemes_2d=tuple(args.schemes_2d),
                        setup_2d=SETUP_2D_SIZES if args.setup_2d else ())
    if args.output:
        from swebench.runner.execute import write_csv

        write_csv(df, args.output)
    print(df.to_csv(index=False), end="")
    return 0


# -- threads (``swebench bench --threads N``) ------------------------------------------------

#: The runs timed on 1 and on N threads: 2D cell and particle runs of 320 x 320 = 102,400
#: cells and particles, and 1D runs of 10^5 particles and cells (docs/architecture.md, "Threads").
THREAD_RUNS = (("oblique-riemann-2d", "hydrostatic-upwind", 320), ("oblique-riemann-2d", "sph-wb", 320),
               ("goutal-tf", "sph-wb", 100_000), ("goutal-tf", "hydrostatic-upwind", 100_000))


def thread_speedups(registry, threads: int, budget: float = 2e7, repeat: int = 2, runs=THREAD_RUNS) -> list[dict]:
    """Rows ``thread_speedup``: each of ``runs`` (scene, scheme, n) on one thread and on
    ``threads``, best of ``repeat``, as the process wall time per step of the time loop and
    the loop's process CPU time per step (all threads: about ``threads`` times the wall
    time on a quiet machine, less when other processes take the cores); ``speedup`` = wall
    per step on one thread / wall per step on ``threads``. Meaningful on a quiet machine only."""
    rows = []
    for scene, scheme, n in runs:
        cells = math.prod(cell_grid(registry.get("scene", scene).obj.domain, n)[0])
        steps = max(10, int(budget / cells))
        serial_wall = None
        for count in (1, threads):
            run(RunConfig(scene=scene, scheme=scheme, n=min(n, 64), steps=2, threads=count), registry)  # compile
            results = [run(RunConfig(scene=scene, scheme=scheme, n=n, steps=steps, threads=count), registry)
                       for _ in range(repeat)]
            if not all(r.ok for r in results):
                raise SwebenchError(f"the {scheme} run of the thread benchmark failed: "
                                    f"{next(r.reason for r in results if not r.ok)}")
            best = min(results, key=lambda r: r.cost["wall_loop"])
            wall = best.cost["wall_loop"] / best.cost["steps"]
            serial_wall = wall if count == 1 else serial_wall
            rows.append({"benchmark": "thread_speedup", "scheme": scheme, "scene": scene, "n": n, "cells": cells,
                         "threads": count, "steps": best.cost["steps"], "wall_per_step_s": wall,
                         "cpu_per_step_s": best.cost["cpu_loop"] / best.cost["steps"],
                         "ns_per_particle_step": best.cost["ns_per_particle_step"], "speedup": serial_wall / wall})
    return rows


def print_thread_table(registry, args) -> int:
    """``swebench bench --threads N``: the thread_speedup rows as CSV (and in ``--output``)."""
    df = pd.DataFrame(thread_speedups(registry, args.threads, args.budget))
    df["commit"] = commit()
    df["machine"] = machine()
    df["numba"] = numba.__version__
    if args.output:
        from swebench.runner.execute import write_csv

        write_csv(df, args.output)
    print(df.to_csv(index=False), end="")
    return 0
