"""The runner's own subcommands: ``swebench run`` (a study to CSV) and ``swebench rerun``
(one stored run again, compared), and :func:`run_from_args`, which every command that
runs a study file uses."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

from swebench.runner import options
from swebench.runner.combinations import CHOICE_KEYS, choice_text, varying
from swebench.runner.formats import columns, integer, seconds, to_markdown


def run_from_args(args, run_fn=None, store_folder: str = "runs"):
    """Load the study named on the command line, run it (with ``run_fn``, default
    :func:`swebench.runner.run.run`) through the store in ``<results>/<study>/<store_folder>``,
    return both."""
    from swebench.runner.execute import run_study
    from swebench.runner.store import ResultStore
    from swebench.runner.study import load_study

    study = load_study(args.study)
    if args.save_fields:
        study.runs = [replace(config, save_fields=True) for config in study.runs]
    if getattr(args, "threads", None):  # swebench run --threads N: every run's loop on N threads
        study.runs = [replace(config, threads=args.threads) for config in study.runs]
    registry, plugins = options.registry_for(args, study)
    store = None if args.no_store else ResultStore(Path(args.results) / study.name / store_folder)
    df = run_study(study, registry, run_fn=run_fn, jobs=args.jobs, progress=not args.quiet, plugins=plugins, store=store,
                   force=args.force, executor=args.executor, scheduler=args.scheduler)
    return study, df


def configure_run(p) -> None:
    options.add_run_options(p)
    p.add_argument("-o", "--output", metavar="CSV", help="default: results/<study name>.csv")
    p.add_argument("--threads", type=options.positive_int, metavar="N",
                   help="run each run's time loop on N threads (sets the run key threads of every run; "
                        "-j is lowered so that threads x jobs <= cores)")


def cmd_run(args) -> int:
    from swebench.runner.execute import write_csv

    study, df = run_from_args(args)
    path = write_csv(df, args.output or Path(args.results) / f"{study.name}.csv")
    print(to_markdown(summary(df), formats={"n": integer, "steps": integer, "dt_halvings": integer, "wall": seconds}))
    counts = df["status"].value_counts() if "status" in df else {}
    outcome = ", ".join(f"{int(counts.get(status, 0))} {status}" for status in ("ok", "failed", "error"))
    print(f"\n{len(df)} runs: {outcome}; results written to {path}")
    return 0


# A column one side of a rerun comparison lacks.
MISSING = object()


def configure_rerun(p) -> None:
    p.add_argument("run", metavar="RUN", help="a run folder results/<study>/runs/<key> or its config.json")
    p.add_argument("--rtol", type=_tolerance, default=0.0, metavar="R",
                   help="relative tolerance: numbers a, b agree when |a - b| <= R max(|a|, |b|) (default 0: "
                        "exactly equal); every other value (text, true/false, empty) must be exactly equal")


def cmd_rerun(args) -> int:
    """Run one stored run again from its saved configuration and compare every column of
    the outcome with the stored row (timings and memory excepted); exit 1 if any differs."""
    import logging

    from swebench.core.config import RunConfig
    from swebench.runner.run import run
    from swebench.runner.store import ResultStore, as_stored, load_description, read_row, run_folder

    folder = run_folder(args.run)
    description = load_description(folder)
    problem = ResultStore(folder.parent).problem(folder.name)
    if problem:
        logging.getLogger("swebench.store").warning(
            "stored run %s fails its check: %s; comparing with its result.json as it is", folder, problem)
    origins = [str(p.get("origin", "")) for p in description["plugins"].values() if isinstance(p, dict)]
    files = sorted({origin[len("file "):] for origin in origins if origin.startswith("file ")})
    args.plugin = [*files, *args.plugin]
    registry, _ = options.registry_for(args)
    config = RunConfig.from_dict(description["config"], where=str(folder / "config.json"))
    record = run(config, registry).record()
    record.pop("_fields", None)
    rerun = as_stored(record)  # compared as it would be stored
    stored = read_row(folder) or {}
    compared = [c for c in dict.fromkeys([*stored, *rerun]) if _reproducible(c)]
    differ = [c for c in compared if not _agree(stored.get(c, MISSING), rerun.get(c, MISSING), args.rtol)]
    if differ:
        print(columns(("column", "stored", "rerun"),
                      [(c, _exact(stored.get(c, MISSING)), _exact(rerun.get(c, MISSING))) for c in differ]))
        print(f"\nDIFFERS from the stored run: {len(differ)} of {len(compared)} columns "
              f"({_tolerance_text(args.rtol)}; timings and memory are not compared)")
        return 1
    print(f"identical to the stored run: {len(compared)} columns "
          f"({_tolerance_text(args.rtol)}; timings and memory are not compared)")
    return 0


def _reproducible(column: str) -> bool:
    """Timings and memory change from run to run; the run key names the folder."""
    return not (column == "run_key" or column.startswith(("wall", "cpu_", "ns_per_", "us_per_")) or column.endswith("_mb"))


def _agree(stored, rerun, rtol: float) -> bool:
    if _is_number(stored) and _is_number(rerun):
        if math.isnan(stored) or math.isnan(rerun):
            return math.isnan(stored) and math.isnan(rerun)
        return stored == rerun or abs(stored - rerun) <= rtol * max(abs(stored), abs(rerun))
    return type(stored) is type(rerun) and stored == rerun


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _exact(value) -> str:
    """Every digit of a number (17 significant ones round-trip a double)."""
    if value is MISSING:
        return "(missing)"
    return f"{value:.17g}" if isinstance(value, float) else repr(value)


def _tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _tolerance_text(rtol: float) -> str:
    return "exact" if rtol == 0 else f"numbers within rtol = {rtol:g}"


def summary(df):
    """The main columns of a run table: the run (its label, or its scheme), the scene, every
    choice that tells runs apart, N, outcome, errors, cost, and the time-step halvings of
    runs that needed them; the reason where a run failed."""
    import pandas as pd

    out = pd.DataFrame(index=df.index)
    if "scheme" in df:
        label = df["label"] if "label" in df else pd.Series(None, index=df.index)
        out["run"] = label.where(label.notna() & (label != ""), df["scheme"])
    if "scene" in df:
        out["scene"] = df["scene"]
    for key in varying(df, CHOICE_KEYS):
        out[key] = df[key].map(choice_text)
    for column in ("n", "status", "l2_q", "linf_q", "steps"):
        if column in df:
            out[column] = df[column]
    halvings = pd.to_numeric(df.get("diag_dt_reductions"), errors="coerce") if "diag_dt_reductions" in df else None
    if halvings is not None and (halvings.fillna(0) > 0).any():
        out["dt_halvings"] = halvings
    wall = [c for c in df.columns if str(c).startswith("wall")]
    if wall:
        out["wall"] = df["wall_total" if "wall_total" in wall else wall[0]]
    if "reason" in df and (df.get("status") != "ok").any():
        out["reason"] = df["reason"]
    return out
