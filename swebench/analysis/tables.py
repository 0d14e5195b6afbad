"""The talk's discharge-error table (spec section 10), measured beside the published values."""

from __future__ import annotations

import math
import sys

import pandas as pd

from swebench.runner import options
from swebench.runner.combinations import CHOICE_KEYS, choice_text, varying
from swebench.runner.formats import to_latex, to_markdown

# Published discharge errors at t = 600 s, (L2 without dx weight, Linf). Reference data to
# compare against: never a result.
PAPER_TABLE: dict[tuple[str, str], tuple[float, float]] = {
    ("TF", "hydrostatic-upwind"): (5.98e-2, 1.87e-2),
    ("TF", "sph-wb"): (5.67e-2, 1.85e-2),
    ("TFS", "hydrostatic-upwind"): (4.68e-2, 2.85e-2),
    ("TFS", "sph-wb"): (5.50e-2, 4.02e-2),
    ("SF", "hydrostatic-upwind"): (9.78e-2, 2.70e-2),
    ("SF", "sph-wb"): (9.83e-2, 2.74e-2),
}
CASES = ("TF", "TFS", "SF")
PAPER_SCHEMES = ("hydrostatic-upwind", "sph-wb")
COLUMNS = ("case", "scheme", "flux", "kernel", "h_ratio", "n", "l2", "linf", "l2dx", "paper_l2", "paper_linf",
           "dev_l2", "dev_linf", "status")
_SCENES = {"goutal-tf": "TF", "goutal-tfs": "TFS", "goutal-sf": "SF"}


def case_of(scene_name: str) -> str | None:
    """The table's case of a scene ("goutal-tf" -> "TF"); None for scenes not in the table."""
    return _SCENES.get(scene_name)


def _value(row, key):
    value = row.get(key)
    return math.nan if value is None or pd.isna(value) else float(value)


def paper_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per run on a table case, with the published values and relative deviations.

    A run labelled differently from the paper's schemes (a kernel or h sensitivity run, say)
    is compared with the published value of its scheme, so every variant is measured
    against the same reference. A choice besides flux, kernel and h/dx that varies gets a
    column before ``n``; runs that print alike (the same run in two sweeps) print once.
    """
    placed = df[[case_of(s) is not None for s in df["scene"]]] if "scene" in df else df.iloc[:0]
    # Choices beyond flux, kernel and h/dx get a column when they tell runs apart (a cfl sweep).
    extra = [k for k in varying(placed, CHOICE_KEYS) if k not in COLUMNS and k not in ("order", "limiter")]
    rows = []
    for order, run in enumerate(placed.to_dict("records")):
        case = case_of(run.get("scene"))
        scheme = _table_scheme(run)
        paper_l2, paper_linf = _published(case, run) or (math.nan, math.nan)
        l2, linf = _value(run, "l2_q"), _value(run, "linf_q")
        rows.append({
            "case": case, "scheme": scheme, "flux": _text(run.get("flux")), "kernel": _text(run.get("kernel")),
            "h_ratio": _text(run.get("h_ratio")), **{k: choice_text(run.get(k)) for k in extra}, "n": run.get("n"),
            "l2": l2, "linf": linf, "l2dx": _value(run, "l2dx_q"),
            "paper_l2": paper_l2, "paper_linf": paper_linf,
            "dev_l2": (l2 - paper_l2) / paper_l2, "dev_linf": (linf - paper_linf) / paper_linf,
            "status": run.get("status"),
            "_key": (CASES.index(case), _scheme_rank(scheme), order),
        })
    rows.sort(key=lambda r: r.pop("_key"))
    columns = [*COLUMNS[:COLUMNS.index("n")], *extra, *COLUMNS[COLUMNS.index("n"):]]
    table = pd.DataFrame(rows, columns=columns)
    return table[~table.astype(str).duplicated()].reset_index(drop=True)


def unplaced_runs(df: pd.DataFrame) -> list[str]:
    """The runs the talk's table cannot place, each as "scheme on scene (n = N): why": a
    scene that is not one of its cases (left out of the table), a scheme it has no
    published value for (in the table, without one)."""
    notes = []
    for run in df.to_dict("records"):
        case = case_of(run.get("scene"))
        if case is None:
            why = f"scene not in the table (its cases: {', '.join(_SCENES)})"
        elif _published(case, run) is None:
            why = f"no published value for this scheme (the talk's: {', '.join(PAPER_SCHEMES)})"
        else:
            continue
        notes.append(f"{_table_scheme(run)} on {run.get('scene')} (n = {run.get('n')}): {why}")
    return list(dict.fromkeys(notes))


def _table_scheme(run: dict) -> str:
    label = run.get("label")
    return label if isinstance(label, str) and label else _scheme_name(run)


def _scheme_name(run) -> str:
    """The run's scheme, with its order and limiter when second order (a peer scheme's
    order 1 and 2 rows would otherwise look alike)."""
    if _value(run, "order") == 2:
        return f"{run.get('scheme')} order 2 {_text(run.get('limiter'))}".rstrip()
    return run.get("scheme")


def _published(case: str, run: dict):
    """(L2, Linf) published for the run's label or scheme on ``case``; None if there is none."""
    return PAPER_TABLE.get((case, _table_scheme(run))) or PAPER_TABLE.get((case, run.get("scheme")))


def _text(value) -> str:
    """A plugin choice as printed: empty where the scheme has none (a kernel for cells)."""
    return "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)


def _scheme_rank(scheme) -> int:
    return PAPER_SCHEMES.index(scheme) if scheme in PAPER_SCHEMES else len(PAPER_SCHEMES)


def configure_parser(p) -> None:
    options.add_run_options(p)
    p.add_argument("--format", choices=("markdown", "csv", "latex"), default="markdown")


def cmd_table(args) -> int:
    from swebench.runner.commands import run_from_args

    _, df = run_from_args(args)
    table = paper_table(df)
    unplaced = unplaced_runs(df)
    if unplaced:
        print(f"swebench table: {len(unplaced)} run(s) not placed in the talk's table:", file=sys.stderr)
        for note in unplaced:
            print(f"  {note}", file=sys.stderr)
    if args.format == "latex":
        print(to_latex(table, group=("case",)), end="")
    else:
        print(to_markdown(table) if args.format == "markdown" else table.to_csv(index=False), end="")
    return 0
