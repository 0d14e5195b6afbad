"""Studies on a Dask cluster give the same rows as local runs."""

import pytest

from swebench.runner.execute import run_study
from swebench.runner.study import load_study

pytest.importorskip("distributed")


def test_dask_local_cluster_results_equal_local_ones(registry, tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text('name = "tiny"\n[defaults]\nsteps = 50\nscene = "goutal-tf"\n'
                    '[[sweep]]\nscheme = ["hydrostatic-upwind", "sph-wb"]\nn = [30, 60]\n')
    study = load_study(path)
    local = run_study(study, registry, executor="serial")
    on_dask = run_study(study, registry, executor="dask", jobs=2)
    assert list(on_dask.status) == ["ok"] * 4
    for column in ("scheme", "n", "steps", "l2_q", "linf_q", "l2_h", "mass_balance"):
        assert list(on_dask[column]) == list(local[column]), column
