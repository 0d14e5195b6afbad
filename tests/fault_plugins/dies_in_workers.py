"""A plugin file that kills any worker process loading it (the parent loads it fine): a pool
whose workers die before any run starts, for tests/test_faults.py."""

import multiprocessing
import os
import signal

import swebench


@swebench.hookimpl
def swebench_register(registry):
    """Registers nothing; kills the process when it is a worker."""
    if multiprocessing.parent_process() is not None:
        os.kill(os.getpid(), signal.SIGKILL)
