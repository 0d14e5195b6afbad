"""What every figure of the analyses shares: the Agg backend, saving as PNG and PDF, and the
labels that tell a study's combinations apart."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

# The plugin choices that tell two runs of a study apart (N aside).
COMBINATION_KEYS = ("scheme", "flux", "kernel", "h_ratio", "pair_average", "xbar_average", "source", "layout",
                    "jitter", "cfl", "order", "limiter")


def combination_label(row, keys) -> str:
    parts = []
    for key in keys:
        value = row.get(key)
        if value is None or (isinstance(value, float) and pd.isna(value)) or value == "":
            continue
        parts.append(f"{value}" if key == "scheme" else f"{key}={value}")
    return " ".join(parts)


def varying_keys(df: pd.DataFrame) -> list[str]:
    """The scheme, and the combination keys that take more than one value within a scheme
    (a source that only follows from the scheme's default does not tell runs apart)."""
    keys = [k for k in COMBINATION_KEYS if k in df and k != "scheme"
            and (df.groupby("scheme")[k].agg(lambda v: v.astype(str).nunique()) > 1).any()]
    return ["scheme"] + keys


def save_figure(fig, path_stem, **savefig) -> list[Path]:
    """Save ``fig`` as ``<path_stem>.png`` and ``.pdf`` (a given suffix is dropped), close it."""
    path_stem = Path(path_stem)
    if path_stem.suffix.lower() in (".png", ".pdf"):
        path_stem = path_stem.with_suffix("")
    path_stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [path_stem.parent / f"{path_stem.name}{ext}" for ext in (".png", ".pdf")]
    for path in paths:
        fig.savefig(path, dpi=120, **savefig)
    plt.close(fig)
    return paths
