"""Errors of a run's final fields against the scene's exact solution."""

from __future__ import annotations

import numpy as np


#: The error columns of a run against an exact solution, as :func:`errors_against_exact` names them.
ERROR_KEYS = tuple(f"{norm}_{var}" for var in ("q", "h") for norm in ("l1", "l2", "l2dx", "linf"))


def norms(error: np.ndarray, volume: np.ndarray) -> dict[str, float]:
    """L1 (volume-weighted), L2 as in the talk (unweighted), sqrt(volume)-weighted L2, L-infinity.

    The talk's table uses L2 = (sum e_i^2)^(1/2) with no cell-size weight (spec section 10),
    which grows with N; ``l2dx`` = (sum volume_i e_i^2)^(1/2) is the mesh-independent one.
    """
    error = np.abs(error)
    return {"l1": float(np.sum(volume * error)), "l2": float(np.sqrt(np.sum(error**2))),
            "l2dx": float(np.sqrt(np.sum(volume * error**2))), "linf": float(np.max(error))}


def exact_values(scene, fields, t: float) -> tuple[np.ndarray, ...]:
    """The scene's exact (h, q) at the fields' points and time t ((h, hu, hv) in 2D), as
    float arrays of their shape (an exact solution may return scalars for a constant state)."""
    coords = fields.coordinates
    return tuple(np.asarray(v, dtype=float) * np.ones_like(coords[0]) for v in scene.exact(*coords, t))


def errors_against_exact(scene, fields, t: float) -> dict[str, float]:
    """Discharge and depth errors, named like ``l2_q`` and ``linf_h``.

    In 2D the discharge error at a cell is the length of the discharge vector's error,
    |(hu, hv) - exact|, and the weights are the cell areas: the 1D norms with Δx -> Δx Δy."""
    h_exact, *q_exact = exact_values(scene, fields, t)
    if fields.dimension == 1:
        q_error = fields.q - q_exact[0]
    else:
        q_error = np.hypot(*(q - exact for q, exact in zip(fields.discharges, q_exact)))
    out = {}
    for var, error in (("q", q_error), ("h", fields.h - h_exact)):
        for norm, value in norms(error, fields.volume).items():
            out[f"{norm}_{var}"] = value
    return out
