"""Sparse direct solvers behind one small interface, looked up by name.

``superlu`` (SciPy, always available) and ``pardiso`` (pypardiso, optional extra
``gridfold[pardiso]``). The tangent is symmetric, so its CSR arrays are handed to SuperLU as
CSC without a transpose or copy, and SuperLU is run in symmetric mode with a minimum-degree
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

    def factorize(self, matrix: sp.csr_matrix) -> None:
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

    def factorize(self, matrix):
        # a symmetric CSR matrix is its own CSC transpose: reuse the arrays as they are
        csc = sp.csc_matrix((matrix.data, matrix.indices, matrix.indptr), shape=matrix.shape)
        self._lu = spla.splu(
            csc,
            permc_spec=self.ordering,
            diag_pivot_thresh=self.pivot_threshold,
            options={"SymmetricMode": True},
        )

    def solve(self, rhs):
        return self._lu.solve(rhs)


class PardisoSolver(LinearSolver):
    """Intel MKL PARDISO through pypardiso (real symmetric indefinite, upper triangle in CSR).

    The symbolic analysis (fill-reducing reordering) is done once per sparsity pattern: a
    matrix with the pattern of the last one analysed (every Newton iteration on a fixed grid)
    gets the numerical factorisation only. PARDISO is driven phase by phase through
    pypardiso's ``_call_pardiso``, as its public ``factorize`` always redoes the analysis and
    its ``solve`` compares (or hashes) the whole matrix with the factorised one on every call.
    PARDISO errors are raised as :class:`RuntimeError`, like SuperLU's.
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

        self._solver = PyPardisoSolver(mtype=-2)
        self._error = PyPardisoError
        self._matrix = None

    def _call(self, phase: int, rhs: np.ndarray) -> np.ndarray:
        self._solver.set_phase(phase)
        try:
            return self._solver._call_pardiso(self._matrix, rhs)
        except self._error as err:
            raise RuntimeError(str(err)) from err

    def factorize(self, matrix):
        upper = sp.triu(matrix, format="csr").astype(np.float64, copy=False)
        upper.sort_indices()
        if not np.all(np.diff(upper.indptr)):  # PARDISO segfaults on an empty row
            raise RuntimeError("matrix is singular: it has an empty row")
        last = self._matrix
        analysed = (
            last is not None
            and last.shape == upper.shape
            and np.array_equal(last.indptr, upper.indptr)
            and np.array_equal(last.indices, upper.indices)
        )
        self._matrix = upper
        try:
            self._call(22 if analysed else 12, np.zeros((upper.shape[0], 1)))
        except RuntimeError:
            self._matrix = None  # analyse afresh next time
            raise

    def solve(self, rhs):
        return self._call(33, np.asfortranarray(rhs, dtype=np.float64))
