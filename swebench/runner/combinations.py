"""What tells the runs of a study apart: the plugin choices that vary, and a run's name.

Below every command, so that the run summary, the analyses' tables and their figures name
runs alike.
"""

from __future__ import annotations

import math

import pandas as pd

# The plugin choices that tell two runs of a study apart (N aside).
COMBINATION_KEYS = ("scheme", "flux", "kernel", "h_ratio", "pair_average", "xbar_average", "source", "operator",
                    "layout", "jitter", "reconstruction", "integrator", "cfl", "order", "limiter", "threads")
# Every run choice that can tell two runs apart, N and the scene aside (t_end follows from
# the scene; a row's "steps" is the count taken, not asked).
CHOICE_KEYS = (*COMBINATION_KEYS[1:], "renormalise", "seed", "steady_tol", "max_dt_halvings")
# The "off" value of an option (uniform layout, no jitter, no renormalisation): left out of
# names, so that runs without the option keep their short names.
OFF_VALUES = ("uniform", "0", "0.0", "False", "none", "euler")
# Off values of one key only: one thread (the serial loop) is no choice worth naming, but
# order = 1 is.
KEY_OFF_VALUES = {"threads": ("1",)}


def is_off(key: str, value) -> bool:
    """Whether ``value`` of ``key`` is its "off" choice, left out of names."""
    text = choice_text(value)
    return text in OFF_VALUES or text in KEY_OFF_VALUES.get(key, ())


def present(value) -> bool:
    """Whether a run's choice is set (not None, NaN or empty)."""
    if value is None:
        return False
    if isinstance(value, float) and math.isnan(value):
        return False
    return value != ""


def short(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def choice_text(value) -> str:
    """A choice as printed in a table: empty where unset, floats without trailing zeros."""
    return short(value) if present(value) else ""


def varying(df: pd.DataFrame, keys, within=("scheme",)) -> list[str]:
    """The ``keys`` that take more than one value within a group of runs sharing ``within``
    (a source that only follows from the scheme's default does not tell runs apart)."""
    groups = [k for k in within if k in df]
    out = []
    for key in keys:
        if key not in df or key in within:
            continue
        values = df[key].map(choice_text)  # an unset choice differs from a set one
        counts = values.groupby([df[g] for g in groups]).nunique() if groups else pd.Series([values.nunique()])
        if (counts > 1).any():
            out.append(key)
    return out


def varying_keys(df: pd.DataFrame) -> list[str]:
    """The scheme, and the combination keys that take more than one value within a scheme."""
    return ["scheme"] + varying(df, COMBINATION_KEYS)


def combination_label(row, keys) -> str:
    """``scheme key=value ...`` over ``keys``, unset and "off" choices (no reconstruction, the
    Euler step, one thread, ...) left out, numbers as printed (an order 2.0 read back from a table is 2)."""
    parts = []
    for key in keys:
        value = row.get(key)
        if not present(value):
            continue
        if key == "scheme":
            parts.append(f"{value}")
        elif not is_off(key, value):
            parts.append(f"{key}={choice_text(value)}")
    return " ".join(parts)


def combination_of(row: dict, other_keys=()) -> str:
    """The plugin combination of a run: scheme, flux, kernel and h/dx (particles), and the
    other keys given; the run's label instead when it has one."""
    label = row.get("label")
    if present(label):
        return str(label)
    parts = [str(row.get("scheme"))]
    if present(row.get("flux")):
        parts.append(str(row["flux"]))
    if present(row.get("kernel")):
        parts.append(str(row["kernel"]))
        if present(row.get("h_ratio")):
            parts.append(f"h/dx={short(float(row['h_ratio']))}")
    for key in other_keys:
        if present(row.get(key)) and str(row[key]) not in OFF_VALUES and not is_off(key, row[key]):
            parts.append(f"{key}={short(row[key])}")
    return " ".join(parts)
