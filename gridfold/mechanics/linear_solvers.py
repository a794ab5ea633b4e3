"""Sparse linear solvers behind one small interface, looked up by name.

``auto`` (the default: ``banded`` or ``superlu`` by the matrix's bandwidth), ``banded``
(LAPACK's banded LU), ``superlu`` (SciPy) and ``pardiso`` (pypardiso, optional extra
``gridfold[pardiso]``) factorise; ``amg-krylov`` (:mod:`gridfold.mechanics.krylov`, registered
when :mod:`gridfold.mechanics` is imported) sets up an algebraic-multigrid preconditioner in
``factorize`` and iterates in ``solve``; it needs the problem's node positions first
(``set_geometry``). CSR arrays are handed to SuperLU as CSC without a copy: that is the
transpose, which for the symmetric tangent of an energy is the matrix itself, and for the
unsymmetric condensed tangent of implicit growth is solved with ``trans="T"``. The pattern
is structurally symmetric either way, so SuperLU runs in symmetric mode, with a given
fill-reducing ordering (the grid's nested dissection, :mod:`gridfold.mechanics.ordering`) or
else its minimum-degree ordering of A^T + A.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack
from scipy.sparse.csgraph import reverse_cuthill_mckee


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

    @classmethod
    def installed(cls, name: str) -> bool:
        """Whether the solver registered as ``name`` can be used here (its package is
        installed); False for an unknown name."""
        return name in cls._registry and cls._registry[name].available()

    def ordering_for(self, problem) -> np.ndarray | None:
        """The permutation of ``problem``'s unknowns to pass to :meth:`factorize` (None: the
        solver orders them itself): the problem's ``fill_reducing_ordering`` if it has one."""
        return getattr(problem, "fill_reducing_ordering", None)

    def set_geometry(self, positions: np.ndarray, free_mask: np.ndarray | None = None) -> None:
        """Node positions (n_nodes, dim) and free-dof mask of the problem, for a solver that
        uses them (``amg-krylov``'s rigid-body modes); the direct solvers ignore them, so a
        caller may call this whatever the solver."""
        del positions, free_mask

    def factorize(
        self, matrix: sp.csr_matrix, symmetric: bool = True, ordering: np.ndarray | None = None
    ) -> None:
        """Factorise ``matrix``; ``symmetric`` says whether it equals its transpose;
        ``ordering`` is a fill-reducing permutation of the unknowns to use (a solver with its
        own ordering may ignore it)."""
        raise NotImplementedError

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class SuperLUSolver(LinearSolver):
    """SciPy's SuperLU in symmetric mode: with the caller's ordering P (the matrix is
    permuted to P A P^T, its pattern once per ordering, then only the values are gathered)
    or, without one, SuperLU's ``ordering`` (minimum degree on A^T + A)."""

    name = "superlu"

    def __init__(self, ordering: str = "MMD_AT_PLUS_A", pivot_threshold: float = 0.01):
        self.ordering = ordering
        self.pivot_threshold = pivot_threshold
        self._lu = None
        self._perm = None
        # (ordering, (indptr, indices) of A, indptr, indices, gather) of P A P^T
        self._pattern = None

    def _permuted_pattern(self, matrix, ordering):
        cached = self._pattern
        if cached is not None and cached[0] is ordering and _same_pattern(cached[1], matrix):
            return cached[2:]
        # number the stored entries 1..nnz, permute, read the numbers back
        numbered = sp.csr_matrix(
            (np.arange(1, matrix.nnz + 1, dtype=float), matrix.indices, matrix.indptr),
            shape=matrix.shape,
        )
        permuted = numbered[ordering][:, ordering].tocsr()
        permuted.sort_indices()
        gather = permuted.data.astype(np.int64) - 1
        source = (matrix.indptr.copy(), matrix.indices.copy())
        self._pattern = (ordering, source, permuted.indptr, permuted.indices, gather)
        return self._pattern[2:]

    def factorize(self, matrix, symmetric=True, ordering=None):
        # the CSR arrays read as CSC are the transpose: no copy, no conversion
        if ordering is None:
            arrays, spec = (matrix.data, matrix.indices, matrix.indptr), self.ordering
        else:
            indptr, indices, gather = self._permuted_pattern(matrix, ordering)
            arrays, spec = (matrix.data[gather], indices, indptr), "NATURAL"
        self._lu = spla.splu(
            sp.csc_matrix(arrays, shape=matrix.shape),
            permc_spec=spec,
            diag_pivot_thresh=self.pivot_threshold,
            options={"SymmetricMode": True},
        )
        self._trans = "N" if symmetric else "T"
        self._perm = ordering

    def solve(self, rhs):
        if self._perm is None:
            return self._lu.solve(rhs, trans=self._trans)
        x = np.empty_like(rhs)
        x[self._perm] = self._lu.solve(rhs[self._perm], trans=self._trans)
        return x


def _same_pattern(source, matrix) -> bool:
    """Whether ``matrix`` has the sparsity pattern ``source = (indptr, indices)`` (the
    grid's fixed pattern shares its arrays, so the common case is an identity check)."""
    indptr, indices = source
    return (
        indptr.shape == matrix.indptr.shape
        and indices.shape == matrix.indices.shape
        and np.array_equal(indptr, matrix.indptr)
        and np.array_equal(indices, matrix.indices)
    )


class BandedSolver(LinearSolver):
    """LAPACK's banded LU with partial pivoting (``gbtrf``/``gbtrs``) in a band ordering of
    the unknowns: the problem's ``band_ordering`` (the structured grid numbered line by line
    across its shorter axis, :func:`~gridfold.mechanics.ordering.band_dof_ordering`), else a
    reverse Cuthill-McKee ordering of the matrix.

    With half bandwidths ``kl``, ``ku`` the factor costs about ``2 n kl (kl + ku)`` flops in
    dense, blocked kernels and stores ``(2 kl + ku + 1) n`` numbers. On the paper's thin,
    long grids (a few dozen nodes through the depth) that is faster than SuperLU in nested
    dissection, whose fill grows more slowly with the width but whose sparse kernels run
    slower per flop (``docs/linear-solvers.md``). The matrix is factorised as it is
    (unsymmetric or not), with row interchanges: no threshold, unlike SuperLU's.
    """

    name = "banded"
    max_band_bytes: ClassVar[int] = 2**31
    """Largest band storage factorised; a wider band raises (choose ``superlu``)."""

    def __init__(self):
        # (source pattern, ordering given, ordering used, kl, ku, flat index of each entry)
        self._pattern = None
        self._factor = None

    def ordering_for(self, problem) -> np.ndarray | None:
        return getattr(problem, "band_ordering", None)

    @classmethod
    def fits(cls, n: int, kl: int, ku: int) -> bool:
        """Whether the band of an ``n`` x ``n`` matrix with half bandwidths ``kl``, ``ku``
        fits in :attr:`max_band_bytes`."""
        return (2 * kl + ku + 1) * n * 8 <= cls.max_band_bytes

    def band_layout(self, matrix, ordering=None):
        """``(ordering, kl, ku, index)``: the band ordering used, the half bandwidths of the
        permuted matrix and where each stored entry of ``matrix`` goes in the flattened
        (column-major) LAPACK band array; computed once per pattern and ordering."""
        cached = self._pattern
        if cached is not None and cached[1] is ordering and _same_pattern(cached[0], matrix):
            return cached[2:]
        given = ordering
        if ordering is None:
            ordering = reverse_cuthill_mckee(sp.csr_matrix(matrix), symmetric_mode=True)
        n = matrix.shape[0]
        rank = np.empty(n, dtype=np.int64)
        rank[ordering] = np.arange(n)
        rows = rank[np.repeat(np.arange(n), np.diff(matrix.indptr))]
        cols = rank[matrix.indices]
        kl = int(np.max(rows - cols, initial=0))
        ku = int(np.max(cols - rows, initial=0))
        ldab = 2 * kl + ku + 1
        index = cols * ldab + (kl + ku + rows - cols)
        self._pattern = (
            (matrix.indptr.copy(), matrix.indices.copy()),
            given,
            np.asarray(ordering),
            kl,
            ku,
            index,
        )
        return self._pattern[2:]

    def factorize(self, matrix, symmetric=True, ordering=None):
        del symmetric  # the matrix is factorised as stored
        perm, kl, ku, index = self.band_layout(matrix, ordering)
        n = matrix.shape[0]
        ldab = 2 * kl + ku + 1
        if not self.fits(n, kl, ku):
            msg = (
                f"the band of this matrix (half bandwidths {kl}, {ku}, n = {n}) needs "
                f"{ldab * n * 8 / 2**30:.1f} GiB; use linear_solver 'superlu' or 'auto'"
            )
            raise RuntimeError(msg)
        self._factor = None
        band = np.zeros(ldab * n)
        band[index] = matrix.data
        lu, pivots, info = lapack.dgbtrf(band.reshape(n, ldab).T, kl, ku, overwrite_ab=True)
        if info > 0:
            raise RuntimeError(f"matrix is singular: zero pivot in column {info - 1} of {n}")
        if info < 0:  # a bug, not a property of the matrix
            raise RuntimeError(f"LAPACK dgbtrf: argument {-info} is invalid")
        self._factor = (lu, pivots, kl, ku, perm)

    def solve(self, rhs):
        lu, pivots, kl, ku, perm = self._factor
        x, info = lapack.dgbtrs(lu, kl, ku, rhs[perm], pivots)
        if info != 0:
            raise RuntimeError(f"LAPACK dgbtrs: argument {-info} is invalid")
        out = np.empty_like(x)
        out[perm] = x
        return out


class AutoSolver(LinearSolver):
    """The default: :class:`BandedSolver` where the matrix's band is narrow, else
    :class:`SuperLUSolver` in nested dissection, decided per sparsity pattern.

    The band is narrow when the half bandwidth in the band ordering is at most
    :attr:`max_half_bandwidth`. Measured on gridfold's tangents (``benchmarks/linear_solvers.py``,
    ``docs/linear-solvers.md``): the banded LU takes 0.36-0.59 of SuperLU's time at half
    bandwidths 55-87 (the rectangle and the meridian section at 4 and 8 cells across the
    cortex), 0.9 at 107 and 1.3 at 155 (the periodic elliptic annulus, numbered
    zigzag). A pattern with distant couplings (self-contact across a fold), a band too
    large to store (:meth:`BandedSolver.fits`) and a problem without a ``band_ordering``
    (the 3D slab) go to SuperLU. The choice depends on the
    pattern only, never on timing, so a run takes the same steps on every machine.
    """

    name = "auto"
    max_half_bandwidth: ClassVar[int] = 96

    def __init__(self):
        self._banded = BandedSolver()
        self._superlu = SuperLUSolver()
        self.chosen: LinearSolver | None = None
        """The solver of the last factorisation."""

    def ordering_for(self, problem):
        return (self._banded.ordering_for(problem), self._superlu.ordering_for(problem))

    def factorize(self, matrix, symmetric=True, ordering=None):
        # (band, fill-reducing) from ordering_for; a single ordering is the fill-reducing one.
        # Without a band ordering (the slab, whose band is wide anyway): SuperLU.
        band, nested = ordering if isinstance(ordering, tuple) else (None, ordering)
        narrow = False
        if band is not None:
            _, kl, ku, _ = self._banded.band_layout(matrix, band)
            narrow = max(kl, ku) <= self.max_half_bandwidth
            narrow = narrow and self._banded.fits(matrix.shape[0], kl, ku)
        self.chosen = self._banded if narrow else self._superlu
        self.chosen.factorize(matrix, symmetric, band if narrow else nested)

    def solve(self, rhs):
        return self.chosen.solve(rhs)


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

    def factorize(self, matrix, symmetric=True, ordering=None):
        del ordering  # PARDISO orders the unknowns itself (METIS nested dissection)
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
