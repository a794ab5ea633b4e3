"""Sparse direct solvers behind one small interface, looked up by name.

``superlu`` (SciPy, always available) and ``pardiso`` (pypardiso, optional extra
``gridfold[pardiso]``). CSR arrays are handed to SuperLU as CSC without a copy: that is the
transpose, which for the symmetric tangent of an energy is the matrix itself, and for the
unsymmetric condensed tangent of implicit growth is solved with ``trans="T"``. The pattern
is structurally symmetric either way, so SuperLU runs in symmetric mode with a minimum-degree
ordering of A^T + A.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class LinearSolver:
    """Factorise a symmetric sparse matrix, then solve with it."""

    name: ClassVar[str] = ""
    _registry: ClassVar[dict[str, type[LinearSolver]]] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.name:
            LinearSolver._registry[cls.name] = cls

    @classmethod
    def available(cls) -> bool:
        return True

    @classmethod
    def from_name(cls, name: str, **options) -> LinearSolver:
        """Create the solver registered as ``name``."""
        try:
            solver_cls = cls._registry[name]
        except KeyError:
            msg = f"unknown linear solver {name!r}; choose one of {sorted(cls._registry)}"
            raise ValueError(msg) from None
        if not solver_cls.available():
            msg = (
                f"linear solver {name!r} is not installed here (pip install "
                f"'gridfold[{name}]'); 'superlu' is always available"
            )
            raise ImportError(msg)
        return solver_cls(**options)

    @classmethod
    def registered(cls) -> list[str]:
        return sorted(cls._registry)

    def factorize(self, matrix: sp.csr_matrix, symmetric: bool = True) -> None:
        """Factorise ``matrix``; ``symmetric`` says whether it equals its transpose."""
        raise NotImplementedError

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class SuperLUSolver(LinearSolver):
    """SciPy's SuperLU with a symmetric-structure ordering (MMD on A^T + A)."""

    name = "superlu"

    def __init__(self, ordering: str = "MMD_AT_PLUS_A", pivot_threshold: float = 0.01):
        self.ordering = ordering
        self.pivot_threshold = pivot_threshold
        self._lu = None

    def factorize(self, matrix, symmetric=True):
        # the CSR arrays read as CSC are the transpose: no copy, no conversion
        transpose = sp.csc_matrix((matrix.data, matrix.indices, matrix.indptr), shape=matrix.shape)
        self._lu = spla.splu(
            transpose,
            permc_spec=self.ordering,
            diag_pivot_thresh=self.pivot_threshold,
            options={"SymmetricMode": True},
        )
        self._trans = "N" if symmetric else "T"

    def solve(self, rhs):
        return self._lu.solve(rhs, trans=self._trans)


class PardisoSolver(LinearSolver):
    """Intel MKL PARDISO through pypardiso: real symmetric indefinite (upper triangle in CSR)
    or, for ``symmetric=False``, real unsymmetric (the whole matrix).

    The symbolic analysis (fill-reducing reordering) is done once per sparsity pattern: a
    matrix with the pattern of the last one analysed (every Newton iteration on a fixed grid)
    gets the numerical factorisation only. PARDISO is driven phase by phase through
    pypardiso's ``_call_pardiso``, as its public ``factorize`` always redoes the analysis and
    its ``solve`` compares (or hashes) the whole matrix with the factorised one on every call.
    PARDISO errors are raised as :class:`RuntimeError`, like SuperLU's; PARDISO's memory is
    released when the solver is deleted.
    """

    name = "pardiso"

    @classmethod
    def available(cls) -> bool:
        try:
            import pypardiso  # noqa: F401
        except ImportError:
            return False
        return True

    def __init__(self):
        from pypardiso.pardiso_wrapper import PyPardisoError, PyPardisoSolver

        self._new_solver = PyPardisoSolver
        self._error = PyPardisoError
        self._solver = PyPardisoSolver(mtype=-2)
        self._matrix = None  # the factorised matrix as PARDISO sees it (phase 33 reads it)

    def __del__(self):
        # pypardiso never releases PARDISO's memory (the factor) by itself
        try:
            self._solver.free_memory(everything=True)
        except Exception:  # interpreter shutting down, library already gone
            pass

    def _call(self, phase: int, rhs: np.ndarray) -> np.ndarray:
        self._solver.set_phase(phase)
        try:
            return self._solver._call_pardiso(self._matrix, rhs)
        except self._error as err:
            raise RuntimeError(str(err)) from err

    def factorize(self, matrix, symmetric=True):
        mtype = -2 if symmetric else 11
        if mtype != self._solver.mtype:  # a PARDISO handle keeps its matrix type
            self._solver.free_memory(everything=True)
            self._solver = self._new_solver(mtype=mtype)
            self._matrix = None
        # a copy either way: the caller may reuse its arrays, and PARDISO reads them again
        a = sp.triu(matrix, format="csr") if symmetric else sp.csr_matrix(matrix, copy=True)
        a = a.astype(np.float64, copy=False)
        a.sort_indices()
        if not np.all(np.diff(a.indptr)):  # PARDISO segfaults on an empty row
            raise RuntimeError("matrix is singular: it has an empty row")
        last = self._matrix
        analysed = (
            last is not None
            and last.shape == a.shape
            and np.array_equal(last.indptr, a.indptr)
            and np.array_equal(last.indices, a.indices)
        )
        self._matrix = a
        try:
            self._call(22 if analysed else 12, np.zeros((a.shape[0], 1)))
        except RuntimeError:
            self._matrix = None  # analyse afresh next time
            raise

    def solve(self, rhs):
        return self._call(33, np.asfortranarray(rhs, dtype=np.float64))
