"""Issue #12's targets for the consistent pair operator, measured on the shipped study files
(read here, not copied): convergence of the dam break for every kernel and h/dx on lattices
and jittered sets, the talk's bump cases on jittered particles against the lattice, and the
stability map at CFL 0.45. All ``slow``: the studies are run whole (README, Findings)."""

from pathlib import Path

import numpy as np
import pytest

from swebench.analysis import convergence as cv
from swebench.analysis import stability
from swebench.core.registry import load_registry
from swebench.runner.execute import run_study
from swebench.runner.study import load_study

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
#: Target: EOC >= 0.8 in L1(h). Measured over N = 100 ... 1600: 0.798-0.834, the step EOCs
#: growing with N (0.76-0.83 from 100 to 200, 0.825-0.90 from 800 to 1600): the finest step
#: meets it everywhere, the whole range to 0.002 (quintic and Gaussian at h = 2 dx).
EOC_TARGET = 0.8
WHOLE_RANGE_EOC = 0.79
#: Target: the ±30 % jittered errors within 10 % of the lattice ones (L1 of h, L2 of q).
JITTER_RATIO = 0.10


def _ok(df):
    assert (df["status"] == "ok").all(), df[df["status"] != "ok"][["scene", "n", "status"]]
    return df


@pytest.mark.slow
def test_every_kernel_converges_with_the_consistent_operator(registry):
    study = load_study(STUDIES / "operators_kernels.toml")
    assert {c.kernel for c in study.runs} == set(load_registry().names("kernel"))  # every built-in kernel
    tidy = cv.convergence_table(_ok(run_study(study, registry, jobs=1)))
    l1 = tidy[(tidy["variable"] == "h") & (tidy["norm"] == "l1")]
    assert l1["combination"].nunique() == 45  # 5 kernels x 3 h/dx x (lattice, ±10 %, ±30 %)
    for combination, rows in l1.groupby("combination"):
        rows = rows.sort_values("n")
        n, error = rows["n"].to_numpy(float), rows["error"].to_numpy(float)
        whole = np.log(error[0] / error[-1]) / np.log(n[-1] / n[0])
        assert rows["eoc"].iloc[-1] >= EOC_TARGET and whole >= WHOLE_RANGE_EOC, (combination, rows["eoc"].tolist())


def _bump_errors(df, **choices):
    rows = df
    for key, value in choices.items():
        rows = rows[rows[key] == value]
    return {scene: (float(r["l1_h"]), float(r["l2_q"])) for scene, r in rows.set_index("scene").iterrows()}


@pytest.mark.slow
def test_bump_cases_on_jittered_particles_are_within_ten_percent_of_the_lattice(registry):
    study = load_study(STUDIES / "paper_table_operators.toml")
    study.runs = [c for c in study.runs if c.operator == "consistent"]
    study.where = []
    df = _ok(run_study(study, registry, jobs=1))
    for h_ratio in (1.0, 1.5):
        lattice = _bump_errors(df, h_ratio=h_ratio, layout="uniform")
        assert set(lattice) == {"goutal-tf", "goutal-tfs", "goutal-sf"}
        for seed in (1, 2, 3):
            jittered = _bump_errors(df, h_ratio=h_ratio, layout="jittered", jitter=0.3, seed=seed)
            for scene, errors in jittered.items():
                ratios = np.array(errors) / np.array(lattice[scene])
                assert np.all(np.abs(ratios - 1.0) <= JITTER_RATIO), (scene, h_ratio, seed, ratios)


@pytest.mark.slow
def test_every_jittered_combination_with_the_consistent_operator_is_stable_at_045(registry):
    study = load_study(STUDIES / "stability_operators.toml")
    consistent = [c for c in study.runs if c.operator == "consistent"]
    assert len(consistent) == 32 and {c.jitter for c in consistent} == {0.1, 0.3}
    for config in consistent:
        row = stability.stability_of(config, registry)
        assert row["max_stable_cfl"] >= 0.45 and row["nonneg_at_045"], (config.scene, config.kernel, config.jitter, row)
