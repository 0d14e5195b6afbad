"""Benchmarks: what a particle-step costs, how it scales, and what the talk's table costs.

Every number is measured here, on this machine, and printed as CSV so that runs of
different commits can be compared (``swebench bench > before.csv``). Timed unit tests are
not used for performance; this is the place.
"""

from __future__ import annotations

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
    if isinstance(ns, (int, float)):
        parts.append(f"{ns:.4g} ns per particle-step")
    elif isinstance(wall, (int, float)):
        parts.append(f"{wall:.4g} s")
    return " ".join(parts)


def run_benchmarks(registry, sizes=(100, 200, 400, 1600, 6400), neighbour_ratios=(1.0, 1.5, 2.0, 3.0),
                   study_path: Path | None = None, jobs: int | None = None, cold: bool = True,
                   budget: float = 2e7, pyclaw: bool = False, order_sizes=()) -> pd.DataFrame:
    """The benchmark table: step costs per scheme and N, against the fused loop, per h/dx,
    and the paper table's wall time (warm, and cold if asked)."""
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
    df["ratio_to_fused"] = [r.ns_per_particle_step / fused[(FUSED_FOR[r.scheme], r.n)]
                            if r.benchmark == "step_cost" and r.h_ratio == "" and r.scheme in FUSED_FOR else ""
                            for r in df.itertuples()]
    df["ratio_to_fused_fv"] = [r.ns_per_particle_step / fused[(fv_floor, r.n)]
                               if r.benchmark == "step_cost" and r.h_ratio == "" else "" for r in df.itertuples()]
    df["commit"] = commit()
    df["machine"] = machine()
    df["numba"] = numba.__version__
    return df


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
    p.add_argument("-o", "--output", metavar="CSV", help="also write the CSV here")
    p.add_argument("--threads", type=options.positive_int, metavar="N",
                   help="time only the threaded loops: rows thread_speedup of a 2D cell run of 102,400 cells and 1D "
                        "runs of 10^5 particles and cells on 1 and on N threads (on a quiet machine)")


def cmd_bench(args) -> int:
    registry, _ = options.registry_for(args)
    if args.threads:
        return print_thread_table(registry, args)
    sizes = tuple(args.sizes) + ((25600, 102400, 409600, 1000000) if args.full else ())
    table = Path(args.table)
    if not table.is_file():
        raise SwebenchError(f"--table {args.table}: no such study file (run from the project folder or give a path)")
    df = run_benchmarks(registry, sizes=sizes, study_path=table, jobs=args.jobs, cold=not args.no_cold,
                        budget=args.budget, pyclaw=args.pyclaw,
                        order_sizes=tuple(args.sizes) if args.orders else ())
    if args.output:
        from swebench.runner.execute import write_csv

        write_csv(df, args.output)
    print(df.to_csv(index=False), end="")
    return 0


# -- threads (``swebench bench --threads N``) ------------------------------------------------

#: The runs timed on 1 and on N threads: a 2D cell run of 320 x 320 = 102,400 cells, and 1D
#: runs of 10^5 particles and cells (docs/architecture.md, "Threads").
THREAD_RUNS = (("oblique-riemann-2d", "hydrostatic-upwind", 320), ("goutal-tf", "sph-wb", 100_000),
               ("goutal-tf", "hydrostatic-upwind", 100_000))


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
