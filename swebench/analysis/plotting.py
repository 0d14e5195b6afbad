"""What every figure of the analyses shares: the Agg backend and saving as PNG and PDF (the
labels that tell a study's combinations apart are in :mod:`swebench.runner.combinations`)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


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
