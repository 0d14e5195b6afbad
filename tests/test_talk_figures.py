"""The talk's figures (swebench.talk_figures): every figure writes a PNG and a PDF, the command
prints the paths, and the SPH operators of docs/numerics.md section 2 have their properties."""

import argparse

import numpy as np
import pytest

from swebench.analysis import talk_figures as tf
from swebench.core.registry import load_registry

REG = load_registry()
KERNEL = REG.get("kernel", "cubic-spline").obj
N, H_RATIO, JITTER = 100, 1.5, 0.3


@pytest.fixture(scope="module")
def bump_runs():
    return tf._bump_runs(REG)


def _check(paths, name):
    assert [p.name for p in paths] == [f"{name}.png", f"{name}.pdf"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 1000
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths[1].read_bytes()[:5] == b"%PDF-"


@pytest.fixture
def drawn(monkeypatch):
    """What each figure draws, taken from its Line2D objects just before it is saved:
    ``drawn[name][axis]`` is a list of (label, x, y)."""
    figures = {}
    save = tf._save

    def capture(fig, out_dir, name):
        figures[name] = [[(line.get_label(), np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
                          for line in ax.get_lines()] for ax in fig.axes]
        return save(fig, out_dir, name)

    monkeypatch.setattr(tf, "_save", capture)
    return figures


def _line(axis_lines, label_start):
    found = [(x, y) for label, x, y in axis_lines if label.startswith(label_start)]
    assert len(found) == 1, (label_start, [label for label, _, _ in axis_lines])
    return found[0]


def test_free_surface(tmp_path, bump_runs, drawn):
    _check(tf.figure_free_surface(REG, tmp_path, bump_runs), "free_surface")
    for axis, (scene_name, _) in zip(drawn["free_surface"], tf.BUMP_CASES):
        scene = REG.get("scene", scene_name).obj
        xf, exact = _line(axis, "exact h + Z")
        np.testing.assert_allclose(exact, scene.exact(xf, 600.0)[0] + scene.topography(xf), rtol=0, atol=1e-14)
        for scheme in tf.SCHEMES:
            run = bump_runs[(scene_name, scheme)]
            x, y = _line(axis, tf._label(run))
            np.testing.assert_array_equal(x, run.fields.x)
            np.testing.assert_array_equal(y, run.fields.h + run.fields.z)


def test_discharge(tmp_path, bump_runs, drawn):
    _check(tf.figure_discharge(REG, tmp_path, bump_runs), "discharge")
    for axis, (scene_name, _) in zip(drawn["discharge"], tf.BUMP_CASES):
        scene = REG.get("scene", scene_name).obj
        xf, exact = _line(axis, "exact q")
        np.testing.assert_array_equal(exact, np.asarray(scene.exact(xf, 600.0)[1]) + 0 * xf)
        for scheme in tf.SCHEMES:
            run = bump_runs[(scene_name, scheme)]
            x, y = _line(axis, tf._label(run))
            np.testing.assert_array_equal(x, run.fields.x)
            np.testing.assert_array_equal(y, run.fields.q)


def test_lake_at_rest(tmp_path, drawn):
    _check(tf.figure_lake_at_rest(REG, tmp_path, steps=200), "lake_at_rest")
    deviation, discharge = drawn["lake_at_rest"][0], drawn["lake_at_rest"][2]  # immersed lake
    for scheme in tf.SCHEMES:
        balanced, pointwise = (tf._run(REG, scene="lake-immersed", scheme=scheme, n=tf.N, source=source, steps=200)
                               for source in tf.SOURCES[scheme])
        for run, at_rest in ((balanced, True), (pointwise, False)):
            _, q = _line(discharge, tf._label(run))
            _, dev = _line(deviation, tf._label(run))
            np.testing.assert_array_equal(q, run.fields.q)
            assert (np.nanmax(np.abs(dev)) < 1e-12 and np.abs(q).max() < 1e-12) if at_rest else np.abs(q).max() > 1e-4


def test_sph_operators(tmp_path, drawn):
    _check(tf.figure_sph_operators(REG, tmp_path), "sph_operators")
    jittered_constant, jittered_profile = drawn["sph_operators"][3], drawn["sph_operators"][4]
    x, w = tf.particles(100, jitter=0.3, seed=0)
    f, df = tf.smoothed_dam_break(x)
    for name, op, _ in tf.OPERATORS:
        xs, const = _line(jittered_constant, name)
        np.testing.assert_array_equal(xs, x)
        np.testing.assert_allclose(const, op(x, w, np.ones(100), 1.5 / 100, KERNEL), rtol=0, atol=1e-9)
        _, d = _line(jittered_profile, name)
        np.testing.assert_allclose(d, op(x, w, f, 1.5 / 100, KERNEL), rtol=1e-13, atol=1e-9)
    _, exact = _line(jittered_profile, "exact f'")
    np.testing.assert_array_equal(exact, df)


def test_spurious_velocity(tmp_path, drawn):
    _check(tf.figure_spurious_velocity(REG, tmp_path, t_end=5.0), "spurious_velocity")
    velocity = drawn["spurious_velocity"][0]
    for scheme in tf.SCHEMES:
        balanced, pointwise = (tf._run(REG, scene="lake-immersed", scheme=scheme, n=tf.N, source=source, t_end=5.0)
                               for source in tf.SOURCES[scheme])
        _, u_balanced = _line(velocity, tf._label(balanced))
        _, u_pointwise = _line(velocity, tf._label(pointwise))
        np.testing.assert_allclose(u_pointwise, pointwise.fields.q / pointwise.fields.h, rtol=1e-14, atol=0)
        assert np.abs(u_balanced).max() < 1e-12 < 1e-3 < np.abs(u_pointwise).max()


def test_make_figures_only_and_command(tmp_path, capsys):
    p = argparse.ArgumentParser()
    tf.configure_parser(p)
    args = p.parse_args(["--out", str(tmp_path), "--only", "sph_operators", "--only", "spurious_velocity"])
    assert args.func is tf.cmd_figures
    assert tf.cmd_figures(args) == 0
    printed = capsys.readouterr().out.split()
    assert sorted(printed) == sorted(str(tmp_path / f"{n}{e}") for n in ("sph_operators", "spurious_velocity")
                                     for e in (".png", ".pdf"))
    with pytest.raises(ValueError, match="unknown figure"):
        tf.make_figures(REG, tmp_path, ["nope"])
    with pytest.raises(SystemExit):
        p.parse_args(["--only", "nope"])


# -- operators -------------------------------------------------------------------------------

def _setup(jitter):
    x, w = tf.particles(N, jitter=jitter, seed=1)
    return x, w, H_RATIO / N


def test_particles_cover_the_domain():
    x, w = tf.particles(N, jitter=JITTER, seed=1)
    assert np.all(np.diff(x) > 0) and abs(w.sum() - 1.0) < 1e-14 and np.all(w > 0)


def test_pairs_match_brute_force():
    x, w, h = _setup(JITTER)
    i, j, dw = tf.kernel_pairs(x, h, KERNEL)
    r = x[:, None] - x[None, :]
    near = (np.abs(r) < KERNEL.support * h) & ~np.eye(N, dtype=bool)
    assert set(zip(i.tolist(), j.tolist())) == set(zip(*np.nonzero(near)))
    # W'_ij > 0 when x_j > x_i, antisymmetric
    assert np.all(dw[x[j] > x[i]] > 0) and np.all(dw[x[j] < x[i]] < 0)
    eps = 1e-7 * h
    c = KERNEL.normalisation[1] / h
    theta = np.vectorize(KERNEL.theta)
    fd = c * (theta(np.abs(x[i] - x[j] + eps) / h) - theta(np.abs(x[i] - x[j] - eps) / h)) / (2 * eps)
    assert np.allclose(dw, fd, rtol=1e-5, atol=1e-6 * np.abs(dw).max())


@pytest.mark.parametrize("jitter", [0.0, JITTER])
def test_weak_derivative_of_constant_is_zero(jitter):
    x, w, h = _setup(jitter)
    assert np.abs(tf.weak_derivative(x, w, np.full(N, 3.7), h, KERNEL)).max() < 1e-12


@pytest.mark.parametrize("jitter", [0.0, JITTER])
def test_renormalised_exact_for_linear(jitter):
    x, w, h = _setup(jitter)
    d = tf.renormalised_derivative(x, w, 2.5 * x - 1.0, h, KERNEL)
    assert np.abs(d - 2.5).max() < 1e-10 * 2.5


def test_raw_derivative_of_constant_is_not_zero_on_jittered_particles():
    x, w, h = _setup(JITTER)
    raw = tf.raw_derivative(x, w, np.ones(N), h, KERNEL)
    interior = (x > 2 * h * KERNEL.support) & (x < 1 - 2 * h * KERNEL.support)
    # relative to the scale 1/h of a derivative of an O(1) function on this support
    assert np.abs(raw[interior]).max() * h > 1e-3
    # and at the boundary (no ghost particles) even on a uniform lattice
    xu, wu, _ = _setup(0.0)
    assert abs(tf.raw_derivative(xu, wu, np.ones(N), h, KERNEL)[0]) * h > 1e-1


@pytest.mark.parametrize("jitter", [0.0, JITTER])
def test_renormalised_more_accurate_than_raw_on_smooth_profile(jitter):
    x, w, h = _setup(jitter)
    f, df = tf.smoothed_dam_break(x)
    err_raw = np.abs(tf.raw_derivative(x, w, f, h, KERNEL) - df).max()
    err_ren = np.abs(tf.renormalised_derivative(x, w, f, h, KERNEL) - df).max()
    assert err_ren < 0.05 * np.abs(df).max()  # measured: about 4 % of max |f'|
    assert err_raw / err_ren > 50  # measured: about 100


def test_operator_errors_table():
    e = tf.operator_errors(registry=REG)
    assert e["uniform_const_weak"] == 0.0 and e["jittered_const_renorm"] < 1e-12
    assert e["jittered_smooth_raw"] > 50 * e["jittered_smooth_renorm"]
