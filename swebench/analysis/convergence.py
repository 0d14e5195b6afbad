"""Convergence studies: errors against exact solutions as N doubles, with the experimental
order of convergence (EOC), laid out like Trixi.jl's convergence tables.

- :func:`run_with_regions` runs one configuration like :func:`swebench.runner.run.run` and, on the
  transcritical bump with a hydraulic jump, adds the errors away from the jump
  (|x - x_s| >= :data:`JUMP_WINDOW`) and at it (|x - x_s| < :data:`JUMP_WINDOW`), with x_s
  from :func:`swebench.exact.tfs_shock_position`: metrics ``l1_h_smooth``, ``linf_q_jump``...
  Pass it as ``run_fn`` to :func:`swebench.runner.execute.run_study`.
- :func:`convergence_table`: the tidy table, one row per case, plugin combination,
  variable (h, q), norm (l1, l2dx, linf) and N, with ``error`` and
  ``eoc = log(e_coarse / e_fine) / log(N_fine / N_coarse)`` (log2(e_{N/2} / e_N) when N
  doubles; NaN on the coarsest level).
- :func:`wide_table`: per case, combination and variable, the rows N with an error and an
  EOC column per norm, then a ``mean`` row with the mean EOC (Trixi.jl's layout); exported
  with :func:`to_markdown_table`, :func:`to_csv_table` and :func:`to_latex`.
- :func:`convergence_figure`: error against N, log-log, with reference slopes 1 and 1/2.
- :func:`cmd_converge` and :func:`configure_parser`: the ``swebench converge STUDY`` command.

Norms (as in :mod:`swebench.metrics`): l1 = sum dx |e|, l2dx = (sum dx e^2)^(1/2),
linf = max |e|. The talk's unweighted l2 grows with N and is left out.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from swebench.core import exact
from swebench.core.metrics import norms
from swebench.runner import options
from swebench.runner.combinations import combination_of, present, varying
from swebench.runner.formats import to_latex

NORMS = ("l1", "l2dx", "linf")
VARIABLES = ("h", "q")
JUMP_WINDOW = 0.5  # half-width (m) of the window around the hydraulic jump
REGIONS = ("smooth", "jump")
# Table names of the scenes with exact solutions; other scenes keep their own name.
CASES = {"goutal-sf": "SF", "goutal-tf": "TF", "goutal-tfs": "TFS", "dam-break": "Stoker",
         "dam-break-strong": "Stoker-1e3", "ritter": "Ritter", "thacker": "Thacker"}
CASE_ORDER = ("SF", "TF", "TFS", "TFS-smooth", "TFS-jump", "Stoker", "Stoker-1e3", "Ritter", "Thacker")
# Scenes with a stationary jump, and where it is.
JUMP_SCENES = ("goutal-tfs",)
TIDY_COLUMNS = ("case", "scheme", "combination", "flux", "kernel", "h_ratio", "variable", "norm", "n",
                "error", "eoc", "status")
# Plugin choices besides scheme, flux, kernel and h/dx that name a combination when they vary.
_OFF_VALUES = ("uniform", "0", "0.0", "False", "sph")
_OTHER_KEYS = ("pair_average", "xbar_average", "source", "layout", "jitter", "renormalise", "operator", "cfl",
               "steady_tol", "order", "limiter", "reconstruction", "integrator")
UNITS = {("h", "l1"): "m$^2$", ("h", "l2dx"): "m$^{3/2}$", ("h", "linf"): "m",
         ("q", "l1"): "m$^3$/s", ("q", "l2dx"): "m$^{5/2}$/s", ("q", "linf"): "m$^2$/s"}
NORM_LABELS = {"l1": "L^1", "l2dx": "L^2", "linf": "L^\\infty"}
VARIABLE_LABELS = {"h": "depth h", "q": "discharge q"}


# -- runs ------------------------------------------------------------------------------------

def jump_position(scene) -> float:
    """x_s of the stationary jump of a transcritical-with-shock scene (its inflow discharge and
    outflow depth)."""
    return exact.tfs_shock_position(scene.left.discharge, scene.right.depth, scene.g)


def region_errors(scene, fields, t: float, window: float = JUMP_WINDOW) -> dict[str, float]:
    """Errors away from the jump and at it: ``{norm}_{var}_smooth`` over |x - x_s| >= window,
    ``{norm}_{var}_jump`` over |x - x_s| < window (same norms and weights as the run's)."""
    x_s = jump_position(scene)
    h_exact, q_exact = scene.exact(fields.x, t)
    at_jump = np.abs(fields.x - x_s) < window
    out = {}
    for region, mask in (("smooth", ~at_jump), ("jump", at_jump)):
        if not mask.any():
            continue
        for var, computed, ex in (("h", fields.h, h_exact), ("q", fields.q, q_exact)):
            values = norms((computed - np.asarray(ex, dtype=float))[mask], fields.volume[mask])
            for norm in NORMS:
                out[f"{norm}_{var}_{region}"] = values[norm]
    return out


def run_with_regions(config, registry):
    """:func:`swebench.runner.run.run`, plus the errors away from and at the jump on the scenes of
    :data:`JUMP_SCENES` (a module-level function, so it can go to worker processes)."""
    from swebench.runner.run import run

    result = run(config, registry)
    if config.scene in JUMP_SCENES and result.ok and result.fields is not None:
        scene = registry.get("scene", config.scene).obj
        result.metrics.update(region_errors(scene, result.fields, result.t_reached))
    return result


# -- the tidy table --------------------------------------------------------------------------

def eoc(n, error) -> np.ndarray:
    """Experimental orders of convergence of successive levels (n increasing):
    log(e_{k-1} / e_k) / log(n_k / n_{k-1}); NaN for the first level and where an error is
    missing, zero or not finite."""
    n = np.asarray(n, dtype=float)
    error = np.asarray(error, dtype=float)
    out = np.full(error.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = error[:-1] / error[1:]
        rates = np.log(ratio) / np.log(n[1:] / n[:-1])
    good = (np.isfinite(rates) & (error[:-1] > 0) & (error[1:] > 0))
    out[1:] = np.where(good, rates, np.nan)
    return out


def _number(value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return math.nan
    return value


def _varying_other_keys(df: pd.DataFrame) -> list[str]:
    """The keys of :data:`_OTHER_KEYS` that take several values for one scheme and scene
    (so they tell runs apart)."""
    return varying(df, _OTHER_KEYS, within=("scheme", "scene"))


def convergence_table(df: pd.DataFrame) -> pd.DataFrame:
    """The tidy convergence table of a study's run table (one row per run, as
    :func:`swebench.runner.execute.run_study` returns it).

    One row per case, combination, variable, norm and N with ``error`` and ``eoc`` (NaN on
    the coarsest level). Runs of scenes without an exact solution are left out; a failed run
    has a NaN error (and so do the EOCs next to it) and its status. Runs of
    :func:`run_with_regions` on the jump scenes give the extra cases ``TFS-smooth`` and
    ``TFS-jump``.
    """
    records = df.to_dict("records") if len(df) else []
    other = _varying_other_keys(df) if len(df) else []
    # Scenes with errors: those of CASES and any whose successful runs have them.
    with_errors = set(CASES) | {r.get("scene") for r in records
                                if r.get("status") == "ok" and present(r.get("l1_h"))}
    rows = []
    for run in records:
        scene = run.get("scene")
        if scene not in with_errors:
            continue  # no exact solution
        base = CASES.get(scene, scene)
        ok = run.get("status") == "ok"
        cases = [(base, "")]
        if scene in JUMP_SCENES:
            # Also for a failed run, when the study's other runs have the regions.
            cases += [(f"{base}-{region}", f"_{region}") for region in REGIONS
                      if f"l1_h_{region}" in df.columns]
        combination = combination_of(run, other)
        for case, suffix in cases:
            for var in VARIABLES:
                for norm in NORMS:
                    rows.append({
                        "case": case, "scheme": run.get("scheme"), "combination": combination,
                        "flux": run.get("flux") if present(run.get("flux")) else "",
                        "kernel": run.get("kernel") if present(run.get("kernel")) else "",
                        "h_ratio": _number(run.get("h_ratio")),
                        "variable": var, "norm": norm, "n": int(run.get("n")),
                        "error": _number(run.get(f"{norm}_{var}{suffix}")) if ok else math.nan,
                        "status": run.get("status"),
                    })
    tidy = pd.DataFrame(rows, columns=[c for c in TIDY_COLUMNS if c != "eoc"])
    if tidy.empty:
        return pd.DataFrame(columns=list(TIDY_COLUMNS))
    tidy = tidy.drop_duplicates(["case", "combination", "variable", "norm", "n"])
    case_rank = {c: i for i, c in enumerate(CASE_ORDER)}
    first_seen = {c: i for i, c in enumerate(dict.fromkeys(tidy["combination"]))}
    tidy["_case"] = tidy["case"].map(lambda c: (case_rank.get(c, len(case_rank)), c))
    tidy["_comb"] = tidy["combination"].map(first_seen)
    tidy["_var"] = tidy["variable"].map(VARIABLES.index)
    tidy["_norm"] = tidy["norm"].map(NORMS.index)
    tidy = tidy.sort_values(["_case", "_comb", "_var", "_norm", "n"], kind="stable")
    tidy["eoc"] = np.nan
    for _, index in tidy.groupby(["case", "combination", "variable", "norm"], sort=False).groups.items():
        block = tidy.loc[index]
        tidy.loc[index, "eoc"] = eoc(block["n"], block["error"])
    tidy = tidy.drop(columns=["_case", "_comb", "_var", "_norm"]).reset_index(drop=True)
    return tidy[list(TIDY_COLUMNS)]


# -- the wide (Trixi.jl) table ---------------------------------------------------------------

def wide_table(tidy: pd.DataFrame) -> pd.DataFrame:
    """Per case, combination and variable: one row per N with ``<norm> error`` and
    ``<norm> EOC`` columns for every norm, then a row ``n = "mean"`` with the mean of the
    finite EOCs of each norm (Trixi.jl's convergence-table layout)."""
    norms_present = [norm for norm in NORMS if norm in set(tidy["norm"])]
    columns = ["case", "combination", "variable", "n"]
    for norm in norms_present:
        columns += [f"{norm} error", f"{norm} EOC"]
    rows = []
    for (case, combination, variable), block in tidy.groupby(["case", "combination", "variable"], sort=False):
        by_n = {}
        for record in block.to_dict("records"):
            by_n.setdefault(record["n"], {})[record["norm"]] = (record["error"], record["eoc"])
        for n in sorted(by_n):
            row = {"case": case, "combination": combination, "variable": variable, "n": int(n)}
            for norm in norms_present:
                row[f"{norm} error"], row[f"{norm} EOC"] = by_n[n].get(norm, (math.nan, math.nan))
            rows.append(row)
        mean = {"case": case, "combination": combination, "variable": variable, "n": "mean"}
        for norm in norms_present:
            rates = block.loc[block["norm"] == norm, "eoc"].to_numpy(dtype=float)
            rates = rates[np.isfinite(rates)]
            mean[f"{norm} error"] = math.nan
            mean[f"{norm} EOC"] = float(rates.mean()) if rates.size else math.nan
        rows.append(mean)
    return pd.DataFrame(rows, columns=columns)


def _eoc_text(value) -> str:
    value = _number(value)
    return "" if math.isnan(value) else f"{value:.2f}"


def _error_text(value) -> str:
    value = _number(value)
    return "" if math.isnan(value) else f"{value:.2E}"


def _display(wide: pd.DataFrame) -> pd.DataFrame:
    """The wide table with the case, combination and variable written once per block."""
    out = wide.copy().astype(object)
    keys = ["case", "combination", "variable"]
    previous = None
    for i, row in enumerate(wide[keys].itertuples(index=False)):
        if tuple(row) == previous:
            for key in keys:
                out.iloc[i, out.columns.get_loc(key)] = ""
        previous = tuple(row)
    return out


def _formats(wide: pd.DataFrame) -> dict:
    formats = {}
    for column in wide.columns:
        if column.endswith(" EOC"):
            formats[column] = _eoc_text
        elif column.endswith(" error"):
            formats[column] = _error_text
    return formats


def to_markdown_table(wide: pd.DataFrame) -> str:
    """The wide table as GitHub Markdown (errors 3 significant digits, EOCs 2 decimals)."""
    from swebench.runner.formats import to_markdown

    return to_markdown(_display(wide), formats=_formats(wide))


def to_csv_table(tidy: pd.DataFrame) -> str:
    """The tidy table as CSV: case, scheme, combination, flux, kernel, h_ratio, variable,
    norm, n, error, eoc, status."""
    return tidy.to_csv(index=False)


def to_latex_table(wide: pd.DataFrame) -> str:
    """The wide table as a LaTeX tabular, a rule between blocks."""
    return to_latex(_display(wide), formats=_formats(wide), group=("case", "combination", "variable"))


# -- the figure ------------------------------------------------------------------------------

def convergence_figure(tidy: pd.DataFrame, path_stem, norm: str = "l1", title: str | None = None) -> list[Path]:
    """Error against N, log-log: one panel per case and variable, one line per plugin
    combination, dashed and dotted reference slopes 1 and 1/2; saved as PNG and PDF at
    ``path_stem`` (+ .png, .pdf). Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    data = tidy[(tidy["norm"] == norm) & np.isfinite(tidy["error"].astype(float))]
    panels = list(dict.fromkeys(zip(data["case"], data["variable"])))
    if not panels:
        raise ValueError(f"no finite {norm} errors to plot")
    combinations = list(dict.fromkeys(data["combination"]))
    cmap = plt.get_cmap("tab10")
    # Ten colours, then the same colours with dash-dotted lines; every other combination
    # has larger hollow markers, so that coinciding lines (e.g. both schemes over a flat
    # bottom, where they are the same scheme) stay visible.
    style = {c: dict(color=cmap(i % 10), ls="-" if i < 10 else "-.", marker="osd^v<>ph*XP"[i % 11],
                     ms=7 if i % 2 else 4, fillstyle="none" if i % 2 else "full")
             for i, c in enumerate(combinations)}
    ncols = min(4, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols, 3.3 * nrows + 1.2 + 0.22 * len(combinations)),
                             squeeze=False)
    for ax, (case, variable) in zip(axes.flat, panels):
        block = data[(data["case"] == case) & (data["variable"] == variable)]
        for combination, line in block.groupby("combination", sort=False):
            line = line.sort_values("n")
            ax.loglog(line["n"], line["error"], lw=1.2, **style[combination])
        first = block.sort_values("n")
        n0, n1 = float(first["n"].min()), float(first["n"].max())
        e0 = float(np.exp(np.log(first.loc[first["n"] == first["n"].min(), "error"].astype(float)).mean()))
        ns = np.array([n0, n1])
        ax.loglog(ns, 1.5 * e0 * (ns / n0) ** -1.0, "k--", lw=0.9)
        ax.loglog(ns, 1.5 * e0 * (ns / n0) ** -0.5, "k:", lw=0.9)
        ax.set_title(f"{case}: {VARIABLE_LABELS.get(variable, variable)}", fontsize=10)
        ax.set_xlabel("N (cells or particles)")
        symbol = variable
        ax.set_ylabel(f"$\\|{symbol} - {symbol}_{{exact}}\\|_{{{NORM_LABELS.get(norm, norm)}}}$ "
                      f"({UNITS.get((variable, norm), '')})")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    handles = [Line2D([], [], label=c, **style[c]) for c in combinations]
    handles += [Line2D([], [], color="k", ls="--", label="slope 1 (error ~ 1/N)"),
                Line2D([], [], color="k", ls=":", label="slope 1/2 (error ~ N^-1/2)")]
    fig.legend(handles=handles, loc="lower center", ncol=min(3, len(handles)), fontsize=8, frameon=False)
    fig.suptitle(title or f"convergence against exact solutions, {norm} norm")
    legend_rows = math.ceil(len(handles) / min(3, len(handles)))
    fig.tight_layout(rect=(0, min(0.45, (0.25 + 0.2 * legend_rows) / fig.get_figheight()), 1, 0.97))
    from swebench.analysis.plotting import save_figure

    return save_figure(fig, path_stem)


# -- the command -----------------------------------------------------------------------------

FORMATS = ("markdown", "csv", "latex")
# Stored rows of this command carry the jump-region errors of run_with_regions, so they live
# apart from the plain runs of `swebench run` / `table` on the same study.
STORE_FOLDER = "converge-runs"


def configure_parser(p) -> None:
    """Add the arguments of ``swebench converge`` to an argparse (sub)parser ``p``."""
    options.add_run_options(p, stored=f"runs are stored in <results>/<study>/{STORE_FOLDER}/<key>/")
    p.add_argument("--format", choices=FORMATS, default="markdown",
                   help="markdown or latex: the wide table (error and EOC per norm, mean row); "
                        "csv: the tidy table (case, scheme, combination, ..., variable, norm, n, error, eoc)")
    p.add_argument("--plot", metavar="PATH",
                   help="also draw log-log error plots: PATH-l1.png/.pdf, PATH-l2dx..., PATH-linf...")
    p.set_defaults(func=cmd_converge)


def cmd_converge(args) -> int:
    """``swebench converge STUDY``: run the study (with the jump split of
    :func:`run_with_regions`), print its convergence table, optionally draw the plots."""
    from swebench.runner.execute import run_study
    from swebench.runner.study import load_study

    study = load_study(args.study)
    if getattr(args, "save_fields", False):
        study.runs = [replace(config, save_fields=True) for config in study.runs]
    registry, plugins = options.registry_for(args, study)
    store = None
    if not getattr(args, "no_store", True):
        from swebench.runner.store import ResultStore

        store = ResultStore(Path(args.results) / study.name / STORE_FOLDER)
    df = run_study(study, registry, run_fn=run_with_regions, jobs=getattr(args, "jobs", 1),
                   progress=not getattr(args, "quiet", False), plugins=plugins, store=store,
                   force=getattr(args, "force", False), executor=getattr(args, "executor", "processes"),
                   scheduler=getattr(args, "scheduler", None))
    tidy = convergence_table(df)
    fmt = getattr(args, "format", "markdown")
    if fmt == "csv":
        text = to_csv_table(tidy)
    elif fmt == "latex":
        text = to_latex_table(wide_table(tidy))
    else:
        text = to_markdown_table(wide_table(tidy))
    print(text, end="")
    failed = int((df["status"] != "ok").sum()) if "status" in df else 0
    if failed:
        print(f"{failed} of {len(df)} runs failed; their errors are empty", file=sys.stderr)
    plot = getattr(args, "plot", None)
    if plot and not tidy.empty:
        stem = Path(plot)
        if stem.suffix.lower() in (".png", ".pdf"):
            stem = stem.with_suffix("")
        for norm in NORMS:
            paths = convergence_figure(tidy, stem.parent / f"{stem.name}-{norm}", norm=norm,
                                       title=f"{study.description or study.name} ({norm})")
            print(f"figure: {', '.join(map(str, paths))}", file=sys.stderr)
    return 0
