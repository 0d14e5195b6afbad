"""The plugin registry: what kernels, fluxes, averages, sources, scenes, schemes, time
integrators, pair operators and reconstructions exist.

Every plugin, built-in or third-party, is a module that implements the
``swebench_register(registry)`` hook (see :mod:`swebench.hookspecs`) and calls the
``add_*`` methods below. Built-ins are found through the ``swebench.plugins`` entry-point
group, exactly like installed third-party packages; a plugin file or module can also be
named on the command line (``--plugin path.py``) or in a study file.
"""

from __future__ import annotations

import difflib
import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, NamedTuple

import pluggy

from swebench.core import hookspecs
from swebench.core.errors import PluginError

KINDS = ("kernel", "flux", "average", "source", "scene", "scheme", "integrator", "operator", "reconstruction")
ENTRY_POINT_GROUP = "swebench.plugins"

# Roles an average plays in the hybrid scheme (spec section 4).
AVERAGE_ROLES = ("pair", "xbar")
# What a source discretisation is written for: particles (hybrid SPH-FV) or cells (FV).
SOURCE_DISCRETISATIONS = ("particles", "cells")
# alpha[k] + beta[k] of an integrator's stage may miss 1 by this much (1/3 + 2/3 in binary).
COEFFICIENT_SUM_TOL = 1e-14
# The state the numerical flux sees: W = (H, Hu) with X weights, or U = (h, hu) with X = 1.
SOURCE_VARIABLES = ("HX", "hq")


@dataclass(frozen=True)
class Entry:
    """One registered plugin.

    ``obj`` is what the engine uses (a numerical function, a scene, a scheme builder);
    ``properties`` are the declared properties that the contract tests check.
    """

    kind: str
    name: str
    obj: Any
    summary: str
    reference: str
    properties: dict = field(default_factory=dict)
    origin: str = "unknown"
    doc: str = ""

    def describe(self) -> str:
        """Human-readable documentation of the entry (used by ``swebench show``)."""
        lines = [f"{self.kind} {self.name}", "", self.summary, "", f"reference: {self.reference}"]
        if self.properties:
            lines.append("properties:")
            for key, value in sorted(self.properties.items()):
                lines.append(f"  {key}: {value}")
        lines.append(f"origin: {self.origin}")
        if self.doc:
            lines += ["", inspect.cleandoc(self.doc)]
        return "\n".join(lines)


def _first_line(doc: str | None) -> str:
    doc = inspect.cleandoc(doc or "")
    return doc.splitlines()[0].strip() if doc else ""


def _check_function(kind: str, name: str, func: Callable, nargs: int) -> None:
    if not callable(func):
        raise PluginError(f"{kind} {name!r}: expected a function, got {type(func).__name__}")
    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return
    if len(params) != nargs:
        raise PluginError(
            f"{kind} {name!r}: the function {func.__name__}{inspect.signature(func)} takes "
            f"{len(params)} arguments; a {kind} function takes {nargs}"
        )


class BrokenPlugin(NamedTuple):
    """An installed plugin that failed to import or register (``registry.broken``)."""

    name: str  # the entry point's name
    origin: str  # its distribution and entry point
    error: str


class Registry:
    """All registered plugins, by kind and name. Plugins call the ``add_*`` methods."""

    def __init__(self) -> None:
        self._entries: dict[str, dict[str, Entry]] = {kind: {} for kind in KINDS}
        self.origin = "unknown"
        self.broken: list[BrokenPlugin] = []
        # (kind, name) a broken plugin registered or tried to, rolled back: what it would have provided.
        self._lost: dict[tuple[str, str], BrokenPlugin] = {}
        self._attempted: list[tuple[str, str]] = []  # (kind, name) of the plugin registering now

    # -- adding ------------------------------------------------------------------------
    def _add(self, kind, name, obj, summary, reference, properties, doc) -> Entry:
        if not isinstance(name, str) or not name.strip():
            raise PluginError(f"{kind} registered from {self.origin}: the name must be a non-empty string")
        if not reference:
            raise PluginError(f"{kind} {name!r} from {self.origin}: every plugin must cite a reference")
        summary = summary or _first_line(doc)
        if not summary:
            raise PluginError(f"{kind} {name!r} from {self.origin}: give a summary or a docstring")
        existing = self._entries[kind].get(name)
        if existing is not None:
            raise PluginError(
                f"{kind} {name!r} is registered twice: by {existing.origin} and by {self.origin}"
            )
        entry = Entry(kind, name, obj, summary, reference, dict(properties), self.origin, doc or "")
        self._entries[kind][name] = entry
        return entry

    def add_kernel(self, name, theta, dtheta, *, support, normalisation, reference,
                   summary="", **properties) -> Entry:
        """Register an SPH kernel ``W(r, h) = C_d / h^d * theta(|r| / h)``.

        ``theta(q)`` and ``dtheta(q)`` are scalar functions of ``q >= 0`` (plain arithmetic,
        compiled by the engine); ``support`` is the radius in units of h beyond which
        theta vanishes; ``normalisation`` maps the dimension d to C_d.
        """
        self._attempt("kernel", name)
        _check_function("kernel", name, theta, 1)
        _check_function("kernel", name, dtheta, 1)
        if not (isinstance(support, (int, float)) and support > 0):
            raise PluginError(f"kernel {name!r}: support must be a positive number, got {support!r}")
        if not isinstance(normalisation, dict) or not normalisation:
            raise PluginError(f"kernel {name!r}: normalisation must map dimension -> constant")
        obj = KernelFunctions(theta, dtheta, float(support), {int(d): float(c) for d, c in normalisation.items()})
        props = {"support": float(support), "dimensions": sorted(obj.normalisation), **properties}
        return self._add("kernel", name, obj, summary, reference, props, theta.__doc__)

    def add_flux(self, name, func, *, reference, positive, summary="", **properties) -> Entry:
        """Register a two-point numerical flux ``func(h_l, q_l, h_r, q_r, g) -> (f_h, f_q)``.

        The state is (depth-like variable, discharge-like variable): W = (H, Hu) in the
        well-balanced schemes, U = (h, hu) otherwise. ``positive`` declares whether the flux
        keeps the depth non-negative under the CFL condition (checked by the tests).
        """
        self._attempt("flux", name)
        _check_function("flux", name, func, 5)
        return self._add("flux", name, func, summary, reference,
                         {"positive": bool(positive), **properties}, func.__doc__)

    def add_average(self, name, func, *, role, reference, summary="", **properties) -> Entry:
        """Register an average of the hybrid scheme.

        role ``"pair"``: ``func(f_h, x_l, H_l, x_r, H_r) -> (X_ij, H_ij)``, the pair averages
        at an interface whose mass flux is f_h, each between its two sides' values (checked by
        ``swebench check``; the X-bar range diagnostic relies on it). role ``"xbar"``: ``func(n_i, d_i, s_i, scale_i,
        x_tilde_i) -> xbar_i``, the point average X-bar of the source term, from the moments
        N_i, D_i of spec section 4, s_i = sum_j w_j W'_ij and scale_i = sum_j w_j |W'_ij|.
        """
        self._attempt("average", name)
        if role not in AVERAGE_ROLES:
            raise PluginError(f"average {name!r}: role must be one of {AVERAGE_ROLES}, got {role!r}")
        _check_function("average", name, func, 5)
        return self._add("average", name, func, summary, reference,
                         {"role": role, **properties}, func.__doc__)

    def add_source(self, name, func, *, discretisation, variables, well_balanced, reference,
                   summary="", **properties) -> Entry:
        """Register a topography source discretisation.

        discretisation ``"particles"``: ``func(a_i, b_i, s_i, dz_i, xbar_i, H_i, x_i, h_i, g)``
        from the pair moments of the hybrid scheme (see ``swebench/engine/_sph_loop.py``).
        discretisation ``"cells"``: ``func(x_m, H_m, x_p, H_p, x_i, H_i, h_i, z_m, z_p, g)``
        from the upwind interface values at i-1/2 (m) and i+1/2 (p) and the neighbour
        topographies. ``variables`` is ``"HX"`` (fluxes on W = (H, Hu), X weights) or
        ``"hq"`` (fluxes on U = (h, hu), no X weights: the textbook scheme).
        """
        self._attempt("source", name)
        if discretisation not in SOURCE_DISCRETISATIONS:
            raise PluginError(f"source {name!r}: discretisation must be one of "
                              f"{SOURCE_DISCRETISATIONS}, got {discretisation!r}")
        if variables not in SOURCE_VARIABLES:
            raise PluginError(f"source {name!r}: variables must be one of {SOURCE_VARIABLES}, got {variables!r}")
        _check_function("source", name, func, 9 if discretisation == "particles" else 10)
        props = {"discretisation": discretisation, "variables": variables,
                 "well_balanced": bool(well_balanced), **properties}
        return self._add("source", name, func, summary, reference, props, func.__doc__)

    def add_scene(self, scene, *, reference, summary="", **properties) -> Entry:
        """Register a scene (a :class:`swebench.Scene`)."""
        from swebench.core.scene import Scene

        self._attempt("scene", getattr(scene, "name", None))
        if not isinstance(scene, Scene):
            raise PluginError(f"add_scene from {self.origin}: expected a swebench.Scene, "
                              f"got {type(scene).__name__}")
        props = {"dry": scene.dry, "exact": scene.exact is not None, "steady": scene.steady,
                 "boundaries": f"{scene.left.kind}|{scene.right.kind}", **properties}
        return self._add("scene", scene.name, scene, summary or scene.description, reference,
                         props, scene.description)

    def add_scheme(self, scheme, *, reference, summary="", **properties) -> Entry:
        """Register a scheme (a :class:`swebench.Scheme`)."""
        from swebench.core.scheme import Scheme

        self._attempt("scheme", getattr(scheme, "name", None))
        if not isinstance(scheme, Scheme):
            raise PluginError(f"add_scheme from {self.origin}: expected a swebench.Scheme")
        props = {"discretisation": scheme.discretisation, "defaults": dict(scheme.defaults), **properties}
        return self._add("scheme", scheme.name, scheme, summary or scheme.summary, reference,
                         props, scheme.__doc__)

    def add_integrator(self, name, *, alpha, beta, order, reference, summary="", doc="", **properties) -> Entry:
        """Register an explicit time integrator in Shu-Osher form, as data the loops compile in.

        Stage k = 1..s is U(k) = alpha[k] U^n + beta[k] (U(k-1) + dt L(U(k-1))), U(0) = U^n,
        and U^{n+1} = U(s): each stage is a combination of U^n and an Euler step of the whole
        dt. alpha[k] + beta[k] = 1 (to rounding): the loops weigh U^n by 1 - beta[k].
        ``order`` is the declared order of accuracy; ``swebench check integrator NAME`` checks
        it, and that the weights are convex (alpha, beta >= 0: an Euler step's positivity and
        lake at rest carry over to every stage).
        """
        self._attempt("integrator", name)
        obj = Integrator(_coefficients(name, "alpha", alpha), _coefficients(name, "beta", beta))
        if len(obj.alpha) != len(obj.beta):
            raise PluginError(f"integrator {name!r}: alpha has {len(obj.alpha)} stages and beta {len(obj.beta)}; "
                              "give one alpha and one beta per stage")
        sums = [a + b for a, b in zip(obj.alpha, obj.beta)]
        if any(abs(total - 1.0) > COEFFICIENT_SUM_TOL for total in sums):
            raise PluginError(f"integrator {name!r}: alpha[k] + beta[k] must be 1 in every stage (consistency; "
                              f"the loops use 1 - beta[k] as the weight of U^n), got sums {sums}")
        if not (isinstance(order, int) and not isinstance(order, bool) and order >= 1):
            raise PluginError(f"integrator {name!r}: order must be a positive integer, got {order!r}")
        # A run's stored key digests the source of each plugin's module, found as obj.__module__:
        # point it at the registering module, so that changed coefficients change the key.
        object.__setattr__(obj, "__module__", sys._getframe(1).f_globals.get("__name__", ""))
        props = {"stages": obj.stages, "order": order, "alpha": obj.alpha, "beta": obj.beta, **properties}
        return self._add("integrator", name, obj, summary, reference, props, doc)

    def add_operator(self, name, func, *, reference, conservative, closed, consistent, summary="",
                     **properties) -> Entry:
        """Register a pair operator: the coefficients of the hybrid scheme's pair sums.

        ``func(positions, volume, geometry, c_left, c_right, constrained, face) -> (c_left, c_right)``,
        called once per particle set (NumPy, not compiled). ``positions`` (n, d) and ``volume``
        (n,) are every particle's, ghosts included; ``geometry`` is the pairs'
        :class:`~swebench.core.geometry.PairGeometry` (left, right, distance, normal n_LR);
        ``c_left``/``c_right`` the SPH coefficients w_R grad_L W_LR . n_LR and w_L grad_R W_RL . n_RL
        of each pair in sums at its left and right particle; ``constrained`` (n,) marks the
        particles whose sums the scheme uses (the real ones); pairs with equal ``face`` (an
        index per pair) are one face seen twice (a periodic image) and must get equal coefficients.
        With c_ij = w_i c (sums at i) n_ij, the declared properties are: ``conservative``,
        antisymmetric (w_L c_left = w_R c_right); ``closed``, sum_j c_ij = 0; ``consistent``,
        sum_j c_ij (x_j - x_i)^T = w_i I, at every constrained particle (``swebench check operator``).
        """
        self._attempt("operator", name)
        _check_function("operator", name, func, 7)
        props = {"conservative": bool(conservative), "closed": bool(closed), "consistent": bool(consistent),
                 **properties}
        return self._add("operator", name, func, summary, reference, props, func.__doc__)

    def add_reconstruction(self, name, func, *, order, reference, tvd, summary="", **properties) -> Entry:
        """Register a reconstruction: the limited slope of one variable in a cell or at a particle.

        ``func(a, b) -> s`` from the backward difference a = u_i - u_(i-1) and the forward
        difference b = u_(i+1) - u_i (plain arithmetic, compiled by the engine); a scheme
        reconstructs u_i -+ s / 2 at the two faces (cells), or limits the wave strength b by
        the upwind one a (wave propagation: ``func(a, b) = phi(a / b) b`` for a TVD limiter
        phi). ``order`` is 1 for no reconstruction (``func`` returns 0) or 2; ``tvd`` declares
        that s / b lies in Sweby's TVD region (``swebench check reconstruction NAME``).
        """
        self._attempt("reconstruction", name)
        _check_function("reconstruction", name, func, 2)
        if order not in (1, 2) or isinstance(order, bool):
            raise PluginError(f"reconstruction {name!r}: order must be 1 (no reconstruction) or 2, got {order!r}")
        props = {"order": order, "tvd": bool(tvd), **properties}
        return self._add("reconstruction", name, func, summary, reference, props, func.__doc__)

    def _attempt(self, kind: str, name) -> None:
        if isinstance(name, str):
            self._attempted.append((kind, name))

    # -- isolating a plugin ------------------------------------------------------------
    def register_isolated(self, hook: Callable, origin: str) -> None:
        """Call a plugin's ``swebench_register`` hook; if it raises, undo every entry it added
        (no half-registered plugin) and re-raise. What it added or tried to add is remembered,
        so that :meth:`mark_broken` can name the plugin when one of those names is asked for."""
        before = {kind: dict(table) for kind, table in self._entries.items()}
        self.origin, self._attempted = origin, []
        try:
            hook(registry=self)
        except BaseException:
            self._entries = before
            raise
        finally:
            self.origin = "unknown"
        self._attempted = []  # registered: nothing is lost

    def mark_broken(self, name: str, origin: str, error: str) -> None:
        """Record an installed plugin that failed, with the names it tried to register."""
        broken = BrokenPlugin(name, origin, error)
        self.broken.append(broken)
        for key in self._attempted:
            self._lost.setdefault(key, broken)
        self._attempted = []

    # -- looking up --------------------------------------------------------------------
    def _kind(self, kind: str) -> dict[str, Entry]:
        if kind not in self._entries:
            raise PluginError(f"unknown plugin kind {kind!r}; kinds are: {', '.join(KINDS)}")
        return self._entries[kind]

    def names(self, kind: str) -> list[str]:
        return sorted(self._kind(kind))

    def entries(self, kind: str | None = None) -> list[Entry]:
        kinds = KINDS if kind is None else (kind,)
        return [e for k in kinds for _, e in sorted(self._kind(k).items())]

    def get(self, kind: str, name: str, where: str = "") -> Entry:
        """The entry ``kind``/``name``; an unknown name lists the available ones."""
        table = self._kind(kind)
        if name in table:
            return table[name]
        at = f"{where}: " if where else ""
        lost = self._lost.get((kind, name))
        if lost is not None:
            raise PluginError(f"{at}{kind} {name!r} is unavailable: the plugin {lost.name!r} that provides it "
                              f"({lost.origin}) failed to load: {lost.error}. See `swebench plugins`.")
        close = difflib.get_close_matches(str(name), list(table), n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise PluginError(f"{at}unknown {kind} {name!r}. Available: {', '.join(sorted(table)) or 'none'}.{hint}")


@dataclass(frozen=True)
class Integrator:
    """Shu-Osher coefficients of an explicit integrator: stage k combines U^n (weight
    alpha[k]) and the Euler step from stage k - 1 (weight beta[k])."""

    alpha: tuple[float, ...]
    beta: tuple[float, ...]

    @property
    def stages(self) -> int:
        return len(self.alpha)


def _coefficients(name: str, which: str, values) -> tuple[float, ...]:
    """``values`` as a non-empty tuple of finite floats, or a PluginError saying what is wrong."""
    try:
        coefficients = tuple(float(v) for v in values if not isinstance(v, bool))
        valid = len(coefficients) == len(values) > 0 and all(math.isfinite(v) for v in coefficients)
    except (TypeError, ValueError):
        valid = False
    if not valid:
        raise PluginError(f"integrator {name!r}: {which} must be a non-empty sequence of finite numbers "
                          f"(one per stage), got {values!r}")
    return coefficients


@dataclass(frozen=True)
class KernelFunctions:
    theta: Callable[[float], float]
    dtheta: Callable[[float], float]
    support: float
    normalisation: dict[int, float]


# -- loading -------------------------------------------------------------------------------

def import_plugin_file(path: str | Path):
    """Import a plugin from a Python file under a name unique to its absolute path."""
    path = Path(path).resolve()
    if not path.is_file():
        raise PluginError(f"plugin file {str(path)!r} does not exist")
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    modname = f"swebench_plugin_{path.stem}_{digest}"
    if modname in sys.modules:
        return sys.modules[modname]
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[modname]
        raise PluginError(f"plugin file {str(path)!r} failed to import: {type(exc).__name__}: {exc}") from exc
    return module


def import_plugin(spec: str):
    """Import a plugin given as a file path (``x.py``) or a dotted module name."""
    if spec.endswith(".py") or "/" in spec or "\\" in spec:
        return import_plugin_file(spec)
    try:
        return importlib.import_module(spec)
    except Exception as exc:
        raise PluginError(f"plugin module {spec!r} failed to import: {type(exc).__name__}: {exc}") from exc


def _entry_point_modules():
    """(entry point name, origin, module or None, import error or None) of every installed plugin."""
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if ep.dist is not None else "unknown distribution"
        origin = f"{dist} (entry point {ep.name} = {ep.value})"
        try:
            yield ep.name, origin, ep.load(), None
        except Exception as exc:  # a broken third-party plugin must not stop the others
            yield ep.name, origin, None, f"{type(exc).__name__}: {exc}"


def load_registry(plugins: tuple[str, ...] | list[str] = (), entry_points: bool = True) -> Registry:
    """Build a registry from installed entry points plus the named plugin files or modules.

    An installed plugin (entry point) that fails to import or register is isolated: whatever
    it registered is rolled back, it is recorded in ``registry.broken``, and the others load.
    A plugin the user named explicitly (``--plugin``, a study's ``plugins``) raises
    :class:`PluginError`: that is the user's own file, and a study needs it.
    """
    pm = pluggy.PluginManager("swebench")
    pm.add_hookspecs(hookspecs)
    registry = Registry()
    sources: list[tuple[str, object, str, bool]] = []  # (name, module, origin, explicit)
    if entry_points:
        for name, origin, module, error in _entry_point_modules():
            if error is not None:
                registry.mark_broken(name, origin, error)
            else:
                sources.append((name, module, origin, False))
    for spec in plugins:
        module = import_plugin(spec)
        origin = f"file {module.__file__}" if spec.endswith(".py") else f"module {spec}"
        sources.append((spec, module, origin, True))

    for name, module, origin, explicit in sources:
        if pm.is_registered(module):
            continue
        try:
            pm.register(module, name=origin)
        except Exception as exc:
            if explicit:
                raise PluginError(f"plugin {origin} has an invalid hook: {exc}") from exc
            registry.mark_broken(name, origin, str(exc))
            continue
        hook = getattr(module, "swebench_register", None)
        if hook is None:
            if explicit:
                raise PluginError(f"plugin {origin} defines no swebench_register(registry) hook")
            continue
        try:
            registry.register_isolated(hook, origin)
        except Exception as exc:
            if explicit and isinstance(exc, PluginError):
                raise
            if explicit:
                raise PluginError(f"plugin {origin} failed to register: {type(exc).__name__}: {exc}") from exc
            registry.mark_broken(name, origin, f"{type(exc).__name__}: {exc}")
    return registry
