"""Regenerate the README's figures in docs/figures/ (small palette PNGs).

    python docs/make_figures.py            # all of them (about 10 min on 2 cores)
    python docs/make_figures.py talk       # only the talk's figures (seconds)
    python docs/make_figures.py talk2d     # the 2D lake at rest (LeVeque's pulse)

Each figure is drawn by the documented command (full-size PNG and PDF under figures/, the
runs under results/), then copied here as a palette PNG of at most 64 colours (scaled down when large).
"""

import subprocess
import sys
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "figures"

# name -> (command, the figures it draws, relative to ROOT)
JOBS = {
    "talk": (["figures", "--out", "figures/talk"],
             ["figures/talk/free_surface.png", "figures/talk/discharge.png", "figures/talk/lake_at_rest.png",
              "figures/talk/sph_operators.png", "figures/talk/spurious_velocity.png"]),
    "talk2d": (["figures", "--only", "lake_at_rest_2d", "--out", "figures/talk"],
               ["figures/talk/lake_at_rest_2d.png"]),
    "stability": (["stability", "studies/stability.toml", "--plot", "figures/stability/stability_map"],
                  ["figures/stability/stability_map.png"]),
    "convergence": (["converge", "studies/convergence.toml", "--plot", "figures/convergence/convergence"],
                    ["figures/convergence/convergence-l2dx.png"]),
    "speed": (["speed", "studies/speed_vs_error.toml"], ["figures/speed_vs_error/work_precision.png"]),
}


def shrink(source: Path, target: Path, colours: int = 64, budget: int = 260_000) -> None:
    """A palette copy of ``source``, scaled down by steps of 0.8 while above ``budget`` bytes."""
    image = Image.open(source).convert("RGB")
    while True:
        image.quantize(colors=colours, method=Image.Quantize.MEDIANCUT).save(target, optimize=True)
        if target.stat().st_size <= budget or image.width < 800:
            return
        image = image.resize((round(0.8 * image.width), round(0.8 * image.height)), Image.Resampling.LANCZOS)


def main(names) -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for name in names or JOBS:
        command, drawn = JOBS[name]
        subprocess.run([sys.executable, "-m", "swebench", *command], cwd=ROOT, check=True,
                       stdout=subprocess.DEVNULL)
        for path in drawn:
            shrink(ROOT / path, OUT / Path(path).name)
            print(OUT / Path(path).name, (OUT / Path(path).name).stat().st_size // 1024, "KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
