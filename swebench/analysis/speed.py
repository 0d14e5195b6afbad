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
    """One row per scene, combination and N: cost and errors, the numbers of the work-precision plot."""
    ok = df[df["status"] == "ok"].copy()
    keys = varying_keys(df)
    ok["combination"] = [combination_label(row, keys) for row in ok.to_dict("records")]
    columns = ["scene", "combination", "n", "steps", "cpu_loop", "wall_loop", "wall_total", "ns_per_particle_step",
               "jobs", "l1_q", "l2dx_q", "linf_q", "l1_h", "l2dx_h", "linf_h"]
    order = [c for c in ("scene", "combination", "n") if c in ok]
    return ok[[c for c in columns if c in ok]].sort_values(order).reset_index(drop=True)


def cost_at_error(costs, errors, target: float) -> tuple[float, bool]:
    """The cost at which a combination's error reaches ``target`` (runs ordered by N), and
    whether it is only an upper bound: log-log interpolation between two consecutive runs
    whose errors bracket it; where the coarsest run is already more accurate, that run's cost
    bounds it from above; NaN where no run reaches it (an extrapolated cost would be a guess)."""
    points = [(c, e) for c, e in zip(costs, errors) if c > 0 and e > 0 and math.isfinite(c) and math.isfinite(e)]
    for (c0, e0), (c1, e1) in zip(points, points[1:]):
        if min(e0, e1) <= target <= max(e0, e1):
            if e0 == e1:
                return float(min(c0, c1)), False
            w = math.log(target / e0) / math.log(e1 / e0)
            return float(math.exp(math.log(c0) + w * math.log(c1 / c0))), False
    if points and points[0][1] <= target:
        return float(points[0][0]), True
    return math.nan, False


def equal_error_table(table: pd.DataFrame, reference: str, error: str = "l1_h") -> pd.DataFrame:
    """Each combination's cost to reach the error of each run of the ``reference``
    combination, relative to that run's cost (per scene): < 1 is cheaper than the reference
    at equal error; ``<= x`` where the combination's coarsest run is already more accurate
    (x bounds the ratio from above). ``reference`` is a combination label, or a unique part of one."""
    cost, _ = _cost_column(table)
    labels = sorted(table["combination"].unique())
    matches = [label for label in labels if label == reference] or [label for label in labels if reference in label]
    if len(matches) != 1:
        from swebench.core.errors import ConfigError

        raise ConfigError(f"--reference {reference!r} matches {len(matches)} combinations "
                          f"({', '.join(matches) or 'none'}); combinations: {', '.join(labels)}")
    rows = []
    scenes = table.groupby("scene", sort=True) if "scene" in table else [("", table)]
    for scene, runs in scenes:
        ref = runs[runs["combination"] == matches[0]].sort_values("n")
        for _, r in ref.iterrows():
            row = {"scene": scene, "reference_n": int(r["n"]), error: float(r[error]), "reference_cost": float(r[cost])}
            for label, group in runs[runs["combination"] != matches[0]].groupby("combination", sort=True):
                group = group.sort_values("n")
                at, bound = cost_at_error(list(group[cost]), list(group[error]), float(r[error]))
                ratio = at / float(r[cost]) if r[cost] > 0 else math.nan
                row[label] = f"<= {ratio:.3g}" if bound else ratio
            rows.append(row)
    return pd.DataFrame(rows)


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
    p.add_argument("--reference", metavar="COMBINATION",
                   help="also print each combination's cost at the error of each run of this combination "
                        "(a label of the table, or a unique part of one), relative to its cost")
    p.add_argument("--error", default="l1_h", choices=("l1_h", "l2dx_h", "linf_h", "l1_q", "l2dx_q", "linf_q"),
                   help="the error --reference compares at (default l1_h)")


def cmd_speed(args) -> int:
    from swebench.runner.execute import write_csv

    study, df = run_from_args(args, run_fn=partial(timed_run, jobs=args.jobs), store_folder=STORE_FOLDER)
    results = Path(args.results) / study.name
    runs = write_csv(df, results / "runs.csv")
    table = work_precision_table(df)
    write_csv(table, results / "work_precision.csv")
    figures = []
    scenes = sorted(table["scene"].unique()) if "scene" in table else []
    # One figure per scene: errors of different scenes on one axis compare nothing.
    for scene in scenes if len(scenes) > 1 else [None]:
        part = table if scene is None else table[table["scene"] == scene]
        stem = "work_precision" if scene is None else f"work_precision_{scene}"
        title = study.description or study.name
        figures += work_precision_figure(part, Path(args.figures) / study.name / stem,
                                         title if scene is None else f"{title}: {scene}")
    print(to_markdown(table, formats={"n": integer, "steps": integer, "jobs": integer}))
    if args.reference:
        equal = equal_error_table(table, args.reference, args.error)
        write_csv(equal, results / "equal_error.csv")
        print(f"\ncost at equal {args.error} relative to {args.reference!r} (< 1: cheaper; empty: the error "
              "is not bracketed by two runs of the combination)")
        print(to_markdown(equal, formats={"reference_n": integer}))
    print(f"runs: {runs}\ntable: {results / 'work_precision.csv'}\nfigures: {', '.join(map(str, figures))}")
    return 0
