"""CPU drivers compiled twice: a parallel loop for several threads and a plain one for a single thread.

numba runs a ``prange`` loop through its threading layer even when it has one thread: with the ``workqueue``
layer (sphfem's default, :mod:`sphfem._threads`) each call then costs about 50 us of launch on this project's host
(a loop of 2 000 additions: 1 us plain, 46-49 us parallel on one thread; ``benchmarks/launch.py``). A step calls
some ten such drivers, and a small case stepped on one thread (the test suite's workers, a parameter sweep's,
``NUMBA_NUM_THREADS=1``) took 5.0-5.8 ms a step with the parallel loops against 4.0-4.7 ms plain (the 2-D tank at
rest, 3 k particles; docs/performance.md). A driver
decorated with :func:`threaded` runs its plain twin when numba has one thread and the parallel loop otherwise;
the twin is the same Python function compiled without ``parallel``, where ``prange`` is ``range``, so both give
the same numbers (each particle's arithmetic is the same). Only the variant that runs is compiled.

The drivers are called from Python only (the physics they loop over are plain ``njit`` functions that the GPU
backend compiles too).
"""

from __future__ import annotations

import functools
import types

import numba as nb


class Threaded:
    """A driver with its ``parallel`` and ``serial`` dispatchers; calling it runs the one for the thread count."""

    def __init__(self, fn, flags: dict):
        self.parallel = nb.njit(parallel=True, **flags)(fn)
        twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__, fn.__defaults__, fn.__closure__)
        # numba names a cache entry after the function's qualified name (and keys it by bytecode and signature,
        # not by its flags): the twin needs a name of its own, or it would load the parallel build
        twin.__qualname__ = fn.__qualname__ + "_serial"
        twin.__doc__ = fn.__doc__
        self.serial = nb.njit(**flags)(twin)
        functools.update_wrapper(self, fn)

    def current(self):
        """The dispatcher a call runs now."""
        return self.serial if nb.get_num_threads() == 1 else self.parallel

    def __call__(self, *args):
        return self.current()(*args)


def threaded(**flags):
    """Decorator: ``nb.njit(parallel=True, **flags)`` for several threads, ``nb.njit(**flags)`` for one."""
    return lambda fn: Threaded(fn, flags)


__all__ = ["Threaded", "threaded"]
