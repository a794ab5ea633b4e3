"""Package attributes imported on first use (PEP 562), for heavy optional dependencies.

The figures need matplotlib, which costs about 0.3 s of CPU time to import; a run without
figures, ``gridfold theory`` or a sweep's workers need none of it. A package lists which of
its names live in which submodule, and :func:`lazy_attributes` gives it the module
``__getattr__`` that imports that submodule when the name is first looked up.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_attributes(package: str, submodules: dict[str, str]) -> Callable[[str], object]:
    """A module ``__getattr__`` for ``package`` that imports ``submodules[name]`` (a module
    path relative to ``package``, e.g. ``".panels"``) on the first lookup of ``name`` and
    returns its attribute ``name``.

    Raises
    ------
    AttributeError
        For a name the package does not list.
    """

    def __getattr__(name: str):
        module = submodules.get(name)
        if module is None:
            msg = f"module {package!r} has no attribute {name!r}"
            raise AttributeError(msg)
        return getattr(importlib.import_module(module, package), name)

    return __getattr__
