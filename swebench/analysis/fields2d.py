"""Pictures of 2D fields (``swebench plot``) and the 2D lake-at-rest figure.

Any :class:`~swebench.core.result.Fields` with (n, 2) positions is drawn: cells of a Cartesian
grid (the 2D finite volumes) with ``pcolormesh`` on their own cells, any other set of points
(particles) with ``tripcolor`` on their Delaunay triangles (those much longer than the
particle spacing, across a hole or a dry island, left out). A figure shows the free surface
h + Z (with contours of Z), the speed |u| (optionally the velocity as arrows) and a 1D cut of
h against the scene's exact solution where it has one: along a line y = y0 or x = x0 (the
row of cells nearest to it, or the points within half a spacing of it) or radially,
h against |x − c| of every point.

:func:`figure_lake_at_rest_2d` is the 2D version of the talk's "lake at rest with and without
the well-balanced scheme": LeVeque's (1998) small pulse over a hump, the free-surface
perturbation at a few times, with a well-balanced and a pointwise source.
"""

from __future__ import annotations

import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.runner.field_files import VTU, field_files, grid_axes, read_npz
from swebench.runner.run import run
from swebench.runner.store import ResultStore, load_description, read_row, run_folder

DEFAULT_OUT = Path("figures/fields")
#: Depth below which a point counts as dry (no velocity drawn).
DRY_DEPTH = 1e-10
#: Delaunay triangles with an edge longer than this many particle spacings are not drawn.
LONGEST_EDGE = 2.5
#: Arrows of --quiver along the longest side.
ARROWS = 24


# -- what is drawn -------------------------------------------------------------------------------

def _pyplot():
    # Imported when a figure is drawn: the CLI builds its parser from this module.
    from swebench.analysis import plotting

    return plotting.plt


def spacing(fields) -> float:
    """The typical distance between neighbouring points: sqrt of the median cell area."""
    return float(np.sqrt(np.median(fields.volume)))


def cell_edges(centres: np.ndarray) -> np.ndarray:
    """The cell edges of sorted cell centres (midpoints, the ends half a cell out)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate(([2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]))


def draw_values(ax, fields, values, **style):
    """Draw ``values`` (one per point) on ``ax``: pcolormesh on a grid's cells, tripcolor on
    scattered points; returns the artist (for a colour bar)."""
    axes = grid_axes(fields.positions)
    if axes is not None:
        xs, ys = axes
        grid = np.asarray(values, dtype=float).reshape(xs.size, ys.size).T
        return ax.pcolormesh(cell_edges(xs), cell_edges(ys), np.ma.masked_invalid(grid), **style)
    return ax.tripcolor(*drawn_triangles(fields, values), shading="gouraud", **style)


def drawn_triangles(fields, values):
    """(triangulation, values) that tripcolor draws: :func:`triangles` without those with a
    corner where ``values`` is NaN (a dry point), the NaNs set to 0 (they are not drawn)."""
    triangulation = triangles(fields)
    values = np.asarray(values, dtype=float)
    if np.isnan(values).any():
        triangulation.set_mask(triangulation.mask | np.isnan(values)[triangulation.triangles].any(axis=1))
        values = np.nan_to_num(values)
    return triangulation, values


def triangles(fields):
    """The Delaunay triangulation of scattered points, without the triangles that have an
    edge longer than LONGEST_EDGE spacings (they would bridge holes and concave edges)."""
    from matplotlib.tri import Triangulation

    x, y = fields.positions.T
    triangulation = Triangulation(x, y)
    corners = triangulation.triangles
    edges = np.stack([np.hypot(x[corners[:, a]] - x[corners[:, b]], y[corners[:, a]] - y[corners[:, b]])
                      for a, b in ((0, 1), (1, 2), (2, 0))])
    triangulation.set_mask(edges.max(axis=0) > LONGEST_EDGE * spacing(fields))
    return triangulation


def free_surface(fields) -> np.ndarray:
    """h + Z, NaN where the depth is below DRY_DEPTH (a dry cell has no free surface)."""
    return np.where(fields.h > DRY_DEPTH, fields.h + fields.z, np.nan)


def velocity(fields) -> tuple[np.ndarray, np.ndarray]:
    """u = hu/h and v = hv/h, NaN where the depth is below DRY_DEPTH."""
    wet = fields.h > DRY_DEPTH
    depth = np.where(wet, fields.h, 1.0)
    return np.where(wet, fields.q / depth, np.nan), np.where(wet, fields.hv / depth, np.nan)


# -- cuts ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Cut:
    """A 1D cut: along y = ``at`` (kind "y"), along x = ``at`` (kind "x"), or radial around
    ``centre`` (kind "radial")."""

    kind: str
    at: float = 0.0
    centre: tuple[float, float] = (0.0, 0.0)

    def describe(self) -> str:
        if self.kind == "radial":
            return f"radial around ({self.centre[0]:g}, {self.centre[1]:g})"
        return f"along {self.kind} = {self.at:g}"


def parse_cut(text: str, domain) -> Cut | None:
    """``y=0.5``, ``x=1``, ``radial`` (around the box's centre), ``radial=0.5,0.5`` or ``none``."""
    allowed = "y=Y0 (along a line y = Y0), x=X0, radial (around the centre), radial=CX,CY, or none"
    kind, _, value = (text or "").replace(" ", "").partition("=")
    if kind == "none" and not value:
        return None
    try:
        if kind == "radial":
            centre = (tuple(float(v) for v in value.split(",")) if value
                      else tuple(0.5 * (a + b) for a, b in zip(domain.lower, domain.upper)))
            if len(centre) != 2:
                raise ValueError
            return Cut("radial", centre=centre)
        if kind in ("x", "y"):
            at = float(value)
            axis = 0 if kind == "x" else 1
            if not domain.lower[axis] <= at <= domain.upper[axis]:
                raise ConfigError(f"plot: --cut {text}: {kind} = {at:g} is outside the domain "
                                  f"[{domain.lower[axis]:g}, {domain.upper[axis]:g}]")
            return Cut(kind, at=at)
    except ValueError:
        pass
    raise ConfigError(f"plot: --cut {text!r} is not a cut; allowed: {allowed}")


def cut_points(fields, cut: Cut) -> tuple[np.ndarray, np.ndarray]:
    """(indices of the points on the cut, their coordinate along it), sorted along it: for a
    line, the grid's row (column) of cells nearest to it or the points within half a spacing
    of it; radially, every point, by its distance to the centre."""
    x, y = fields.positions.T
    if cut.kind == "radial":
        r = np.hypot(x - cut.centre[0], y - cut.centre[1])
        order = np.argsort(r, kind="stable")
        return order, r[order]
    across, along = (y, x) if cut.kind == "y" else (x, y)
    axes = grid_axes(fields.positions)
    if axes is not None:
        levels = axes[1] if cut.kind == "y" else axes[0]
        nearest = levels[np.argmin(np.abs(levels - cut.at))]
        chosen = np.flatnonzero(across == nearest)
    else:
        chosen = np.flatnonzero(np.abs(across - cut.at) <= 0.5 * spacing(fields))
    order = chosen[np.argsort(along[chosen], kind="stable")]
    return order, along[order]


def exact_on_cut(scene, fields, cut: Cut, t: float, samples: int = 801):
    """The scene's exact depth along the cut at time t as (s, h), None without an exact
    solution: on a fine line for a line cut, at the points themselves for a radial one."""
    if getattr(scene, "exact", None) is None:
        return None
    if cut.kind == "radial":
        order, r = cut_points(fields, cut)
        x, y = fields.positions[order].T
    else:
        lower, upper = scene.domain.lower, scene.domain.upper
        axis = 0 if cut.kind == "y" else 1
        r = np.linspace(lower[axis], upper[axis], samples)
        x, y = (r, np.full_like(r, cut.at)) if cut.kind == "y" else (np.full_like(r, cut.at), r)
    h = np.asarray(scene.exact(x, y, t)[0], dtype=float) + 0.0 * r
    return r, h


# -- one run's figure ----------------------------------------------------------------------------

def figure_fields(fields, scene=None, t: float = 0.0, title: str = "", cut: Cut | None = None,
                  quiver: bool = False):
    """The figure of one 2D run: h + Z, |u| (arrows with ``quiver``) and, with ``cut``, h
    along it against the exact depth. Returns the matplotlib figure."""
    if fields is None or fields.dimension != 2:
        raise ConfigError("plot: the fields are not 2D (swebench plot draws runs of 2D scenes)")
    plt = _pyplot()
    panels = 3 if cut is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.4), constrained_layout=True)
    surface = draw_values(axes[0], fields, free_surface(fields), cmap="viridis")
    fig.colorbar(surface, ax=axes[0], label="h + Z (m)")
    _topography_contours(axes[0], fields)
    axes[0].set_title("free surface h + Z (blank where dry), contours of Z", fontsize=9)
    u, v = velocity(fields)
    speed = draw_values(axes[1], fields, np.hypot(u, v), cmap="magma")
    fig.colorbar(speed, ax=axes[1], label="|u| (m/s)")
    axes[1].set_title("speed |u|" + (" and velocity" if quiver else ""), fontsize=9)
    if quiver:
        _arrows(axes[1], fields, u, v)
    for ax in axes[:2]:
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    if cut is not None:
        _draw_cut(axes[2], fields, scene, t, cut)
        _mark_cut(axes[0], cut)
    fig.suptitle(title or f"t = {t:g} s", fontsize=10)
    return fig


def _topography_contours(ax, fields, levels: int = 6) -> None:
    if np.ptp(fields.z) <= 0:
        return
    axes = grid_axes(fields.positions)
    if axes is not None:
        ax.contour(axes[0], axes[1], fields.z.reshape(axes[0].size, axes[1].size).T, levels=levels,
                   colors="w", linewidths=0.6, alpha=0.7)
    else:
        ax.tricontour(triangles(fields), fields.z, levels=levels, colors="w", linewidths=0.6, alpha=0.7)


def _arrows(ax, fields, u, v) -> None:
    """About ARROWS arrows along the longest side, at the points nearest a regular lattice."""
    from scipy.spatial import cKDTree

    x, y = fields.positions.T
    step = max(np.ptp(x), np.ptp(y)) / ARROWS
    gx, gy = np.meshgrid(np.arange(x.min(), x.max() + step / 2, step), np.arange(y.min(), y.max() + step / 2, step))
    _, nearest = cKDTree(fields.positions).query(np.column_stack([gx.ravel(), gy.ravel()]))
    nearest = np.unique(nearest)
    ax.quiver(x[nearest], y[nearest], np.nan_to_num(u[nearest]), np.nan_to_num(v[nearest]), color="c",
              angles="xy", width=0.003)


def _draw_cut(ax, fields, scene, t, cut) -> None:
    order, s = cut_points(fields, cut)
    marker = dict(marker=".", ms=3, lw=0) if cut.kind == "radial" or grid_axes(fields.positions) is None else {}
    ax.plot(s, fields.h[order], color="C0", label=f"h, {len(order)} points", **marker)
    exact = exact_on_cut(scene, fields, cut, t)
    if exact is not None:
        ax.plot(*exact, "k-", lw=1, label="exact h")
    ax.set_xlabel("|x − c| (m)" if cut.kind == "radial" else f"{'x' if cut.kind == 'y' else 'y'} (m)")
    ax.set_ylabel("depth h (m)")
    ax.set_title(f"h {cut.describe()}" + ("" if exact is not None else " (the scene has no exact solution)"),
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _mark_cut(ax, cut) -> None:
    if cut.kind == "y":
        ax.axhline(cut.at, color="r", lw=0.8, ls="--")
    elif cut.kind == "x":
        ax.axvline(cut.at, color="r", lw=0.8, ls="--")
    else:
        ax.plot(*cut.centre, "r+", ms=8)


# -- the 2D lake at rest (LeVeque 1998) -----------------------------------------------------------

LEVEQUE_SCENE = "leveque-hump-2d"
LEVEQUE_TIMES = (0.12, 0.24, 0.36, 0.48)
LEVEQUE_LEVEL = 1.0
LEVEQUE_PULSE_END = 0.15
#: The pulse's height: the colour scale of the figure (larger perturbations saturate).
LEVEQUE_PULSE = 0.01
#: (well-balanced, pointwise) source of each scheme that takes a source plugin.
SOURCES = {"hydrostatic-upwind": ("berthon-foucher", "pointwise-fv"), "sph-wb": ("conservative-sph", "pointwise-sph")}


def undisturbed_from(result, registry) -> float:
    """Where the water is still at rest ahead of LeVeque's pulse after ``result``'s steps in
    any scheme that is exactly at rest there: nothing beyond the pulse's end plus one
    stencil reach per stage can have moved (one cell for cells, two with a reconstruction's
    slopes, the kernel's support for particles; the integrator's stages per step)."""
    c = result.config
    reach = spacing(result.fields)
    if c.get("kernel"):
        reach *= registry.get("kernel", c["kernel"]).obj.support * (c.get("h_ratio") or 1.0)
    if (c.get("reconstruction") or "none") != "none":
        reach *= 2
    stages = len(registry.get("integrator", c.get("integrator") or "euler").obj.alpha)
    return LEVEQUE_PULSE_END + result.cost["steps"] * stages * reach


def lake_at_rest_2d_runs(registry, scheme: str = "hydrostatic-upwind", n: int = 100, times=LEVEQUE_TIMES) -> dict:
    """The runs of :func:`figure_lake_at_rest_2d`: {(source, t): RunResult}."""
    if scheme not in SOURCES:
        raise ConfigError(f"lake_at_rest_2d: scheme {scheme!r} has no pointwise source to compare with; "
                          f"schemes: {', '.join(SOURCES)}")
    runs = {}
    for source in SOURCES[scheme]:
        for t in times:
            result = run(RunConfig(scene=LEVEQUE_SCENE, scheme=scheme, n=n, t_end=t, source=source,
                                   save_fields=True), registry)
            if result.fields is None:
                raise ConfigError(f"lake_at_rest_2d: the run {scheme} {source} to t = {t:g} left no fields: "
                                  f"{result.reason}")
            runs[(source, t)] = result
    return runs


def still_water_error(result, registry) -> float:
    """max |h + Z − 1| where the lake must still be at rest (NaN when the pulse may have
    reached the domain's end)."""
    f = result.fields
    ahead = f.positions[:, 0] > undisturbed_from(result, registry)
    return float(np.max(np.abs(f.h + f.z - LEVEQUE_LEVEL)[ahead])) if ahead.any() else float("nan")


def figure_lake_at_rest_2d(registry, out_dir, scheme: str = "hydrostatic-upwind", n: int = 100,
                           times=LEVEQUE_TIMES) -> tuple[list[Path], dict]:
    """LeVeque's pulse over the hump: h + Z − 1 at ``times`` with the scheme's well-balanced
    (top row) and pointwise (bottom row) sources, one colour scale (± the pulse's height). Returns the written
    paths and the claim: {(source, t): max |h + Z − 1| ahead of the pulse}."""
    from swebench.analysis.plotting import save_figure

    runs = lake_at_rest_2d_runs(registry, scheme, n, times)
    claim = {key: still_water_error(r, registry) for key, r in runs.items()}
    plt = _pyplot()
    sources = SOURCES[scheme]
    fig, axes = plt.subplots(len(sources), len(times), figsize=(3.6 * len(times), 2.3 * len(sources) + 0.8),
                             constrained_layout=True, squeeze=False)
    for row, source in enumerate(sources):
        for col, t in enumerate(times):
            ax, r = axes[row, col], runs[(source, t)]
            image = draw_values(ax, r.fields, r.fields.h + r.fields.z - LEVEQUE_LEVEL, cmap="RdBu_r",
                                vmin=-LEVEQUE_PULSE, vmax=LEVEQUE_PULSE)
            _topography_contours(ax, r.fields, levels=4)
            edge = undisturbed_from(r, registry)
            if edge < r.fields.positions[:, 0].max():
                ax.axvline(edge, color="k", lw=0.8, ls=":")
            kind = "well-balanced" if row == 0 else "pointwise"
            ahead = claim[(source, t)]
            note = f"\nmax |h+Z−1| for x > {edge:.2f} (dotted): {ahead:.1e}" if np.isfinite(ahead) else ""
            ax.set_title(f"{kind} ({source}), t = {r.t_reached:.2f} s{note}", fontsize=8)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
    fig.colorbar(image, ax=axes, label="h + Z − 1 (m)", shrink=0.8, extend="both")
    fig.suptitle(f"LeVeque's 0.01 pulse over a hump ({LEVEQUE_SCENE}), {scheme}, n = {n}: "
                 "well-balanced (top) against pointwise (bottom) sources", fontsize=10)
    return save_figure(fig, Path(out_dir) / "lake_at_rest_2d"), claim


# -- the command -----------------------------------------------------------------------------------

def configure_parser(p) -> None:
    """The arguments of ``swebench plot``."""
    p.description = ("Draw a 2D run: the free surface h + Z, the speed |u| (--quiver: with arrows) and a 1D cut "
                     "of h against the scene's exact solution. Give a stored run's folder (a study run with "
                     "--save-fields), or --scene, --scheme and -n to run one (its fields are written beside the "
                     "picture as .nc for cells, .vtu for particles).")
    p.add_argument("run", nargs="?", metavar="RUN", help="a stored run: its folder (<results>/<study>/runs/<key>) "
                                                         "or config.json")
    p.add_argument("--scene", help="run this 2D scene instead of reading a stored run")
    p.add_argument("--scheme", default=None, help="the scheme of the run (with --scene)")
    p.add_argument("-n", type=int, default=None, help="cells or particles along the longest side (with --scene)")
    p.add_argument("--t-end", type=float, default=None, help="the run's end time (default: the scene's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="any other run key, as in a study file (flux=\"hll\", steps=100); repeatable")
    p.add_argument("--cut", default=None, metavar="CUT",
                   help="the 1D cut: y=Y0 (default: the middle of the box), x=X0, radial, radial=CX,CY, none")
    p.add_argument("--quiver", action="store_true", help="draw the velocity as arrows over the speed")
    p.add_argument("--out", default=None, metavar="STEM",
                   help=f"picture path without suffix (default {DEFAULT_OUT}/<scene>-<scheme>); PNG and PDF")


def cmd_plot(args) -> int:
    """``swebench plot``: draw a stored or a new 2D run and print the written paths."""
    from swebench.analysis.plotting import save_figure
    from swebench.runner import options

    registry, _ = options.registry_for(args)
    if (args.run is None) == (args.scene is None):
        raise ConfigError("plot: give either a stored run (RUN, a run folder) or --scene with --scheme and -n")
    if args.run is not None:
        if args.scheme or args.n or args.t_end or args.set:
            raise ConfigError("plot: --scheme, -n, --t-end and --set go with --scene, not with a stored run")
        config, fields, t = stored_run(args.run)
        written = {}
    else:
        config, fields, t, written = _new_run(args, registry)
    scene = registry.get("scene", config["scene"]).obj
    if scene.dimension != 2:
        raise ConfigError(f"plot: scene {config['scene']!r} is 1D; swebench plot draws runs of 2D scenes "
                          "(the 1D ones: swebench figures)")
    cut = parse_cut(args.cut or f"y={0.5 * (scene.domain.lower[1] + scene.domain.upper[1]):g}", scene.domain)
    title = f"{config['scene']}, {config['scheme']}, n = {config['n']}, t = {t:.4g} s"
    fig = figure_fields(fields, scene, t, title, cut=cut, quiver=args.quiver)
    stem = Path(args.out) if args.out else DEFAULT_OUT / f"{config['scene']}-{config['scheme']}"
    for path in [*save_figure(fig, stem), *_write_beside(stem, written)]:
        print(path)
    return 0


def stored_run(path) -> tuple[dict, object, float]:
    """(configuration, fields, time reached) of the run stored in ``path``, once the store
    has verified its folder (ConfigError if it fails its check or has no fields)."""
    folder = run_folder(path)
    if not folder.is_dir():
        raise ConfigError(f"plot: {path}: no such run folder")
    problem = ResultStore(folder.parent).problem(folder.name)
    if problem is not None:
        raise ConfigError(f"plot: {folder} is not a sound stored run: {problem}")
    config = load_description(folder)["config"]
    if not (folder / "fields.npz").is_file():
        raise ConfigError(f"plot: {folder} was stored without its fields; run its study again with --save-fields")
    return config, read_npz(folder / "fields.npz"), float(read_row(folder)["t_reached"])


def _new_run(args, registry):
    if args.scheme is None or args.n is None:
        raise ConfigError("plot: --scene needs --scheme and -n")
    values = {"scene": args.scene, "scheme": args.scheme, "n": args.n, **_set_values(args.set), "save_fields": True}
    if args.t_end is not None:
        values["t_end"] = args.t_end
    config = RunConfig.from_dict(values, where="plot")
    if registry.get("scene", config.scene).obj.dimension != 2:
        raise ConfigError(f"plot: scene {config.scene!r} is 1D; swebench plot draws runs of 2D scenes")
    result = run(config, registry)
    if result.fields is None:
        raise ConfigError(f"plot: the run left no fields: {result.reason}")
    if not result.ok:
        print(f"swebench: the run failed ({result.reason}); drawing its last fields", file=sys.stderr)
    attributes = {"scene": config.scene, "scheme": config.scheme, "t": result.t_reached, "label": config.label}
    return result.config, result.fields, result.t_reached, field_files(result.fields.saved(), attributes)


def _set_values(pairs) -> dict:
    """{key: value} of --set KEY=VALUE, the value read as in a study file (TOML), else text."""
    values = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"plot: --set {pair!r}: expected KEY=VALUE (e.g. flux=\"hll\", steps=100)")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        values[key.strip()] = value
    return values


def _write_beside(stem: Path, files: dict) -> list[Path]:
    """The run's netCDF or VTK file beside its picture: <stem>.nc or <stem>.vtu."""
    if stem.suffix.lower() in (".png", ".pdf"):
        stem = stem.with_suffix("")
    paths = []
    for name, data in files.items():
        path = stem.parent / f"{stem.name}{'.vtu' if name == VTU else '.nc'}"
        path.write_bytes(data)
        paths.append(path)
    return paths
