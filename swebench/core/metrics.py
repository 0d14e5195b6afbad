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


def errors_against_exact(scene, fields, t: float) -> dict[str, float]:
    """Discharge and depth errors, named like ``l2_q`` and ``linf_h``."""
    h_exact, q_exact = scene.exact(fields.x, t)
    out = {}
    for var, computed, exact in (("q", fields.q, q_exact), ("h", fields.h, h_exact)):
        for norm, value in norms(computed - np.asarray(exact, dtype=float), fields.volume).items():
            out[f"{norm}_{var}"] = value
    return out
