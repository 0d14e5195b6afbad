"""The fast paths of the 2D particle set-up give the results of the straightforward ones:
Voronoi volumes cut from bisectors against the Delaunay triangulation's, the compiled pair
coefficients against ``particles.kernel_pairs``; the set-up's memory (no huge-page advice); and ``swebench bench --setup-2d``'s rows."""

import sys
import time

import numpy as np
import pytest

from swebench.core.geometry import Domain
from swebench.engine import particles2d as p2
from swebench.engine.particles import kernel_pairs

BOX = Domain((0.0, 0.0), (2.0, 1.0))


def _points(layout, n, jitter, seed=3):
    positions, dx = (p2.square_lattice(BOX, n).positions, 2.0 / n) if layout == "square" else \
        p2.hexagonal_positions(BOX, n)
    return positions + jitter * dx * np.random.default_rng(seed).uniform(-1.0, 1.0, positions.shape), dx


@pytest.mark.parametrize("layout, jitter, periodic", [
    ("square", 0.3, (False, False)),
    ("square", 0.45, (True, True)),  # cells reaching 1.3 spacings, images shifted across both axes
    ("hexagonal", 0.0, (False, False)),  # cocircular points: zero-length edges
    ("hexagonal", 0.2, (True, False)),
])
def test_clipped_voronoi_volumes_are_the_triangulations_to_round_off(layout, jitter, periodic):
    positions, dx = _points(layout, 40, jitter)
    clipped = p2.clipped_voronoi_volumes(positions, BOX, dx, periodic)
    assert clipped is not None
    delaunay = p2.delaunay_voronoi_volumes(positions, BOX, dx, periodic)
    assert np.abs(clipped / delaunay - 1.0).max() < 1e-12
    assert abs(clipped.sum() - 2.0) < 1e-13  # they tile the box


def test_a_cell_the_neighbours_cannot_prove_complete_falls_back_to_the_triangulation(monkeypatch):
    # Within 0.9 spacings of a point there is not a whole cell: no cell is proven.
    positions, dx = _points("square", 20, 0.3)
    monkeypatch.setattr(p2, "VORONOI_RADII", (0.9,))
    assert p2.clipped_voronoi_volumes(positions, BOX, dx) is None
    called = []
    delaunay = p2.delaunay_voronoi_volumes
    monkeypatch.setattr(p2, "delaunay_voronoi_volumes", lambda *a: called.append(1) or delaunay(*a))
    volumes = p2.box_voronoi_volumes(positions, BOX, dx)
    assert called == [1] and abs(volumes.sum() - 2.0) < 1e-13


@pytest.mark.parametrize("positions, radius, message", [
    (np.array([[0.0, 0.0], [np.nan, 1.0]]), 1.0, "particle 1 is at"),
    (np.zeros((2, 2)), float("inf"), "radius must be a finite number"),
    (np.zeros((2, 2)), -1.0, "radius must be a finite number"),
])
def test_a_search_that_cannot_be_made_is_one_clear_error(positions, radius, message):
    from swebench.core.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        p2.neighbour_pairs(positions, np.zeros(2, bool), radius)


def _huge_page_advice(array):
    """Whether the memory mapping that holds the middle of ``array`` is madvised for huge pages
    (Linux; NumPy advises the 2 MiB-aligned part of the array, a mapping of its own)."""
    address = array.__array_interface__["data"][0] + array.nbytes // 2
    inside = False
    with open("/proc/self/smaps") as smaps:
        for line in smaps:
            head = line.split()[0]
            if "-" in head and not head.endswith(":"):
                low, high = (int(x, 16) for x in head.split("-"))
                inside = low <= address < high
            elif inside and head == "VmFlags:":
                return "hg" in line.split()[1:]
    raise AssertionError("the array's mapping is not in /proc/self/smaps")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="madvise and /proc/self/smaps are Linux's")
def test_set_up_arrays_are_not_advised_for_huge_pages_and_the_advice_comes_back():
    # 40 MiB, above glibc's largest mmap threshold (32 MiB): a fresh mapping every time, not
    # heap memory some earlier allocation advised; np.empty: nothing is touched.
    size = 5 * 2**20
    if not _huge_page_advice(np.empty(size)):
        pytest.skip("NumPy does not advise huge pages here")

    @p2.small_pages
    def allocate(fail):
        inner = p2.small_pages(lambda: np.empty(size))()  # nested: still off after the inner call
        if fail:
            raise ValueError
        return inner, np.empty(size)

    inner, outer = allocate(False)
    assert not _huge_page_advice(inner) and not _huge_page_advice(outer)
    assert _huge_page_advice(np.empty(size))
    with pytest.raises(ValueError):
        allocate(True)
    assert _huge_page_advice(np.empty(size))
    for stage in (p2.lattice, p2.with_ghosts, p2.neighbour_pairs, p2.build_pairs, p2.kernel_pairs_2d, p2.setup):
        assert stage.__wrapped__  # the set-up's entry points run under small_pages


def test_a_2d_particle_runs_pair_arrays_are_made_without_huge_page_advice(monkeypatch, registry):
    """The run's own pair passes after the set-up (the operator, the quality measures, the
    neighbour entries, the fixed sums) run under small_pages; the advice is back after."""
    from swebench.core.config import RunConfig
    from swebench.engine import particles2d_run as run2d

    advice = {"on": True}

    def switch(enabled):
        before, advice["on"] = advice["on"], enabled
        return before

    monkeypatch.setattr(p2, "_hugepage_switch", lambda: switch)
    stages, seen = ("apply_operator", "_particle_quality", "neighbour_entries", "fixed_sums"), {}
    for name in stages:
        original = getattr(run2d, name)
        monkeypatch.setattr(run2d, name, lambda *a, _f=original, _n=name, **k: seen.update({_n: advice["on"]}) or _f(*a, **k))

    class SetUpDone(Exception):
        pass

    def stop(*args):
        raise SetUpDone  # before the loop is compiled

    monkeypatch.setattr(run2d, "inflow_pairs", stop)
    config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=8, steps=1).resolve(registry)
    with pytest.raises(SetUpDone):
        run2d.simulate_particles_2d(config, registry.get("scene", "lake-immersed-2d").obj, registry)
    assert seen == dict.fromkeys(stages, False) and advice["on"] is True


def test_the_compiled_pair_coefficients_are_kernel_pairs_to_the_bit(registry):
    kernel = registry.get("kernel", "cubic-spline").obj
    edges = dict(left="periodic", right="periodic", bottom="wall", top="inflow")
    particles = p2.lattice(BOX, 30, "square", 0.3, periodic=(True, False))
    radius = kernel.support * 1.5 * particles.spacing
    ghosted = p2.with_ghosts(particles, BOX, edges, radius)
    left, right = p2.neighbour_pairs(ghosted.positions, ghosted.is_ghost, radius)
    dkernel = p2.kernel_derivative(kernel, 1.5 * particles.spacing)
    fast = p2.kernel_pairs_2d(ghosted.positions, ghosted.volume, left, right, dkernel)
    plain = kernel_pairs(ghosted.positions, ghosted.volume, left, right, dkernel)
    for a, b in ((fast.left, plain.left), (fast.right, plain.right), (fast.c_left, plain.c_left),
                 (fast.c_right, plain.c_right), (fast.geometry.distance, plain.geometry.distance),
                 (fast.geometry.normal, plain.geometry.normal)):
        assert np.array_equal(a, b)


def test_bench_setup_2d_rows_give_each_stage(registry):
    from swebench.analysis.bench import setup_2d_costs

    rows = setup_2d_costs(registry, sizes=(20,))
    assert [r["scheme"] for r in rows] == ["square", "hexagonal", "jittered"]
    for row in rows:
        stages = [row[k] for k in ("cpu_lattice_volumes", "cpu_ghosts", "cpu_neighbour_search", "cpu_pairs")]
        assert min(stages) >= 0.0 and row["cpu_s"] == pytest.approx(sum(stages))
        system = [row[k] for k in ("sys_lattice_volumes", "sys_ghosts", "sys_neighbour_search", "sys_pairs")]
        assert all(0.0 <= s <= c for s, c in zip(system, stages)) and row["sys_s"] == pytest.approx(sum(system))
        assert row["wall_s"] > 0.0 and row["ghosts"] > 0
    assert rows[0]["particles"] == 400 and rows[0]["pairs_per_particle"] > 12.0  # 24 neighbours, plus ghosts


@pytest.mark.slow
def test_the_jittered_set_up_of_a_million_particles_tiles_the_box(registry):
    """±30 % jittered square lattice, 1000 x 1000 in the unit square, walls, cubic spline at
    h = 1.5 Δx: the Voronoi volumes, ghosts, tree and pairs at full size, the volumes tiling the
    box. Its time is printed, not asserted (performance is measured by `swebench bench
    --setup-2d`, one command at a time: 3.4 s on the quiet machine, end of session 6)."""
    kernel = registry.get("kernel", "cubic-spline").obj
    walls = dict(left="wall", right="wall", bottom="wall", top="wall")
    start = time.process_time()
    ghosted, pairs, _ = p2.setup(Domain((0.0, 0.0), (1.0, 1.0)), walls, 1000, kernel, 1.5, jitter=0.3,
                                 name="cubic-spline")
    seconds = time.process_time() - start
    print(f"\n2D jittered set-up, 10^6 particles: {seconds:.2f} s CPU, {pairs.left.size} pairs")
    assert ghosted.real.stop == 10**6 and abs(ghosted.volume[:10**6].sum() - 1.0) < 1e-9
