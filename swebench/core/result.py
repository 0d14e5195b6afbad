"""The outcome of one run: what was computed, what it cost, and how far it is from exact."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from swebench.core.metrics import ERROR_KEYS, exact_values


@dataclass
class Fields:
    """Final fields on the real (non-ghost) particles or cells.

    In 1D ``x`` holds the positions and ``q`` the discharge. In 2D ``positions`` holds the
    (n, 2) cell centres (``x`` is their first column), ``q`` the discharge hu and ``hv``
    the discharge along y; ``volume`` is then the cell area."""

    x: np.ndarray
    h: np.ndarray
    q: np.ndarray
    z: np.ndarray
    volume: np.ndarray
    hv: np.ndarray | None = None
    positions: np.ndarray | None = None

    @property
    def dimension(self) -> int:
        return 1 if self.positions is None else self.positions.shape[1]

    @property
    def coordinates(self) -> tuple[np.ndarray, ...]:
        """One coordinate array per axis: (x,) in 1D, (x, y) in 2D."""
        return (self.x,) if self.positions is None else tuple(self.positions.T)

    @property
    def discharges(self) -> tuple[np.ndarray, ...]:
        """The discharge per axis: (q,) in 1D, (hu, hv) in 2D."""
        return (self.q,) if self.hv is None else (self.q, self.hv)

    def saved(self) -> dict:
        """The arrays a study stores (fields.npz): x, h, q, z, volume, and hv, positions in 2D."""
        names = ("x", "h", "q", "z", "volume") + (() if self.positions is None else ("hv", "positions"))
        return {k: getattr(self, k) for k in names}


@dataclass
class RunResult:
    """One run. ``status`` is ``"ok"`` or ``"failed"``; a failed run says why, when and where.

    ``metrics`` holds the errors (``l1_q``, ``l2_q`` (the talk's unweighted L2),
    ``l2dx_q`` (sqrt(dx)-weighted, mesh independent), ``linf_q`` and the same for h when an
    exact solution exists) and the mass balance; ``cost`` holds steps and wall times;
    ``diagnostics`` holds what the scheme noticed on the way (guard hits, X-bar outside the
    neighbour range, time-step reductions). :attr:`dimension` is a column of the row.

    For a reader in Python: the final fields as ``x``, ``h``, ``q``, ``z``, the scene's exact
    solution on them at ``t_reached`` as ``exact_h``, ``exact_q`` (None without one), the
    error norms as ``errors`` and the study row as :meth:`row`.
    """

    config: dict
    status: str
    reason: str = ""
    t_reached: float = 0.0
    fail_time: float | None = None
    fail_x: float | None = None
    metrics: dict = field(default_factory=dict)
    cost: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)
    fields: Fields | None = None
    # The run's Scene (set by swebench.runner.run), whose exact solution exact_h/exact_q read.
    scene: Any = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def dimension(self) -> int | None:
        """The scene's dimension (1 or 2), from the scene or else the fields; None for a run
        that produced neither (an error row)."""
        if self.scene is not None:
            return self.scene.dimension
        return None if self.fields is None else self.fields.dimension

    @property
    def x(self) -> np.ndarray | None:
        """Positions of the real particles or cell centres (None if the run left no fields)."""
        return None if self.fields is None else self.fields.x

    @property
    def h(self) -> np.ndarray | None:
        """Final depth."""
        return None if self.fields is None else self.fields.h

    @property
    def q(self) -> np.ndarray | None:
        """Final discharge hu."""
        return None if self.fields is None else self.fields.q

    @property
    def z(self) -> np.ndarray | None:
        """Topography."""
        return None if self.fields is None else self.fields.z

    @property
    def exact_h(self) -> np.ndarray | None:
        """The exact depth at ``x`` and ``t_reached``; None where the scene has no exact solution."""
        return None if self._exact is None else self._exact[0]

    @property
    def exact_q(self) -> np.ndarray | None:
        """The exact discharge (hu in 2D) at ``x`` and ``t_reached``; None where the scene has no exact solution."""
        return None if self._exact is None else self._exact[1]

    @property
    def exact_hv(self) -> np.ndarray | None:
        """The exact discharge hv of a 2D run; None in 1D or without an exact solution."""
        return None if self._exact is None or len(self._exact) < 3 else self._exact[2]

    @cached_property
    def _exact(self) -> tuple[np.ndarray, ...] | None:
        if self.fields is None or getattr(self.scene, "exact", None) is None:
            return None
        return exact_values(self.scene, self.fields, self.t_reached)

    @property
    def errors(self) -> dict:
        """The error norms against the exact solution, named as in the study row (``l1_q``,
        ``l2_q``, ``l2dx_q``, ``linf_q``, the same for h); empty without an exact solution."""
        return {key: self.metrics[key] for key in ERROR_KEYS if key in self.metrics}

    def row(self) -> dict:
        """The flat study row of this run, as a study table holds it."""
        row = self.record()
        row.pop("_fields", None)  # the fields travel beside the row, not in it
        return row

    def record(self) -> dict:
        """One flat row for the study table: every choice made, then the outcome."""
        row = dict(self.config)
        row["dimension"] = self.dimension
        row.update(status=self.status, reason=self.reason, t_reached=self.t_reached,
                   fail_time=self.fail_time, fail_x=self.fail_x)
        row.update(self.cost)
        row.update(self.metrics)
        row.update({f"diag_{k}": v for k, v in self.diagnostics.items()})
        if self.config.get("save_fields") and self.fields is not None:
            # Carried to the study runner, which stores it beside the row (fields.npz).
            row["_fields"] = self.fields.saved()
        return row
