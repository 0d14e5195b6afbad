"""Work precision: error against cost for every combination and N of a study
(``swebench speed``).

Timings a figure compares must not be taken under contention: the command times one run at
a time unless told otherwise (``-j``), records in every row how many ran at once (``jobs``)
and plots the process CPU time of each time loop (``cpu_loop``), which other processes do
not inflate the way they inflate wall time.
"""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from swebench.analysis.plotting import plt, save_figure
from swebench.runner import options
from swebench.runner.combinations import combination_label, varying_keys
from swebench.runner.commands import run_from_args
from swebench.runner.formats import integer, to_markdown

# Timed runs live apart from the plain runs of `swebench run` / `table` on the same study,
# whose timings may have been taken several at a time.
STORE_FOLDER = "speed-runs"
COST = "cpu_loop"
COST_LABEL = "process CPU time of the time loop (s)"
# Two labels of the same N closer than this (in decades, on both axes) are drawn once.
LABEL_MERGE_DECADES = 0.05


def timed_run(config, registry, jobs: int):
    """Run ``config`` and record in its cost how many runs were timed at once."""
    from swebench.runner.run import run

    result = run(config, registry)
    result.cost["jobs"] = jobs
    return result


def work_precision_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per combination and N: cost and errors, the numbers of the work-precision plot."""
    ok = df[df["status"] == "ok"].copy()
    keys = varying_keys(df)
    ok["combination"] = [combination_label(row, keys) for row in ok.to_dict("records")]
    columns = ["combination", "n", "steps", "cpu_loop", "wall_loop", "wall_total", "ns_per_particle_step",
               "jobs", "l2dx_q", "linf_q", "l2dx_h", "linf_h"]
    return ok[[c for c in columns if c in ok]].sort_values(["combination", "n"]).reset_index(drop=True)


def _cost_column(table: pd.DataFrame) -> tuple[str, str]:
    """The cost the figure plots and its axis label: CPU time where every row has it."""
    if COST in table and pd.to_numeric(table[COST], errors="coerce").notna().all():
        return COST, COST_LABEL
    return "wall_loop", "wall time of the time loop (s)"


def timing_note(table: pd.DataFrame) -> str:
    """How the timings were taken, as the figure says it."""
    jobs = sorted({int(j) for j in pd.to_numeric(table.get("jobs", pd.Series(dtype=float)), errors="coerce")
                   if not math.isnan(j)})
    if not jobs:
        return "timed with an unknown number of runs at once"
    if jobs == [1]:
        return "timed one run at a time (jobs = 1)"
    return f"timed {' / '.join(map(str, jobs))} runs at once (jobs): contended"


def _label_points(ax, points) -> None:
    """Annotate the first and last N of every line, once where lines share a point; labels
    of coinciding points would overprint into unreadable text."""
    placed: list[tuple[int, float, float]] = []
    for k, (n, x, y) in enumerate(points):
        lx, ly = math.log10(x), math.log10(y)
        if any(n == m and abs(lx - px) < LABEL_MERGE_DECADES and abs(ly - py) < LABEL_MERGE_DECADES
               for m, px, py in placed):
            continue
        placed.append((n, lx, ly))
        # Alternate above-right and below-left, so that near labels of different N part.
        offset = (5, 4) if len(placed) % 2 else (-5, -10)
        ax.annotate(f"N={n}", (x, y), fontsize=7, textcoords="offset points", xytext=offset,
                    ha="left" if offset[0] > 0 else "right")


def work_precision_figure(table: pd.DataFrame, path_stem: Path, title: str) -> list[Path]:
    """Error against the time loop's CPU time, log-log, one line per combination; discharge
    and depth panels, the legend below them (off the data), how the runs were timed."""
    cost, cost_label = _cost_column(table)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), layout="constrained")
    panels = (("l2dx_q", "discharge error $\\|q - q_{exact}\\|_{L^2}$ (m$^2$/s)"),
              ("l2dx_h", "depth error $\\|h - h_{exact}\\|_{L^2}$ (m)"))
    for ax, (column, label) in zip(axes, panels):
        points = []
        for i, (combination, group) in enumerate(table.groupby("combination", sort=True)):
            if column not in group:
                continue
            # Every other line hollow and larger, so that coinciding lines stay visible.
            ax.loglog(group[cost], group[column], marker="o", ms=7 if i % 2 else 4,
                      fillstyle="none" if i % 2 else "full", label=combination)
            ends = group.iloc[[0, -1]] if len(group) > 1 else group
            points += [(int(r["n"]), float(r[cost]), float(r[column])) for _, r in ends.iterrows()
                       if np.isfinite(r[cost]) and np.isfinite(r[column]) and r[cost] > 0 and r[column] > 0]
        _label_points(ax, points)
        ax.set_xlabel(cost_label)
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(3, len(handles)), fontsize=8,
                   frameon=False)
    fig.suptitle(f"{title}\n{timing_note(table)}; x: {cost_label}", fontsize=10)
    return save_figure(fig, path_stem)


def configure_parser(p) -> None:
    options.add_run_options(p, stored=f"runs are stored in <results>/<study>/{STORE_FOLDER}/<key>/", jobs=1,
                            jobs_help="runs timed at once (default 1: timings compared in a figure are taken "
                                      "without contention; the number is recorded in every row)")
    p.add_argument("--figures", default="figures", help="folder of the figures (default figures/)")


def cmd_speed(args) -> int:
    from swebench.runner.execute import write_csv

    study, df = run_from_args(args, run_fn=partial(timed_run, jobs=args.jobs), store_folder=STORE_FOLDER)
    results = Path(args.results) / study.name
    runs = write_csv(df, results / "runs.csv")
    table = work_precision_table(df)
    write_csv(table, results / "work_precision.csv")
    figures = work_precision_figure(table, Path(args.figures) / study.name / "work_precision",
                                    study.description or study.name)
    print(to_markdown(table, formats={"n": integer, "steps": integer, "jobs": integer}))
    print(f"runs: {runs}\ntable: {results / 'work_precision.csv'}\nfigures: {', '.join(map(str, figures))}")
    return 0
