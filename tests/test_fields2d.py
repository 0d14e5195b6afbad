"""Pictures of 2D fields (swebench.analysis.fields2d, ``swebench plot``): cells drawn on their
cells, particles on their triangles, 1D cuts against the exact depth, the command on stored
and new runs with one-line errors, and the 2D lake-at-rest figure's claim."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.collections import QuadMesh, TriMesh

from swebench.analysis import fields2d as f2d
from swebench.analysis.talk_figures import make_figures
from swebench.cli.main import main
from swebench.core.errors import ConfigError
from swebench.core.registry import load_registry
from swebench.core.result import Fields
from swebench.runner.execute import run_study
from swebench.runner.field_files import VTU, read_netcdf, read_vtu
from swebench.runner.store import ResultStore
from swebench.runner.study import load_study
from test_field_files import FakeRun, cell_fields

REG = load_registry()
LAKE = REG.get("scene", "lake-immersed-2d").obj  # h = 0.5 - Z, Z radial around (0.45, 0.55)
ISLAND = REG.get("scene", "lake-island-2d").obj


def lattice(n: int = 24, jitter: float = 0.3, seed: int = 0, keep=None) -> np.ndarray:
    """Jittered lattice points of the unit square (``keep(x, y)`` selects some of them)."""
    c = (np.arange(n) + 0.5) / n
    x, y = (a.ravel() for a in np.meshgrid(c, c, indexing="ij"))
    points = np.column_stack([x, y]) + jitter / n * np.random.default_rng(seed).uniform(-1, 1, (n * n, 2))
    return points if keep is None else points[keep(*points.T)]


def particles_of(scene, positions: np.ndarray, t: float = 0.0) -> Fields:
    """Particle fields equal to the scene's exact solution at their positions."""
    x, y = positions.T
    h, hu, hv = (np.asarray(a, dtype=float) + 0 * x for a in scene.exact(x, y, t))
    volume = np.full(len(x), 1.0 / len(x))
    return Fields(x.copy(), h, hu + 0.1 * x, np.asarray(scene.topography(x, y)), volume, hv=hv - 0.1 * y,
                  positions=positions)


def _axes():
    fig, ax = f2d._pyplot().subplots()
    return fig, ax


# -- drawing -----------------------------------------------------------------------------------

def test_cells_are_drawn_on_their_cells_and_particles_on_triangles():
    cells = cell_fields()
    fig, ax = _axes()
    mesh = f2d.draw_values(ax, cells, cells.h)
    assert isinstance(mesh, QuadMesh)
    assert np.array_equal(np.asarray(mesh.get_array()).reshape(4, 8), cells.h.reshape(8, 4).T)
    xs, ys = np.unique(cells.positions[:, 0]), np.unique(cells.positions[:, 1])
    assert np.allclose(f2d.cell_edges(xs), np.linspace(0, 2, 9)) and np.allclose(f2d.cell_edges(ys), np.linspace(0, 1, 5))
    cloud = particles_of(LAKE, lattice())
    assert isinstance(f2d.draw_values(ax, cloud, cloud.h), TriMesh)
    # Dry points (NaN, as free_surface gives them) are left blank: masked cells, no triangle.
    dry = cells.h.copy()
    dry[[3, 10]] = np.nan
    masked = np.ma.getmaskarray(f2d.draw_values(ax, cells, dry).get_array()).reshape(4, 8).T.ravel()
    assert np.flatnonzero(masked).tolist() == [3, 10]
    dry = cloud.h.copy()
    dry[0] = np.nan
    with_hole, values = f2d.drawn_triangles(cloud, dry)
    assert with_hole.mask[np.any(with_hole.triangles == 0, axis=1)].all() and not with_hole.mask.all()
    assert np.isfinite(values).all() and np.array_equal(values[1:], cloud.h[1:])


def test_triangles_do_not_bridge_a_hole():
    hole = lattice(keep=lambda x, y: np.hypot(x - 0.5, y - 0.5) > 0.25)
    triangulation = f2d.triangles(particles_of(LAKE, hole))
    kept = triangulation.triangles[~triangulation.mask]
    centroids = hole[kept].mean(axis=1)
    assert len(kept) > 0.9 * len(hole) and np.hypot(*(centroids - 0.5).T).min() > 0.2


def test_a_line_cut_takes_the_nearest_row_of_cells_or_the_points_near_the_line():
    cells = cell_fields()  # rows at y = 0.125, 0.375, 0.625, 0.875
    order, s = f2d.cut_points(cells, f2d.Cut("y", at=0.3))
    assert np.all(cells.positions[order, 1] == 0.375) and np.array_equal(s, np.sort(np.unique(cells.x)))
    order, s = f2d.cut_points(cells, f2d.Cut("x", at=1.99))
    assert np.all(cells.x[order] == cells.x.max()) and len(order) == 4 and np.all(np.diff(s) > 0)
    cloud = particles_of(LAKE, lattice(seed=2))
    order, s = f2d.cut_points(cloud, f2d.Cut("y", at=0.5))
    near = np.abs(cloud.positions[:, 1] - 0.5) <= 0.5 / 24
    assert sorted(order) == list(np.flatnonzero(near)) and np.all(np.diff(s) >= 0)


def test_a_radial_cut_of_the_lake_at_rest_is_its_exact_depth():
    cloud = particles_of(LAKE, lattice(seed=4))
    cut = f2d.Cut("radial", centre=(0.45, 0.55))
    order, r = f2d.cut_points(cloud, cut)
    s, h_exact = f2d.exact_on_cut(LAKE, cloud, cut, 1.0)
    assert np.array_equal(s, r) and np.all(np.diff(r) >= 0) and len(r) == 24 * 24
    assert np.max(np.abs(h_exact - cloud.h[order])) <= 1e-15
    # Radial symmetry: the depth is a function of r, growing away from the bump.
    assert np.all(np.diff(h_exact) >= -1e-15) and h_exact[-1] - h_exact[0] > 0.25


def test_a_line_cut_compares_with_the_exact_depth_on_the_line_and_none_without_one():
    cloud = particles_of(LAKE, lattice(seed=5))
    s, h = f2d.exact_on_cut(LAKE, cloud, f2d.Cut("y", at=0.55), 1.0)
    assert h == pytest.approx(0.5 - 0.3 * np.exp(-30 * (s - 0.45) ** 2), abs=1e-15)
    assert f2d.exact_on_cut(REG.get("scene", "leveque-hump-2d").obj, cloud, f2d.Cut("y", at=0.5), 0.1) is None


def test_the_figure_of_particles_around_a_dry_island():
    cloud = particles_of(ISLAND, lattice(n=20, seed=6))
    dry = cloud.h == 0
    assert dry.any() and np.isnan(f2d.free_surface(cloud)[dry]).all()  # the island: no surface, no velocity
    u, v = f2d.velocity(cloud)
    assert np.isnan(u[dry]).all() and np.isfinite(u[~dry]).all()
    cut = f2d.parse_cut("y=0.45", ISLAND.domain)
    fig = f2d.figure_fields(cloud, ISLAND, 1.0, "island", cut=cut, quiver=True)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 3
    order, _ = f2d.cut_points(cloud, cut)
    (numbers,) = [line for line in panels[2].get_lines() if line.get_label().startswith("h,")]
    assert np.array_equal(numbers.get_ydata(), cloud.h[order]) and np.min(cloud.h[order]) == 0
    (exact,) = [line for line in panels[2].get_lines() if line.get_label() == "exact h"]
    s, h = (np.asarray(a) for a in exact.get_data())
    assert np.allclose(h, np.maximum(0.4 - 0.8 * np.exp(-20 * (s - 0.5) ** 2), 0.0), rtol=0, atol=1e-15)
    assert h.min() == 0
    f2d._pyplot().close(fig)


@pytest.mark.parametrize("text, message", [("z=1", "not a cut"), ("y=abc", "not a cut"), ("y=2", "outside"),
                                           ("radial=1", "not a cut")])
def test_a_bad_cut_is_one_message_with_what_is_allowed(text, message):
    with pytest.raises(ConfigError, match=message) as error:
        f2d.parse_cut(text, LAKE.domain)
    assert "allowed: y=Y0" in str(error.value) or "outside the domain [0, 1]" in str(error.value)
    assert f2d.parse_cut("none", LAKE.domain) is None
    assert f2d.parse_cut("radial", LAKE.domain) == f2d.Cut("radial", centre=(0.5, 0.5))


# -- the command -------------------------------------------------------------------------------

def _error(capsys, argv) -> str:
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swebench: error: plot")
    return lines[0]


def test_plot_errors_are_one_line(tmp_path, capsys):
    assert "either a stored run" in _error(capsys, ["plot"])
    assert "no such run folder" in _error(capsys, ["plot", str(tmp_path / "nope")])
    assert "needs --scheme and -n" in _error(capsys, ["plot", "--scene", "lake-immersed-2d"])
    assert "is 1D" in _error(capsys, ["plot", "--scene", "goutal-sf", "--scheme", "hydrostatic-upwind", "-n", "10"])
    assert "KEY=VALUE" in _error(capsys, ["plot", "--scene", "lake-immersed-2d", "--scheme", "hydrostatic-upwind",
                                          "-n", "8", "--set", "steps"])
    assert "unknown key 'stpes'" in _error(capsys, ["plot", "--scene", "lake-immersed-2d", "--scheme",
                                                    "hydrostatic-upwind", "-n", "8", "--set", "stpes=3"])


def _stored_particle_run(tmp_path, registry, cloud, save_fields=True):
    path = tmp_path / "p.toml"
    path.write_text(f'name = "p"\n[[sweep]]\nscheme = "hydrostatic-upwind"\nscene = "lake-immersed-2d"\n'
                    f'n = 8\nsave_fields = {str(save_fields).lower()}\n')
    store = ResultStore(tmp_path / "runs")
    df = run_study(load_study(path), registry, run_fn=FakeRun(cloud), store=store)
    return store.folder(df.run_key.iloc[0])


def test_plot_draws_a_stored_particle_run(tmp_path, registry, capsys):
    cloud = particles_of(LAKE, lattice(n=12, seed=7))
    folder = _stored_particle_run(tmp_path, registry, cloud)
    assert read_vtu(folder / VTU)[0].positions.shape == (144, 2)
    out = tmp_path / "pictures" / "cloud"
    assert main(["plot", str(folder / "config.json"), "--out", str(out), "--cut", "radial=0.45,0.55", "-q"]) == 0
    assert capsys.readouterr().out.split() == [str(out) + ".png", str(out) + ".pdf"]
    assert (tmp_path / "pictures" / "cloud.png").stat().st_size > 1000
    # A stored run that fails its check is refused, naming the folder and the reason.
    (folder / VTU).write_bytes(b"garbage")
    assert "fields.vtu does not match its checksum" in _error(capsys, ["plot", str(folder)])


def test_plot_refuses_a_run_stored_without_fields(tmp_path, registry, capsys):
    folder = _stored_particle_run(tmp_path, registry, particles_of(LAKE, lattice()), save_fields=False)
    assert "without its fields" in _error(capsys, ["plot", str(folder)])


def test_plot_runs_a_2d_run_and_writes_its_netcdf_beside_the_picture(tmp_path, capsys):
    out = tmp_path / "lake"
    argv = ["plot", "--scene", "lake-immersed-2d", "--scheme", "hydrostatic-upwind", "-n", "8", "--set", "steps=5",
            "--out", str(out), "--cut", "radial=0.45,0.55", "--quiver", "-q"]
    assert main(argv) == 0
    assert capsys.readouterr().out.split() == [f"{out}.png", f"{out}.pdf", f"{out}.nc"]
    fields, attributes = read_netcdf(f"{out}.nc")
    assert attributes["scene"] == "lake-immersed-2d" and attributes["t"] > 0
    assert fields.positions.shape == (64, 2) and np.max(np.abs(fields.h + fields.z - 0.5)) <= 1e-15


def test_plot_draws_the_last_fields_of_a_failed_run_and_says_so(tmp_path, capsys, monkeypatch):
    from swebench.core.result import RunResult

    def fails(config, registry):
        return RunResult(config=config.resolve(registry).as_dict(), status="failed", t_reached=0.25,
                         reason="negative depth at (x, y) = (0.5, 0.5)", fields=cell_fields())

    monkeypatch.setattr(f2d, "run", fails)
    out = tmp_path / "failed"
    assert main(["plot", "--scene", "leveque-hump-2d", "--scheme", "hydrostatic-upwind", "-n", "8", "--out",
                 str(out), "-q"]) == 0
    printed = capsys.readouterr()
    assert printed.out.split() == [f"{out}.png", f"{out}.pdf", f"{out}.nc"]
    assert "the run failed (negative depth at (x, y) = (0.5, 0.5))" in printed.err
    assert read_netcdf(f"{out}.nc")[1]["t"] == 0.25


# -- the 2D lake at rest -------------------------------------------------------------------------

def test_the_2d_lake_at_rest_figure_names_the_schemes_it_can_compare(tmp_path):
    with pytest.raises(ConfigError, match="no pointwise source.*hydrostatic-upwind, sph-wb"):
        make_figures(REG, tmp_path, ["lake_at_rest_2d"], scheme_2d="hydrostatic-reconstruction")


def test_the_2d_lake_at_rest_figure_takes_its_scheme_from_the_command_line(tmp_path, capsys):
    argv = ["figures", "--only", "lake_at_rest_2d", "--scheme", "hydrostatic-reconstruction", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "'hydrostatic-reconstruction' has no pointwise source" in capsys.readouterr().err
    assert main([*argv[:4], "hydrostatic-upwind-2d", *argv[5:]]) == 2
    assert "hydrostatic-upwind-2d" in capsys.readouterr().err


def test_the_still_lake_ahead_of_the_pulse_is_one_stencil_reach_per_step_away():
    from swebench.core.result import RunResult

    cells = cell_fields(n=20)  # dx = 0.1
    result = RunResult(config={"n": 20, "kernel": None}, status="ok", cost={"steps": 4}, fields=cells)
    assert f2d.undisturbed_from(result, REG) == pytest.approx(0.15 + 4 * 0.1)
    cloud = particles_of(LAKE, lattice(n=25))  # spacing 0.04, cubic spline (support 2) at h = 1.5 spacings
    result = RunResult(config={"n": 25, "kernel": "cubic-spline", "h_ratio": 1.5}, status="ok", cost={"steps": 3},
                       fields=cloud)
    assert f2d.undisturbed_from(result, REG) == pytest.approx(0.15 + 3 * 2 * 1.5 * 0.04)
    result.config.update(integrator="ssp-rk3", reconstruction="mc")  # 3 stages, slopes from 2 neighbours
    assert f2d.undisturbed_from(result, REG) == pytest.approx(0.15 + 3 * 3 * 2 * 2 * 1.5 * 0.04)
    result.cost["steps"] = 100  # the pulse may have reached every point: nothing to measure
    assert np.isnan(f2d.still_water_error(result, REG))


@pytest.mark.slow  # compiles the 2D loops with the pointwise sources (about 5 s cold each)
@pytest.mark.parametrize("scheme, sources, times", [
    ("hydrostatic-upwind", ("berthon-foucher", "pointwise-fv"), (0.12, 0.24)),
    # The particles' stencil reaches 2h = 2 spacings a step: at t = 0.24 the pulse may have
    # reached every particle, so the claim is measured at t = 0.12 only.
    ("sph-wb", ("conservative-sph", "pointwise-sph"), (0.12,)),
])
def test_the_2d_lake_at_rest_figure_shows_still_water_only_with_the_well_balanced_source(tmp_path, scheme, sources,
                                                                                          times):
    paths, claim = f2d.figure_lake_at_rest_2d(REG, tmp_path, n=50, times=(0.12, 0.24), scheme=scheme)
    assert [p.name for p in paths] == ["lake_at_rest_2d.png", "lake_at_rest_2d.pdf"]
    balanced, pointwise = sources
    for t in times:
        # Ahead of the pulse (x > 0.15 + steps x reach: the hump's right half at t = 0.12) the
        # lake is at rest to round-off with the well-balanced source and moves by a fraction of
        # the pulse with the pointwise one (cells 2.3e-2 and 3.8e-3 at n = 100; particles
        # 2.8e-3 at n = 50, 1.9e-3 at n = 100, t = 0.12).
        assert claim[(balanced, t)] <= 1e-12
        assert claim[(pointwise, t)] >= 1e-3
    print(json.dumps({f"{s} t={t}": v for (s, t), v in claim.items()}))
