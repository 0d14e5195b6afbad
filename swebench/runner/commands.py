"""The runner's own subcommands: ``swebench run`` (a study to CSV) and ``swebench rerun``
(one stored run again, compared), and :func:`run_from_args`, which every command that
runs a study file uses."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from swebench.runner import options
from swebench.runner.formats import columns, integer, plain, seconds, to_markdown


def run_from_args(args):
    """Load the study named on the command line, run it through the store, return both."""
    from swebench.runner.execute import run_study
    from swebench.runner.store import ResultStore
    from swebench.runner.study import load_study

    study = load_study(args.study)
    if args.save_fields:
        study.runs = [replace(config, save_fields=True) for config in study.runs]
    registry, plugins = options.registry_for(args, study)
    store = None if args.no_store else ResultStore(Path(args.results) / study.name / "runs")
    df = run_study(study, registry, jobs=args.jobs, progress=not args.quiet, plugins=plugins, store=store,
                   force=args.force, executor=args.executor, scheduler=args.scheduler)
    return study, df


def configure_run(p) -> None:
    options.add_run_options(p)
    p.add_argument("-o", "--output", metavar="CSV", help="default: results/<study name>.csv")


def cmd_run(args) -> int:
    from swebench.runner.execute import write_csv

    study, df = run_from_args(args)
    path = write_csv(df, args.output or Path(args.results) / f"{study.name}.csv")
    print(to_markdown(summary(df), formats={"n": integer, "steps": integer, "wall": seconds}))
    counts = df["status"].value_counts() if "status" in df else {}
    outcome = ", ".join(f"{int(counts.get(status, 0))} {status}" for status in ("ok", "failed", "error"))
    print(f"\n{len(df)} runs: {outcome}; results written to {path}")
    return 0


def configure_rerun(p) -> None:
    p.add_argument("run", metavar="RUN", help="a run folder results/<study>/runs/<key> or its config.json")


def cmd_rerun(args) -> int:
    """Run one stored run again from its saved configuration and compare the outcomes."""
    import json

    from swebench.core.config import RunConfig
    from swebench.runner.run import run
    from swebench.runner.store import load_description

    description = load_description(args.run)
    files = sorted({p["origin"][len("file "):] for p in description["plugins"].values()
                    if p["origin"].startswith("file ")})
    args.plugin = [*files, *args.plugin]
    registry, _ = options.registry_for(args)
    config = RunConfig.from_dict(description["config"], where=str(args.run))
    row = run(config, registry).record()
    stored_path = Path(args.run if Path(args.run).is_dir() else Path(args.run).parent) / "result.json"
    stored = json.loads(stored_path.read_text()) if stored_path.is_file() else {}
    keys = ["status", "reason", "steps", "t_reached", "l2_q", "linf_q", "l2dx_q", "l2_h", "linf_h",
            "mass_balance", "wall_loop"]
    rows = [(k, plain(stored.get(k, "")), plain(row.get(k, ""))) for k in keys if k in row or k in stored]
    print(columns(("quantity", "stored", "rerun"), rows))
    same = all(stored.get(k) == row.get(k) for k in ("status", "steps", "l2_q", "linf_q") if k in stored)
    print("\nidentical to the stored run" if same else "\nDIFFERS from the stored run")
    return 0 if same or not stored else 1


def summary(df):
    """The main columns of a run table; the label stands in for the scheme when set."""
    import pandas as pd

    out = pd.DataFrame(index=df.index)
    if "scheme" in df:
        label = df["label"] if "label" in df else pd.Series(None, index=df.index)
        out["run"] = label.where(label.notna() & (label != ""), df["scheme"])
    for column in ("scene", "n", "status", "l2_q", "linf_q", "steps"):
        if column in df:
            out[column] = df[column]
    wall = [c for c in df.columns if str(c).startswith("wall")]
    if wall:
        out["wall"] = df["wall_total" if "wall_total" in wall else wall[0]]
    if "reason" in df and (df.get("status") != "ok").any():
        out["reason"] = df["reason"]
    return out
