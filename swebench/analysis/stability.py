"""Stability maps: the largest stable CFL number of every plugin combination on every scene,
with the depth sign, spurious oscillations and spurious currents at the standard CFL 0.45.

A *combination* is a run configuration without ``cfl`` (a study run, see
:mod:`swebench.runner.study`). For each one:

- ``max_stable_cfl``: found by :func:`bisect_threshold` on [:data:`CFL_LO`, :data:`CFL_HI`]
  = [0.05, 2.0]. The upper end is tried first (stable there: 2.0, no bisection), then the
  lower end (unstable there: NaN, "no stable CFL in the range"), then :data:`BISECTION_STEPS`
  = 7 halvings, so the value is the largest CFL *known* stable and the true threshold lies
  within (2.0 - 0.05) / 2**7 = 0.0152 above it. Stability is assumed monotone in the CFL.
- A run is **stable** when all of these hold (:func:`is_stable` checks the first five):
  status ``"ok"`` (the scheme did not stop: no NaN, no negative depth it could not avoid,
  no vanishing time step); no time-step halving (halving dt on a negative depth, opt-in in
  the engine, would hide an unstable CFL; bisection runs use ``max_dt_halvings = 0``, so a
  negative depth fails them); final h and q finite; min h >= 0; no
  blow-up: max|q| <= :data:`BLOWUP_FACTOR` (10) x q_scale and max h <= 10 x max h_0, where
  q_scale = max(max|q_0|, max|q_exact(t_end)| (scenes with an exact solution),
  max h_0 * sqrt(g max h_0)) (the last term keeps the scale non-zero on a lake at rest);
  and **no amplification** (:func:`amplification`): the same run from an initial state
  perturbed by :data:`PERTURBATION` (1e-8, relative on wet depths, times q_scale on wet
  discharges, fixed seed) ends at most :data:`AMPLIFICATION_TOL` (10) times farther from the
  unperturbed run than it started, in the L1 norm of (h / max h_0, q / q_scale). Without
  this test a lake at rest at CFL 1.1 passes the blow-up test with a spurious current of
  0.24 m^2/s (its perturbations grow by 6e6; they decay at CFL <= 1). Bisection runs also
  get a step budget (:func:`step_budget`): a run whose wave speeds grow a hundredfold is
  stopped as unstable instead of crawling to t_end.
- At CFL :data:`REFERENCE_CFL` = 0.45 (the talk's): ``nonneg_at_045`` (min h >= 0 and the run
  ok), ``min_h_045``, ``tv_increase`` = (TV(h_final) - TV(h_0)) / TV(h_0), TV(h) =
  sum |h_{i+1} - h_i| over the final particles/cells in x order and h_0 at the n uniform
  cell centres (normalised by max h_0 instead where TV(h_0) = 0); ``oscillations`` is true on
  the Riemann scenes of :data:`RIEMANN_SCENES` when ``tv_increase`` > :data:`TV_TOL`
  (1e-2, 1 % of the initial variation), false on them otherwise, empty elsewhere;
  ``spurious_q`` = max|q| on the
  lake-at-rest scenes of :data:`LAKE_SCENES` (exact: 0), empty elsewhere;
  ``amplification_045`` = the perturbation's amplification (< 1: it decays).

Measured on ``studies/stability.toml`` (n = 100): perturbations decay at CFL 0.45 in every
combination (amplification 1e-8 ... 0.7) except on the strong dam break (1.4 ... 2.7, the
perturbed front moves); the largest stable CFL of first-order upwinding with nearest
neighbours is 0.99 on the immersed lake (the linear limit 1) and 1.42 on the emerged lake,
whose dry crest enters the time step with the wave speed sqrt(g Z_crest) of W = (H, Hu),
sqrt(2) larger than the wet one (1.42 / sqrt 2 = 1.00); the hydrostatic reconstruction,
whose wave speeds are on (h, hu), gives 1.01 there. The TV increase at CFL 0.45 is
+0.3 ... +1 % on the dam break for HLL, Suliciu and Roe, negative for Rusanov, and
+360 ... +1860 % on particles jittered by 10 ... 30 % with the cubic spline at h = dx
(+17 ... +270 % with the Wendland kernel at h = 2 dx). Jittered particles with the cubic
spline at h = dx stop on the dam break at n = 50 at every CFL ("time step vanished").

:func:`stability_map` gives one row per combination, :func:`stability_figure` the heat map,
:func:`cmd_stability` and :func:`configure_parser` the ``swebench stability STUDY`` command.
A ``cfl`` set in the study file is ignored (the bisection chooses it); the command says so
on stderr.
"""

from __future__ import annotations

import math
import sys
import tomllib
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from swebench.runner import options

CFL_LO = 0.05
CFL_HI = 2.0
BISECTION_STEPS = 7
REFERENCE_CFL = 0.45
BLOWUP_FACTOR = 10.0
STEP_BUDGET_FACTOR = 100.0
PERTURBATION = 1e-8
AMPLIFICATION_TOL = 10.0
PERTURBATION_SEED = 20261214
TV_TOL = 1e-2
RIEMANN_SCENES = ("dam-break", "dam-break-strong", "ritter")
LAKE_SCENES = ("lake-immersed", "lake-emerged", "lake-wavy")
COLUMNS = ("scene", "combination", "scheme", "flux", "kernel", "h_ratio", "layout", "jitter", "n",
           "max_stable_cfl", "nonneg_at_045", "min_h_045", "tv_increase", "oscillations", "spurious_q",
           "amplification_045", "runs", "reason_045")
# Keys besides scheme, flux, kernel and h/dx that name a combination.
_OTHER_KEYS = ("layout", "jitter", "renormalise", "operator", "source", "pair_average", "xbar_average")


# -- bisection -------------------------------------------------------------------------------

def bisect_threshold(stable: Callable[[float], bool], lo: float = CFL_LO, hi: float = CFL_HI,
                     steps: int = BISECTION_STEPS) -> float:
    """The largest value in [lo, hi] known to satisfy ``stable`` (assumed monotone: stable
    below a threshold, unstable above it). ``hi`` if stable at hi; NaN if unstable at lo;
    otherwise ``steps`` halvings of [lo, hi], so the threshold lies in
    [result, result + (hi - lo) / 2**steps]."""
    if stable(hi):
        return hi
    if not stable(lo):
        return math.nan
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return lo


# -- one run -----------------------------------------------------------------------------------

def _initial(scene, n):
    a, b = scene.domain
    x = a + (np.arange(n) + 0.5) * (b - a) / n
    h, q, _ = scene.initial_state(x)
    return x, h, q


def q_scale(scene, n: int, t_end: float) -> float:
    """max(max|q_0|, max|q_exact(t_end)|, max h_0 sqrt(g max h_0)) at the n cell centres."""
    x, h0, q0 = _initial(scene, n)
    hmax = float(np.max(h0))
    scale = max(float(np.max(np.abs(q0))), hmax * math.sqrt(scene.g * hmax))
    if scene.exact is not None:
        try:
            _, q_ex = scene.exact(x, t_end)
            q_ex = np.asarray(q_ex, dtype=float)
            if np.all(np.isfinite(q_ex)):
                scale = max(scale, float(np.max(np.abs(q_ex))))
        except Exception:  # an exact solution that cannot be evaluated there: keep the rest
            pass
    return scale


def step_budget(scene, n: int, t_end: float, cfl: float) -> int:
    """max_steps of a bisection run: STEP_BUDGET_FACTOR times the steps a run would take at
    the initial wave speed max(|u_0| + sqrt(g (h_0 + Z))) on spacing L / n. A run that needs
    more has let its wave speeds grow a hundredfold: it is unstable, and stopping it there
    keeps the map from crawling to t_end with vanishing steps."""
    a, b = scene.domain
    x = a + (np.arange(n) + 0.5) * (b - a) / n
    h, q, z = scene.initial_state(x)
    wet = h > 0
    u = np.where(wet, np.asarray(q, float) / np.where(wet, h, 1.0), 0.0)
    speed = float(np.max(np.abs(u) + np.sqrt(scene.g * (h + z))))
    return int(STEP_BUDGET_FACTOR * t_end * speed * n / ((b - a) * cfl)) + 1000


def is_stable(result, scene, n: int) -> bool:
    """The criterion of the module docstring: ok, finite, h >= 0, no blow-up."""
    if not result.ok or result.fields is None:
        return False
    if result.diagnostics.get("dt_reductions", 0) > 0:
        return False
    h, q = np.asarray(result.fields.h, float), np.asarray(result.fields.q, float)
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(q))) or h.size == 0:
        return False
    if float(h.min()) < 0:
        return False
    _, h0, _ = _initial(scene, n)
    t_end = result.config.get("t_end") or result.t_reached
    if float(np.abs(q).max()) > BLOWUP_FACTOR * q_scale(scene, n, t_end):
        return False
    return float(h.max()) <= BLOWUP_FACTOR * float(np.max(h0))


def total_variation(x, h) -> float:
    """sum |h_{i+1} - h_i| with the points in x order."""
    order = np.argsort(np.asarray(x, float), kind="stable")
    return float(np.abs(np.diff(np.asarray(h, float)[order])).sum())


def tv_increase(result, scene, n: int) -> float:
    """(TV(h_final) - TV(h_0)) / TV(h_0) (by max h_0 where TV(h_0) = 0); NaN without fields."""
    if result.fields is None or not result.ok:
        return math.nan
    x0, h0, _ = _initial(scene, n)
    tv0 = total_variation(x0, h0)
    norm = tv0 if tv0 > 0 else max(float(np.max(h0)), 1e-300)
    return (total_variation(result.fields.x, result.fields.h) - tv0) / norm


def _perturbed_initial(initial, eps: float, q_ref: float, x):
    """The scene's initial (h, q) with a relative noise eps on the wet depths and eps * q_ref
    on the wet discharges (dry points stay dry; the noise is fixed by PERTURBATION_SEED)."""
    h, q = initial(x)
    h = np.asarray(h, float) * np.ones(np.size(x))
    q = np.asarray(q, float) * np.ones_like(h)
    noise = np.random.default_rng(PERTURBATION_SEED).uniform(-1.0, 1.0, (2, h.size))
    wet = h > 0
    return h * (1.0 + eps * noise[0]), q + eps * q_ref * noise[1] * wet


def perturbed_scene(scene, q_ref: float, eps: float = PERTURBATION):
    """``scene`` with its initial state perturbed as in :func:`_perturbed_initial`
    (``q_ref``: the discharge scale, :func:`q_scale`)."""
    return replace(scene, initial=partial(_perturbed_initial, scene.initial, eps, q_ref))


def _weighted_l1(fields, dh, dq, s_h, s_q) -> float:
    return float(np.sum(fields.volume * (np.abs(dh) / s_h + np.abs(dq) / s_q)))


def amplification(result, perturbed_result, scene, shaken, q_ref: float) -> float:
    """How much the run amplifies a small perturbation of its initial state: the weighted L1
    distance (h / max h_0, q / q_ref) between the run of ``shaken`` (the perturbed scene) and
    the run of ``scene`` at the end, over the same distance at t = 0. inf if the perturbed
    run failed."""
    if result.fields is None or not result.ok:
        return math.nan
    if perturbed_result.fields is None or not perturbed_result.ok:
        return math.inf
    f, p = result.fields, perturbed_result.fields
    h0, q0, _ = scene.initial_state(f.x)
    s_h, s_q = float(np.max(h0)) or 1.0, q_ref
    hp, qp, _ = shaken.initial_state(f.x)
    start = _weighted_l1(f, hp - h0, qp - q0, s_h, s_q)
    return _weighted_l1(f, p.h - f.h, p.q - f.q, s_h, s_q) / start if start > 0 else math.nan


# -- one combination -------------------------------------------------------------------------

def _crashed(resolved, exc):
    """The failed result of a run that raised."""
    from swebench.core.result import RunResult

    return RunResult(config=resolved.as_dict(), status="failed", reason=f"error: {type(exc).__name__}: {exc}")


def _as_config(combination):
    from swebench.core.config import RunConfig

    if isinstance(combination, RunConfig):
        return combination
    values = {k: v for k, v in dict(combination).items() if k != "cfl"}
    return RunConfig.from_dict(values, "stability combination")


def stability_of(combination, registry, run_fn: Callable | None = None) -> dict:
    """One row of the map for ``combination`` (a RunConfig or a dict of RunConfig keys; its
    ``cfl`` is ignored)."""
    from swebench.runner.combinations import combination_of

    from swebench.runner.run import raised_by

    if run_fn is None:
        from swebench.runner.run import run as run_fn
    # A halved time step already means unstable: stop there instead of crawling on.
    config = replace(_as_config(combination), save_fields=False, max_dt_halvings=0)
    scene = registry.get("scene", config.scene).obj
    resolved = config.resolve(registry, "stability combination")
    cache: dict[float, object] = {}
    t_ref = resolved.t_end or scene.t_end
    q_ref = q_scale(scene, config.n, t_ref)
    # The perturbed run calls the scheme itself, so it gets the run's datum here, as run() does.
    shaken = perturbed_scene(raised_by(scene, resolved.datum) if resolved.datum else scene, q_ref)

    def limited(cfl: float):
        if config.steps is not None:
            return replace(config, cfl=cfl)
        return replace(config, cfl=cfl, max_steps=min(config.max_steps, step_budget(scene, config.n, t_ref, cfl)))

    def run_at(cfl: float):
        cfl = round(float(cfl), 12)
        if cfl not in cache:
            try:
                cache[cfl] = run_fn(limited(cfl), registry)
            except Exception as exc:  # a crash is a failure of this CFL, not of the map
                cache[cfl] = _crashed(resolved, exc)
        return cache[cfl]

    perturbed_cache: dict[float, float] = {}

    def amplification_at(cfl: float) -> float:
        cfl = round(float(cfl), 12)
        if cfl not in perturbed_cache:
            run_config = limited(cfl).resolve(registry, "stability combination")
            try:
                other = registry.get("scheme", resolved.scheme).obj.simulate(run_config, shaken, registry)
            except Exception as exc:
                other = _crashed(resolved, exc)
            perturbed_cache[cfl] = amplification(run_at(cfl), other, scene, shaken, q_ref)
        return perturbed_cache[cfl]

    def stable(cfl: float) -> bool:
        return is_stable(run_at(cfl), scene, config.n) and amplification_at(cfl) <= AMPLIFICATION_TOL

    max_cfl = bisect_threshold(stable)
    ref = run_at(REFERENCE_CFL)
    if not ref.ok and ref.reason.startswith("negative depth"):
        # The CFL 0.45 columns describe the whole run, halvings allowed.
        ref = run_fn(replace(limited(REFERENCE_CFL), max_dt_halvings=None), registry)
    ok_ref = ref.ok and ref.fields is not None
    min_h = float(np.min(ref.fields.h)) if ok_ref else math.nan
    tv = tv_increase(ref, scene, config.n)
    given = config.as_dict()
    oscillations = ""
    if config.scene in RIEMANN_SCENES and not math.isnan(tv):
        oscillations = bool(tv > TV_TOL)
    spurious = ""
    if config.scene in LAKE_SCENES and ok_ref:
        spurious = float(np.max(np.abs(ref.fields.q)))
    return {
        "scene": config.scene, "combination": combination_of(given, [k for k in _OTHER_KEYS
                                                                      if given.get(k) not in (None, "uniform")]),
        "scheme": resolved.scheme, "flux": resolved.flux or "", "kernel": resolved.kernel or "",
        "h_ratio": resolved.h_ratio if resolved.h_ratio is not None else math.nan,
        "layout": resolved.layout or "", "jitter": resolved.jitter if resolved.jitter is not None else math.nan,
        "n": config.n, "max_stable_cfl": max_cfl,
        "nonneg_at_045": bool(ok_ref and min_h >= 0), "min_h_045": min_h, "tv_increase": tv,
        "oscillations": oscillations, "spurious_q": spurious,
        "amplification_045": amplification_at(REFERENCE_CFL) if ok_ref else math.nan,
        "runs": len(cache) + len(perturbed_cache),
        "reason_045": "" if ref.ok else ref.reason,
    }


# -- the map ---------------------------------------------------------------------------------

_worker_registry = None


def _init_worker(plugins):
    global _worker_registry
    from swebench.core.registry import load_registry

    _worker_registry = load_registry(plugins=list(plugins))


def _in_worker(config):
    return _labelled_stability_of(config, _worker_registry)


def _labelled_stability_of(config, registry) -> dict:
    from swebench.runner.status import labelled

    with labelled(config):  # status lines of its runs say which combination they belong to
        return stability_of(config, registry)


def _row_key(config, registry) -> str:
    """What a stored row depends on: the combination (as a run key) and this module's source
    (the stability criterion)."""
    import hashlib

    from swebench.runner.store import describe, run_key

    resolved = config.resolve(registry, "stability combination")
    criterion = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:8]
    return f"{run_key(describe(resolved, registry))}-{criterion}"


def _failed_row(config, exc) -> dict:
    row = dict.fromkeys(COLUMNS, "")
    row.update(scene=config.scene, combination=str(config.scheme), scheme=config.scheme, n=config.n,
               max_stable_cfl=math.nan, runs=0, reason_045=f"error: {type(exc).__name__}: {exc}")
    return row


def stability_map(study_or_path, registry, jobs: int = 1, plugins=None, store: Path | None = None,
                  force: bool = False, progress: bool = False) -> pd.DataFrame:
    """One row per combination of the study (a :class:`swebench.runner.study.Study` or a study file),
    in study order, columns :data:`COLUMNS`. The runs' ``cfl`` is ignored. With ``jobs > 1``
    the combinations go to worker processes that rebuild the registry from ``plugins``
    (default: the study's plugin list).

    With a ``store`` folder every row is written there (``<key>.json``) as soon as its
    combination is done, and a stored row is not computed again unless ``force``; a
    combination that crashes gets a row with the error and the map goes on. ``progress``
    shows a bar over the combinations on stderr."""
    import json

    from swebench.runner.study import Study, load_study

    study = study_or_path if isinstance(study_or_path, Study) else load_study(study_or_path)
    # Combinations differing only in cfl are one combination.
    configs = list(dict.fromkeys(replace(c, cfl=REFERENCE_CFL, save_fields=False) for c in study.runs))
    for config, where in zip(configs, study.where or [str(study.path)] * len(configs)):
        config.resolve(registry, where)  # bad names fail before any run
    rows: list[dict | None] = [None] * len(configs)
    paths = []
    if store is not None:
        store = Path(store)
        store.mkdir(parents=True, exist_ok=True)
        paths = [store / f"{_row_key(c, registry)}.json" for c in configs]
        if not force:
            for i, path in enumerate(paths):
                if path.is_file():
                    rows[i] = json.loads(path.read_text())

    todo = [i for i, row in enumerate(rows) if row is None]
    bar = _progress_bar(progress, len(configs), len(configs) - len(todo))

    def finish(i: int, row: dict) -> None:
        rows[i] = row
        if store is not None and not str(row.get("reason_045", "")).startswith("error:"):
            tmp = paths[i].with_suffix(".tmp")
            tmp.write_text(json.dumps(row))
            tmp.replace(paths[i])
        bar.update(1)

    try:
        _bisect_all(configs, todo, registry, jobs, list(study.plugins if plugins is None else plugins), finish)
    finally:
        bar.close()
    _add_outcome(rows)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _progress_bar(enabled: bool, total: int, done: int):
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="combination", desc="stability", file=sys.stderr,
                dynamic_ncols=True, disable=not enabled)


def _bisect_all(configs, todo, registry, jobs, specs, finish) -> None:
    """Bisect the combinations ``todo`` (indices into ``configs``), in worker processes
    when ``jobs > 1``, and hand each row to ``finish``."""
    from concurrent.futures import as_completed

    if jobs > 1 and len(todo) > 1:
        from swebench.runner.execute import worker_pool  # stops its workers on Ctrl-C or SIGTERM

        with worker_pool(min(jobs, len(todo)), _init_worker, (specs,)) as pool:
            futures = {pool.submit(_in_worker, configs[i]): i for i in todo}
            for future in as_completed(futures):
                i = futures[future]
                try:
                    finish(i, future.result())
                except Exception as exc:  # a crashed worker: this row only
                    finish(i, _failed_row(configs[i], exc))
    else:
        for i in todo:
            try:
                finish(i, _labelled_stability_of(configs[i], registry))
            except Exception as exc:
                finish(i, _failed_row(configs[i], exc))


def _add_outcome(rows) -> None:
    """Count the combinations that crashed, for the command line's exit code."""
    from swebench.runner.execute import OUTCOME

    errors = sum(str(row.get("reason_045", "")).startswith("error:") for row in rows)
    OUTCOME.add(len(rows), errors=errors, column="reason_045")


def cfl_in_file(path) -> bool:
    """Whether a study file sets ``cfl`` anywhere (it is ignored by the map)."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError):
        return False
    tables = [data.get("defaults", {})] + list(data.get("sweep", []))
    return any(isinstance(t, dict) and "cfl" in t for t in tables)


# -- the figure ------------------------------------------------------------------------------

def stability_figure(df: pd.DataFrame, path_stem, title: str | None = None) -> list[Path]:
    """Heat map of ``max_stable_cfl``: combinations on the vertical axis, scenes on the
    horizontal one, each cell annotated (``--`` where no stable CFL was found, blank where the
    combination was not run on that scene); a colorbar. Saved as PNG and PDF at ``path_stem``
    (+ .png, .pdf). Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if df.empty:
        raise ValueError("empty stability map: nothing to plot")
    scenes = list(dict.fromkeys(df["scene"]))
    combos = list(dict.fromkeys(df["combination"]))
    grid = np.full((len(combos), len(scenes)), np.nan)
    present = np.zeros(grid.shape, dtype=bool)
    for row in df.to_dict("records"):
        i, j = combos.index(row["combination"]), scenes.index(row["scene"])
        grid[i, j] = float(row["max_stable_cfl"])
        present[i, j] = True
    fig, ax = plt.subplots(figsize=(2.0 + 1.3 * len(scenes), 1.6 + 0.32 * len(combos)))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0.0, vmax=CFL_HI, aspect="auto")
    for i in range(len(combos)):
        for j in range(len(scenes)):
            if not present[i, j]:
                continue
            value = grid[i, j]
            text = "--" if math.isnan(value) else f"{value:.2f}"
            color = "black" if (math.isnan(value) or value > 0.6) else "white"
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color=color)
    ax.set_xticks(range(len(scenes)), scenes, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(combos)), combos, fontsize=7)
    ax.set_xlabel("scene")
    ax.set_ylabel("plugin combination")
    fig.colorbar(image, ax=ax, label=f"largest stable CFL (bisection on [{CFL_LO:g}, {CFL_HI:g}])")
    ax.set_title(title or "stability map: largest stable CFL", fontsize=10)
    fig.tight_layout()
    from swebench.analysis.plotting import save_figure

    return save_figure(fig, path_stem, bbox_inches="tight")


# -- the command -----------------------------------------------------------------------------

FORMATS = ("markdown", "csv")
_PRINTED = ("scene", "combination", "n", "max_stable_cfl", "nonneg_at_045", "min_h_045", "tv_increase",
            "oscillations", "spurious_q", "amplification_045", "reason_045")


def _cfl_text(value) -> str:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return ""
    return "none" if math.isnan(value) else f"{value:.3f}"


def to_markdown_map(df: pd.DataFrame) -> str:
    """The map as GitHub Markdown (CFL with 3 decimals, ``none`` where no stable CFL was found)."""
    from swebench.runner.formats import to_markdown

    return to_markdown(df[[c for c in _PRINTED if c in df]], formats={"max_stable_cfl": _cfl_text,
                                                                       "n": lambda v: str(v)})


def configure_parser(p) -> None:
    """Add the arguments of ``swebench stability`` to an argparse (sub)parser ``p``."""
    p.add_argument("study", metavar="STUDY.toml", help="study file (e.g. studies/stability.toml); cfl is ignored")
    p.add_argument("--format", choices=FORMATS, default="markdown",
                   help="markdown: the map's main columns; csv: every column")
    options.add_jobs_option(p, help="combinations bisected in parallel (default: the number of cores)")
    p.add_argument("--plot", metavar="PATH", help="also draw the heat map: PATH.png and PATH.pdf")
    options.add_store_options(p, stored="rows are stored in <results>/<study>/stability/")
    options.add_quiet_option(p)
    p.set_defaults(func=cmd_stability)


def cmd_stability(args) -> int:
    """``swebench stability STUDY``: bisect the largest stable CFL of every combination, print
    the map, optionally draw the heat map."""
    from swebench.runner.study import load_study

    study = load_study(args.study)
    if cfl_in_file(args.study):
        print(f"{args.study}: cfl is set but ignored (the bisection chooses it)", file=sys.stderr)
    registry, plugins = options.registry_for(args, study)
    store = None if getattr(args, "no_store", True) else Path(args.results) / study.name / "stability"
    df = stability_map(study, registry, jobs=getattr(args, "jobs", 1), plugins=plugins, store=store,
                       force=getattr(args, "force", False), progress=not getattr(args, "quiet", False))
    if getattr(args, "format", "markdown") == "csv":
        print(df.to_csv(index=False), end="")
    else:
        print(to_markdown_map(df), end="")
    plot = getattr(args, "plot", None)
    if plot and not df.empty:
        paths = stability_figure(df, plot, title=study.description or study.name)
        print(f"figure: {', '.join(map(str, paths))}", file=sys.stderr)
    return 0
