"""Plugins that misbehave on purpose, for the fault tests (tests/test_faults.py): a scheme
that sleeps, one that kills its own process on one configuration, one that raises or fails
numerically depending on n, and a scene whose initial state raises. Kept out of tests/plugins, which every other test loads."""

import os
import signal
import time

import numpy as np

import swebench
from swebench.core.result import RunResult
from swebench.core.scene import Boundary, Scene
from swebench.core.scheme import Scheme


def sleep_then_succeed(config, scene, registry):
    """Sleep ``n`` / 10 seconds, then return an ok result (a slow run without the engine)."""
    time.sleep(config.n / 10)
    return RunResult(config=config.as_dict(), status="ok", cost={"steps": 1})


def kill_own_process_on_13(config, scene, registry):
    """SIGKILL the process running it when n == 13 (a lost worker); succeed at once otherwise."""
    if config.n == 13:
        os.kill(os.getpid(), signal.SIGKILL)
    return RunResult(config=config.as_dict(), status="ok", cost={"steps": 1})


def raise_on_14_fail_on_15(config, scene, registry):
    """n = 14: raise (a bug, no result); n = 15: a numerical failure (a result); else ok."""
    if config.n == 14:
        raise RuntimeError("a bug in the scheme")
    if config.n == 15:
        return RunResult(config=config.as_dict(), status="failed", reason="non-finite value (NaN or inf)",
                         cost={"steps": 1})
    return RunResult(config=config.as_dict(), status="ok", cost={"steps": 1})


def flat(x):
    """Z = 0."""
    return np.zeros_like(x)


def broken_initial(x):
    """Raises, as a scene with a bug would."""
    raise ZeroDivisionError("initial depth divided by zero")


@swebench.hookimpl
def swebench_register(registry):
    registry.add_scheme(Scheme(name="test-sleepy", summary="sleeps n/10 s, no engine", discretisation="cells",
                               simulate=sleep_then_succeed), reference="test fixture")
    registry.add_scheme(Scheme(name="test-killer", summary="kills its own process when n = 13",
                               discretisation="cells", simulate=kill_own_process_on_13), reference="test fixture")
    registry.add_scheme(Scheme(name="test-flaky", summary="raises when n = 14, fails numerically when n = 15",
                               discretisation="cells", simulate=raise_on_14_fail_on_15), reference="test fixture")
    registry.add_scene(Scene(name="test-broken-initial", description="initial() raises", domain=(0.0, 1.0),
                             topography=flat, initial=broken_initial, left=Boundary("wall"), right=Boundary("wall"),
                             t_end=0.1), reference="test fixture")
