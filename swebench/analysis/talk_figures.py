"""The talk's figures, reproducible from the command line (``swebench figures``).

Five figures by default and a sixth on request (``--only lake_at_rest_2d``), each saved as PNG
and PDF under an output folder (default ``figures/talk/``):

- ``free_surface``: h + Z and Z on TF, TFS, SF (N = 200, t_end = 600 s, stopped at the steady
  state), both schemes, with the exact free surface.
- ``discharge``: q(x) on TF, TFS, SF against the exact constant discharge, both schemes.
- ``lake_at_rest``: lake-immersed and lake-emerged after 1000 steps with the well-balanced
  sources (conservative-sph, berthon-foucher) and the pointwise ones (pointwise-sph,
  pointwise-fv): free-surface deviation h + Z - H and discharge q.
- ``sph_operators``: the raw SPH derivative Π_h, the weak D_h and the renormalised
  B⁻¹ D_h (docs/numerics.md, section 2) on uniform and jittered particles, on a constant and on
  the smoothed dam-break profile f = g h²/2, h = 3 + 2 tanh((0.5 - x)/0.05), against f'.
- ``spurious_velocity``: u = q/h over the immersed bump after 20 s, pointwise against
  well-balanced sources, both schemes.
- ``lake_at_rest_2d``: the same comparison in 2D, LeVeque's pulse over a hump
  (``leveque-hump-2d``) at four times (:func:`swebench.analysis.fields2d.figure_lake_at_rest_2d`).

:func:`make_figures` draws them; :func:`configure_parser` and :func:`cmd_figures` are the
command. The operators (:func:`raw_derivative`, :func:`weak_derivative`,
:func:`renormalised_derivative`) work on numpy arrays of particle positions and volumes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from swebench.core.config import RunConfig
from swebench.runner.run import run

DEFAULT_OUT = Path("figures/talk")
N = 200
BUMP_CASES = (("goutal-tf", "TF"), ("goutal-tfs", "TFS"), ("goutal-sf", "SF"))
SCHEMES = ("sph-wb", "hydrostatic-upwind")
STYLE = {"sph-wb": dict(color="C0", marker="o", ms=2.5, lw=0, mfc="none"),
         "hydrostatic-upwind": dict(color="C3", marker="x", ms=2.5, lw=0)}
LAKE_STEPS = 1000
SPURIOUS_T = 20.0
# well-balanced / pointwise source per scheme
SOURCES = {"sph-wb": ("conservative-sph", "pointwise-sph"),
           "hydrostatic-upwind": ("berthon-foucher", "pointwise-fv")}
G = 9.81


# -- helpers ---------------------------------------------------------------------------------

def _subplots(*args, **kwargs):
    # pyplot is imported only when a figure is drawn: the CLI builds its parser from this
    # module, and importing pyplot would cost every command 0.4 s.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    from swebench.analysis.plotting import save_figure

    return save_figure(fig, Path(out_dir) / name)


def _run(registry, **kw):
    result = run(RunConfig(save_fields=True, **kw), registry)
    if not result.ok or result.fields is None:
        raise RuntimeError(f"run {kw} failed: {result.reason}")
    return result


def _label(result) -> str:
    """The plugin combination of a run, short: scheme, flux, kernel, h/dx, pair average, source."""
    c = result.config
    parts = [c["scheme"], f"flux {c['flux']}"]
    if c.get("kernel"):
        parts.append(f"{c['kernel']} h/dx={c['h_ratio']:g}")
    parts += [f"avg {c['pair_average']}", f"source {c['source']}"]
    return ", ".join(parts)


def _bump_runs(registry):
    return {(scene, scheme): _run(registry, scene=scene, scheme=scheme, n=N, t_end=600.0, steady_tol=1e-8)
            for scene, _ in BUMP_CASES for scheme in SCHEMES}


# -- figures 1 and 2: the Goutal-Maurel bump -------------------------------------------------

def figure_free_surface(registry, out_dir, runs=None) -> list[Path]:
    """h + Z and Z on TF, TFS, SF (N = 200), both schemes, with the exact free surface."""
    runs = runs or _bump_runs(registry)
    fig, axes = _subplots(1, 3, figsize=(14, 4.8), constrained_layout=True)
    for ax, (scene_name, case) in zip(axes, BUMP_CASES):
        scene = registry.get("scene", scene_name).obj
        xf = np.linspace(*scene.domain, 1001)
        zf = np.asarray(scene.topography(xf), dtype=float)
        h_ex, _ = scene.exact(xf, 600.0)
        ax.fill_between(xf, 0.0, zf, color="0.8", label="topography Z")
        ax.plot(xf, np.asarray(h_ex) + zf, "k-", lw=1, label="exact h + Z")
        t_reached = []
        for scheme in SCHEMES:
            r = runs[(scene_name, scheme)]
            f = r.fields
            ax.plot(f.x, f.h + f.z, label=_label(r), **STYLE[scheme])
            t_reached.append(r.t_reached)
        ax.set_title(f"{case} (N = {N}, steady at t ≈ {max(t_reached):.0f} s, t_end = 600 s)", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("elevation h + Z, Z (m)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncol=2)
    fig.suptitle("Free surface over the Goutal-Maurel bump")
    return _save(fig, out_dir, "free_surface")


def figure_discharge(registry, out_dir, runs=None) -> list[Path]:
    """q(x) on TF, TFS, SF against the exact constant discharge, both schemes."""
    runs = runs or _bump_runs(registry)
    fig, axes = _subplots(1, 3, figsize=(14, 4.8), constrained_layout=True)
    for ax, (scene_name, case) in zip(axes, BUMP_CASES):
        scene = registry.get("scene", scene_name).obj
        xf = np.linspace(*scene.domain, 201)
        _, q_ex = scene.exact(xf, 600.0)
        ax.plot(xf, np.asarray(q_ex) + 0 * xf, "k-", lw=1, label="exact q (constant)")
        errors = []
        for scheme in SCHEMES:
            r = runs[(scene_name, scheme)]
            ax.plot(r.fields.x, r.fields.q, label=_label(r), **STYLE[scheme])
            errors.append(f"{scheme} {r.metrics.get('linf_q', float('nan')):.2e}")
        ax.set_title(f"{case} (N = {N}); L∞ error of q (m$^2$/s):\n" + ", ".join(errors), fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("discharge q (m$^2$/s)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncol=3)
    fig.suptitle("Discharge at the steady state (exact: constant)")
    return _save(fig, out_dir, "discharge")


# -- figures 3 and 5: lake at rest -------------------------------------------------------------

def _deviation(result, scene, t):
    """h + Z - H on wet particles/cells (NaN where dry)."""
    f = result.fields
    h_ex, _ = scene.exact(f.x, t)
    h_ex = np.asarray(h_ex, dtype=float) + 0 * f.x
    dev = f.h - h_ex
    dev[(h_ex <= 1e-12) & (f.h <= 1e-12)] = np.nan
    return dev


def figure_lake_at_rest(registry, out_dir, steps=LAKE_STEPS) -> list[Path]:
    """Lake at rest (immersed and emerged bump) after ``steps`` steps: free-surface deviation
    h + Z - H and discharge q, well-balanced against pointwise sources, both schemes."""
    scenes = (("lake-immersed", "immersed bump, H = 0.5 m"), ("lake-emerged", "emerged bump, H = 0.1 m"))
    fig, axes = _subplots(2, 2, figsize=(13, 9), constrained_layout=True, sharex=True)
    colors = {("sph-wb", 0): "C0", ("sph-wb", 1): "C1", ("hydrostatic-upwind", 0): "C2",
              ("hydrostatic-upwind", 1): "C3"}
    styles = {0: "-", 1: "--"}
    widths = {"sph-wb": 3.0, "hydrostatic-upwind": 1.2}  # thick under thin: the two coincide on a lattice
    for col, (scene_name, title) in enumerate(scenes):
        scene = registry.get("scene", scene_name).obj
        for scheme in SCHEMES:
            for k, source in enumerate(SOURCES[scheme]):
                r = _run(registry, scene=scene_name, scheme=scheme, n=N, source=source, steps=steps)
                style = dict(color=colors[(scheme, k)], ls=styles[k], lw=widths[scheme],
                             alpha=0.6 if scheme == "sph-wb" else 1.0)
                dev = _deviation(r, scene, r.t_reached)
                label = f"{_label(r)} (max |q| {np.nanmax(np.abs(r.fields.q)):.1e})"
                axes[0, col].plot(r.fields.x, dev, label=label, **style)
                axes[1, col].plot(r.fields.x, r.fields.q, label=label, **style)
        axes[0, col].set_title(f"{title}, N = {N},\nafter {steps} steps (t ≈ {r.t_reached:.1f} s)", fontsize=9)
        axes[0, col].set_ylabel("free-surface deviation h + Z - H (m)")
        axes[1, col].set_ylabel("discharge q (m$^2$/s)")
        axes[1, col].set_xlabel("x (m)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
        axes[1, col].legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.18), ncol=1)
    fig.suptitle("Lake at rest: well-balanced (solid) against pointwise (dashed) sources")
    return _save(fig, out_dir, "lake_at_rest")


def figure_spurious_velocity(registry, out_dir, t_end=SPURIOUS_T) -> list[Path]:
    """Spurious velocity u = q/h over the immersed bump after ``t_end`` seconds, pointwise
    against well-balanced sources (1D analogue of the talk's non-well-balancedness figure)."""
    scene_name = "lake-immersed"
    scene = registry.get("scene", scene_name).obj
    fig, (ax, axz) = _subplots(2, 1, figsize=(9, 6), constrained_layout=True, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    colors = {"sph-wb": ("C0", "C1"), "hydrostatic-upwind": ("C2", "C3")}
    for scheme in SCHEMES:
        for k, source in enumerate(SOURCES[scheme]):
            r = _run(registry, scene=scene_name, scheme=scheme, n=N, source=source, t_end=t_end)
            f = r.fields
            u = np.where(f.h > 1e-12, f.q / np.maximum(f.h, 1e-300), 0.0)
            ax.plot(f.x, u, color=colors[scheme][k], ls="-" if k == 0 else "--",
                    lw=3.0 if scheme == "sph-wb" else 1.2, alpha=0.6 if scheme == "sph-wb" else 1.0,
                    label=f"{_label(r)} (max |u| {np.abs(u).max():.1e} m/s)")
    ax.set_ylabel("velocity u = q/h (m/s)")
    ax.set_title(f"Lake at rest over the immersed bump (H = 0.5 m), N = {N}, t = {t_end:g} s", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    xf = np.linspace(*scene.domain, 1001)
    axz.fill_between(xf, 0, scene.topography(xf), color="0.8", label="topography Z")
    axz.axhline(0.5, color="C0", lw=0.8, label="lake level H")
    axz.set_xlabel("x (m)")
    axz.set_ylabel("Z, H (m)")
    axz.legend(fontsize=7, loc="upper right")
    fig.suptitle("Spurious currents of a non-well-balanced source")
    return _save(fig, out_dir, "spurious_velocity")


# -- figure 4: SPH operators -------------------------------------------------------------------

def particles(n=100, domain=(0.0, 1.0), jitter=0.0, seed=0):
    """Positions and volumes of ``n`` particles on ``domain``: the cell centres of a uniform
    lattice, moved by ``jitter * dx * U(-1, 1)``; volumes are Voronoi (midpoint) lengths."""
    a, b = domain
    dx = (b - a) / n
    x = a + (np.arange(n) + 0.5) * dx
    if jitter:
        x = x + jitter * dx * np.random.default_rng(seed).uniform(-1.0, 1.0, n)
    x = np.sort(x)
    edges = np.concatenate(([a], 0.5 * (x[1:] + x[:-1]), [b]))
    return x, np.diff(edges)


def kernel_pairs(x, h, kernel):
    """Pairs (i, j), i != j, with |x_i - x_j| < support * h (x sorted), and
    W'_ij = dW(x_i - x_j)/dx_i = C_1 / h² θ'(|r|/h) sign(r), r = x_i - x_j (spec section 2)."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    radius = kernel.support * h
    lo = np.searchsorted(x, x - radius, side="right")
    hi = np.searchsorted(x, x + radius, side="left")
    counts = hi - lo
    i = np.repeat(np.arange(n), counts)
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    j = lo[i] + np.arange(counts.sum()) - offsets
    keep = i != j
    i, j = i[keep], j[keep]
    r = x[i] - x[j]
    dtheta = np.frompyfunc(kernel.dtheta, 1, 1)
    dw = kernel.normalisation[1] / h**2 * dtheta(np.abs(r) / h).astype(float) * np.sign(r)
    return i, j, dw


def raw_derivative(x, w, f, h, kernel):
    """Raw SPH derivative Π_h(f')_i = Σ_j ω_j f_j W'_ij (docs/numerics.md, section 2):
    not exact for constants (Σ_j ω_j W'_ij ≠ 0 near boundaries and on irregular particles)."""
    i, j, dw = kernel_pairs(x, h, kernel)
    return np.bincount(i, weights=w[j] * f[j] * dw, minlength=len(x))


def weak_derivative(x, w, f, h, kernel):
    """Weak SPH derivative D_h(f)_i = Σ_j ω_j (f_j − f_i) W'_ij (docs/numerics.md, section 2):
    exactly zero for constants, not conservative, not exact for linear f."""
    i, j, dw = kernel_pairs(x, h, kernel)
    return np.bincount(i, weights=w[j] * (f[j] - f[i]) * dw, minlength=len(x))


def renormalised_derivative(x, w, f, h, kernel):
    """Renormalised SPH derivative B_i⁻¹ D_h(f)_i, B_i = Σ_j ω_j (x_j − x_i) W'_ij
    (docs/numerics.md, section 2): exact for linear f on any particle set, not conservative."""
    x = np.asarray(x, dtype=float)
    b = weak_derivative(x, w, x, h, kernel)
    return weak_derivative(x, w, f, h, kernel) / b


def smoothed_dam_break(x, g=G, width=0.05):
    """f = g h²/2 and f' for the smoothed dam break h = 3 + 2 tanh((0.5 - x)/width) (h = 5 | 1)."""
    h = 3.0 + 2.0 * np.tanh((0.5 - x) / width)
    dh = -2.0 / width / np.cosh((0.5 - x) / width) ** 2
    return 0.5 * g * h * h, g * h * dh


OPERATORS = (("raw Π_h(f')", raw_derivative, "C3"), ("weak D_h(f)", weak_derivative, "C1"),
             ("renormalised B⁻¹D_h(f)", renormalised_derivative, "C0"))


def operator_errors(n=100, h_ratio=1.5, jitter=0.3, seed=0, kernel=None, registry=None):
    """Max errors of the three operators on the smoothed dam break (``smooth_*``) and on a
    constant f = 1 (``const_*``), on uniform (jitter 0) and jittered particles."""
    if kernel is None:
        kernel = registry.get("kernel", "cubic-spline").obj
    out = {}
    for layout, jit in (("uniform", 0.0), ("jittered", jitter)):
        x, w = particles(n, jitter=jit, seed=seed)
        h = h_ratio / n
        f, df = smoothed_dam_break(x)
        for name, op in (("raw", raw_derivative), ("weak", weak_derivative), ("renorm", renormalised_derivative)):
            out[f"{layout}_smooth_{name}"] = float(np.abs(op(x, w, f, h, kernel) - df).max())
            out[f"{layout}_const_{name}"] = float(np.abs(op(x, w, np.ones(n), h, kernel)).max())
    return out


def figure_sph_operators(registry, out_dir, n=100, h_ratio=1.5, jitter=0.3, seed=0) -> list[Path]:
    """Raw, weak and renormalised SPH derivatives (cubic spline, h = 1.5 dx) on uniform and
    jittered particles: of f = 1 (should be 0) and of the smoothed dam break f = g h²/2."""
    kernel = registry.get("kernel", "cubic-spline").obj
    fig, axes = _subplots(2, 3, figsize=(15, 7.5), constrained_layout=True)
    for row, (layout, jit) in enumerate((("uniform", 0.0), ("jittered", jitter))):
        x, w = particles(n, jitter=jit, seed=seed)
        h = h_ratio / n
        f, df = smoothed_dam_break(x)
        where = f"{layout} particles" + (f" (jitter {jit:g} dx)" if jit else "")
        axes[row, 1].plot(x, df, "k-", lw=1.5, label="exact f'")
        for name, op, color in OPERATORS:
            label = f"{name}, cubic-spline, h = {h_ratio:g} dx"
            const = op(x, w, np.ones(n), h, kernel)
            axes[row, 0].plot(x, const, color=color, marker=".", ms=3, lw=0.8, label=label)
            d = op(x, w, f, h, kernel)
            axes[row, 1].plot(x, d, color=color, marker=".", ms=3, lw=0.8, label=label)
            err = np.abs(d - df)
            axes[row, 2].semilogy(x, np.maximum(err, 1e-16), color=color, marker=".", ms=3, lw=0.8,
                                  label=f"{name}: max {err.max():.2e}")
        axes[row, 0].set_title(f"derivative of f = 1 (exact 0), {where}", fontsize=9)
        axes[row, 0].set_ylabel("operator of f = 1 (1/m)")
        axes[row, 1].set_title(f"f = g h²/2, h = 3 + 2 tanh((0.5 - x)/0.05), {where}", fontsize=9)
        axes[row, 1].set_ylabel("f'(x) (m$^3$ s$^{-2}$ / m)")
        axes[row, 1].set_ylim(1.3 * df.min(), max(0.3 * abs(df.min()), 1.3 * df.max()))
        axes[row, 2].set_title(f"|error| of f', {where}", fontsize=9)
        axes[row, 2].set_ylabel("|operator − f'| (m$^2$ s$^{-2}$)")
        for ax in axes[row]:
            ax.set_xlabel("x (m)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"SPH operators on the smoothed dam break (N = {n}, no ghost particles): "
                 "the raw operator is inconsistent, the renormalised one exact for linear f")
    return _save(fig, out_dir, "sph_operators")


# -- all of them -------------------------------------------------------------------------------

#: Drawn by default (the 1D ones, a few seconds).
DEFAULT_FIGURES = ("free_surface", "discharge", "lake_at_rest", "sph_operators", "spurious_velocity")
#: Drawn when asked for with --only: the 2D one runs 8 runs of 200 x 100 cells.
FIGURES = DEFAULT_FIGURES + ("lake_at_rest_2d",)
SCHEME_2D = "hydrostatic-upwind"


def make_figures(registry, out_dir=DEFAULT_OUT, which=None, scheme_2d=SCHEME_2D) -> list[Path]:
    """Draw the figures named in ``which`` (default: :data:`DEFAULT_FIGURES`) into ``out_dir``;
    return the written paths (PNG and PDF of each). ``lake_at_rest_2d`` (swebench.analysis.
    fields2d) runs the scheme ``scheme_2d``."""
    which = list(DEFAULT_FIGURES if not which else which)
    unknown = [w for w in which if w not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}; figures: {', '.join(FIGURES)}")
    out_dir = Path(out_dir)
    paths: list[Path] = []
    runs = _bump_runs(registry) if {"free_surface", "discharge"} & set(which) else None
    for name in FIGURES:
        if name not in which:
            continue
        if name == "free_surface":
            paths += figure_free_surface(registry, out_dir, runs)
        elif name == "discharge":
            paths += figure_discharge(registry, out_dir, runs)
        elif name == "lake_at_rest":
            paths += figure_lake_at_rest(registry, out_dir)
        elif name == "sph_operators":
            paths += figure_sph_operators(registry, out_dir)
        elif name == "spurious_velocity":
            paths += figure_spurious_velocity(registry, out_dir)
        elif name == "lake_at_rest_2d":
            from swebench.analysis.fields2d import figure_lake_at_rest_2d

            paths += figure_lake_at_rest_2d(registry, out_dir, scheme=scheme_2d)[0]
    return paths


def configure_parser(p) -> None:
    """Add the arguments of ``swebench figures`` to an argparse (sub)parser ``p``."""
    p.add_argument("--out", default=str(DEFAULT_OUT), metavar="DIR",
                   help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--only", action="append", choices=FIGURES, metavar="NAME", default=None,
                   help=f"draw only this figure (repeatable): {', '.join(FIGURES)} (the last only when "
                        "named: the others are the default)")
    p.add_argument("--scheme", default=SCHEME_2D, metavar="SCHEME",
                   help=f"the scheme of lake_at_rest_2d, with its well-balanced and pointwise sources "
                        f"(default {SCHEME_2D}; sph-wb once it runs in 2D)")
    p.set_defaults(func=cmd_figures)


def cmd_figures(args) -> int:
    """``swebench figures``: draw the talk's figures and print the written paths."""
    from swebench.core.registry import load_registry

    registry = load_registry(plugins=getattr(args, "plugin", []) or [])
    for path in make_figures(registry, getattr(args, "out", DEFAULT_OUT), getattr(args, "only", None),
                             scheme_2d=getattr(args, "scheme", SCHEME_2D)):
        print(path)
    return 0
