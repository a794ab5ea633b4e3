"""The one place where Numba compilation settings are read.

Every compiled kernel in gridfold goes through :func:`jit`, so caching, fastmath and
parallelism are switched here (or by the environment variables below), never per kernel.

``GRIDFOLD_NUMBA_CACHE`` (default ``1``) caches compiled kernels on disk;
``GRIDFOLD_NUMBA_FASTMATH`` (default ``0``) allows reassociation. Fastmath is off by default
because the finite-difference tests of the tangent compare to 1e-6 and must not depend on it.
"""

import os
import types

import numba


def _flag(name: str, default: str) -> bool:
    return os.environ.get(name, default).strip().lower() not in {"0", "false", "no", ""}


JIT_SETTINGS = {
    "cache": _flag("GRIDFOLD_NUMBA_CACHE", "1"),
    "fastmath": _flag("GRIDFOLD_NUMBA_FASTMATH", "0"),
    "nogil": True,
}


def jit(func=None, *, parallel: bool = False, **kwargs):
    """Compile ``func`` in nopython mode with gridfold's settings.

    Parameters
    ----------
    func : callable, optional
        The function to compile; if omitted a decorator is returned.
    parallel : bool
        Allow ``numba.prange`` loops.
    **kwargs
        Overrides of :data:`JIT_SETTINGS` for this kernel.
    """
    options = {**JIT_SETTINGS, **kwargs, "parallel": parallel}
    decorator = numba.njit(**options)
    return decorator if func is None else decorator(func)


def renamed(func, name: str):
    """A copy of ``func`` under another name.

    Numba's disk cache is keyed by the qualified name, so the serial and the parallel
    compilation of one Python function must be made from differently named copies, or one
    would load the other's cached machine code.
    """
    copy = types.FunctionType(
        func.__code__, func.__globals__, name, func.__defaults__, func.__closure__
    )
    copy.__qualname__ = name
    return copy
