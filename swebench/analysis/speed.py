"""Work precision: error against cost for every combination and N of a study
(``swebench speed``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from swebench.analysis.plotting import combination_label, plt, save_figure, varying_keys
from swebench.runner import options
from swebench.runner.commands import run_from_args
from swebench.runner.formats import integer, to_markdown


def work_precision_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per combination and N: cost and errors, the numbers of the work-precision plot."""
    ok = df[df["status"] == "ok"].copy()
    keys = varying_keys(df)
    ok["combination"] = [combination_label(row, keys) for row in ok.to_dict("records")]
    columns = ["combination", "n", "steps", "wall_loop", "wall_total", "ns_per_particle_step",
               "l2dx_q", "linf_q", "l2dx_h", "linf_h"]
    return ok[[c for c in columns if c in ok]].sort_values(["combination", "n"]).reset_index(drop=True)


def work_precision_figure(table: pd.DataFrame, path_stem: Path, title: str) -> list[Path]:
    """Error against wall time, log-log, one line per combination; discharge and depth panels."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    panels = (("l2dx_q", "discharge error $\\|q - q_{exact}\\|_{L^2}$ (m$^2$/s)"),
              ("l2dx_h", "depth error $\\|h - h_{exact}\\|_{L^2}$ (m)"))
    for ax, (column, label) in zip(axes, panels):
        for combination, group in table.groupby("combination", sort=True):
            if column not in group:
                continue
            ax.loglog(group["wall_loop"], group[column], marker="o", label=combination)
            for _, row in group.iloc[[0, -1]].iterrows():
                ax.annotate(f"N={int(row['n'])}", (row["wall_loop"], row[column]), fontsize=7,
                            textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel("wall time of the time loop (s)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return save_figure(fig, path_stem)


def configure_parser(p) -> None:
    options.add_run_options(p)
    p.add_argument("--figures", default="figures", help="folder of the figures (default figures/)")


def cmd_speed(args) -> int:
    from swebench.runner.execute import write_csv

    study, df = run_from_args(args)
    results = Path(args.results) / study.name
    runs = write_csv(df, results / "runs.csv")
    table = work_precision_table(df)
    write_csv(table, results / "work_precision.csv")
    figures = work_precision_figure(table, Path(args.figures) / study.name / "work_precision",
                                    study.description or study.name)
    print(to_markdown(table, formats={"n": integer, "steps": integer}))
    print(f"runs: {runs}\ntable: {results / 'work_precision.csv'}\nfigures: {', '.join(map(str, figures))}")
    return 0
