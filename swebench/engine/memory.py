"""How much memory a run's time loop will need, before anything is allocated.

The estimate counts the arrays :mod:`swebench.engine.simulate` hands to the compiled loop
(the run's recorded ``memory_mb``): per particle or cell the state, the pair moments and the
scratch; per pair the two indices, the neighbour entries (two per pair) and the pair
scratch. Set-up needs more for a moment (the scene at n points, the candidate pairs):
measured peak resident memory above the process's start, 1.65 (SPH) and 1.77 (FV) times
the loop's arrays at n = 3·10⁶, hence :data:`PEAK_FACTOR`.
"""

from __future__ import annotations

import math

WORD = 8  # bytes: float64 and int64 alike
# Loop arrays per particle (h, q, z, 3 pair moments, 6 scratch, the neighbour pointer) and
# per pair (left, right, 3 neighbour arrays of two entries, 4 scratch).
WORDS_PER_PARTICLE = 13
WORDS_PER_PAIR = 12
# Per cell: h, q, z and 10 scratch arrays (4 per face, of which there are n + 1).
WORDS_PER_CELL = 13
PEAK_FACTOR = 2.0  # a run's peak memory over its loop's arrays (measured 1.65-1.77, see above)


def pairs_per_particle(support: float, h_ratio: float, jitter: float = 0.0) -> float:
    """Pairs a particle has with those to its right: on a lattice the neighbours strictly
    closer than the support radius (support × h_ratio spacings); on jittered particles
    about the radius less half a spacing, on average."""
    radius = support * h_ratio
    lattice = max(math.ceil(radius - 1e-9) - 1, 1)
    return max(lattice, radius - 0.5) if jitter > 0 else lattice


def loop_bytes(discretisation: str, n: int, support: float = 0.0, h_ratio: float = 1.0,
               jitter: float = 0.0) -> int | None:
    """The bytes of the arrays the time loop works on for ``n`` particles or cells; None for
    a discretisation this module does not know (a third-party scheme)."""
    if discretisation == "cells":
        return WORD * WORDS_PER_CELL * (n + 2)
    if discretisation == "particles":
        ghosts = 2 * (math.ceil(support * h_ratio) + 1)
        particles = n + ghosts
        pairs = particles * pairs_per_particle(support, h_ratio, jitter)
        return int(WORD * (WORDS_PER_PARTICLE * particles + WORDS_PER_PAIR * pairs))
    return None


def available_bytes() -> int | None:
    """The memory the system can give without swapping (``MemAvailable`` of /proc/meminfo),
    or None where that is not known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None
