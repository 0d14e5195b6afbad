# Template shared by the compiled loops (see codegen.py): boundaries and primitive variables.
# Names bound by the generated header: njit, flux, pair_average, [xbar_average], source,
# and the flags HX_VARIABLES (fluxes on W = (H, Hu) with X weights) and DRY (dry states occur).
# PARALLEL (compile-time, every generated module; docs/architecture.md, "Threads"): the loops
# that opt in are compiled with parallel=PARALLEL and iterate with prange, which the header
# binds to range without PARALLEL, so that a one-thread run compiles the serial loop.

# Boundary kinds, in the order of swebench.core.scene.BOUNDARY_KINDS.
INFLOW = 0
OUTFLOW = 1
WALL = 2
TRANSMISSIVE = 3
PERIODIC = 4

# Slots of the diagnostics array every loop fills (read by swebench.engine.simulate); the
# particle loop adds its X-bar slots 5 and 6.
D_STEPS = 0
D_TIME = 1
D_STATUS = 2
D_FAIL_INDEX = 3
D_DT_REDUCTIONS = 4
D_BOUNDARY_MASS = 7
D_CLAMPED = 8
D_DT_MIN = 9
D_DT_MAX = 10
D_RESIDUAL = 11
MAX_DT_HALVINGS = 30

# Items per chunk of a threaded reduction: each chunk's partial (a largest speed, a count)
# goes to its own slot, combined in chunk order afterwards, so that a result never depends
# on the number of threads (docs/architecture.md, "Threads").
CHUNK = 2048

# Failure codes of a run.
RUNNING = 0
FINISHED = 1
NOT_FINITE = 2
NEGATIVE_DEPTH = 3
MAX_STEPS = 4
VANISHING_STEP = 5


@njit(cache=True)
def apply_boundaries(h, q, ghost, mirror, side, kinds, values, edge, g, dry_tol):
    """Set each ghost from its mirror particle and its side's boundary kind (spec section 8)."""
    for k in range(ghost.size):
        i = ghost[k]
        m = mirror[k]
        s = side[k]
        kind = kinds[s]
        if kind == WALL:
            h[i] = h[m]
            q[i] = -q[m]
        elif kind == INFLOW:
            h[i] = h[m]
            q[i] = values[s]
        elif kind == OUTFLOW:
            b = edge[s]
            hb = h[b]
            ub = q[b] / hb if hb > dry_tol else 0.0
            # The prescribed height applies only while the outflow is subcritical.
            h[i] = values[s] if ub * ub < g * hb else h[m]
            q[i] = q[m]
        else:
            h[i] = h[m]
            q[i] = q[m]


@njit(cache=True, inline="always")
def chunks(n):
    """The number of chunks of CHUNK items that cover n items."""
    return (n + CHUNK - 1) // CHUNK


@njit(cache=True)
def largest(partials):
    """The largest of the chunks' partial maxima (>= 0), in chunk order."""
    amax = 0.0
    for c in range(partials.size):
        amax = max(amax, partials[c])
    return amax


@njit(cache=True, parallel=PARALLEL)
def primitives(h, q, z, H, X, Wq, C, g, dry_tol):
    """H, X, W = (H, Hu) and the wave speed C = |u| + sqrt(gH) on W (spec section 1)."""
    for i in prange(h.size):
        hi = h[i]
        u = q[i] / hi if hi > dry_tol else 0.0
        if HX_VARIABLES:
            Hi = hi + z[i]
            Xi = hi / Hi if Hi > 0.0 else 1.0
        else:
            Hi = hi
            Xi = 1.0
        H[i] = Hi
        X[i] = Xi
        Wq[i] = Hi * u
        C[i] = abs(u) + math.sqrt(g * Hi)


@njit(cache=True)
def chunk_slots(n):
    """The slots of a threaded particle pass's n chunks, one per chunk: (first bad particle,
    non-finite, clamped depths, X-bar values outside the range, largest excursion), read back
    in particle order by :func:`first_bad_chunk`."""
    return (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.int64),
            np.empty(n, dtype=np.int64), np.empty(n))


@njit(cache=True)
def first_bad_chunk(chunk_bad, chunk_not_finite, chunk_clamped, chunk_outside, chunk_excursion):
    """A threaded particle pass's outcome from its chunks' slots, read in particle order: the
    first bad particle (-1: none), whether it is non-finite, the clamped depths and X-bar
    range diagnostics up to and including its chunk, as the serial pass counts them."""
    clamped = 0
    outside = 0
    excursion = 0.0
    for c in range(chunk_bad.size):
        clamped += chunk_clamped[c]
        outside += chunk_outside[c]
        excursion = max(excursion, chunk_excursion[c])
        if chunk_bad[c] >= 0:
            return chunk_bad[c], chunk_not_finite[c], clamped, outside, excursion
    return -1, False, clamped, outside, excursion
