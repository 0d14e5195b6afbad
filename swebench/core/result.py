"""The outcome of one run: what was computed, what it cost, and how far it is from exact."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Fields:
    """Final fields on the real (non-ghost) particles or cells."""

    x: np.ndarray
    h: np.ndarray
    q: np.ndarray
    z: np.ndarray
    volume: np.ndarray


@dataclass
class RunResult:
    """One run. ``status`` is ``"ok"`` or ``"failed"``; a failed run says why, when and where.

    ``metrics`` holds the errors (``l1_q``, ``l2_q`` (the talk's unweighted L2),
    ``l2dx_q`` (sqrt(dx)-weighted, mesh independent), ``linf_q`` and the same for h when an
    exact solution exists) and the mass balance; ``cost`` holds steps and wall times;
    ``diagnostics`` holds what the scheme noticed on the way (guard hits, X-bar outside the
    neighbour range, time-step reductions).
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

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def record(self) -> dict:
        """One flat row for the study table: every choice made, then the outcome."""
        row = dict(self.config)
        row.update(status=self.status, reason=self.reason, t_reached=self.t_reached,
                   fail_time=self.fail_time, fail_x=self.fail_x)
        row.update(self.cost)
        row.update(self.metrics)
        row.update({f"diag_{k}": v for k, v in self.diagnostics.items()})
        if self.config.get("save_fields") and self.fields is not None:
            # Carried to the study runner, which stores it beside the row (fields.npz).
            row["_fields"] = {k: getattr(self.fields, k) for k in ("x", "h", "q", "z", "volume")}
        return row
