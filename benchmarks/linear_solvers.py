"""Sparse direct solvers on gridfold's tangents: time and accuracy of factorise + solve.

Matrices, on the grids of scenes (default: ``default``, the rectangle of 8 960 unknowns;
``fig8_row1``, the meridian section; ``fig6a``, the elliptic annulus):

- ``definite``: the tangent of the energy of a slightly grown body (cortex G_t = 1.02) at its
  reference positions, before any instability (positive definite);
- ``indefinite``: that tangent shifted by ``-1.05 lambda_1`` (``lambda_1`` its eigenvalue
  nearest zero, by ARPACK in shift-invert mode, i.e. its smallest): one negative eigenvalue,
  as a tangent has just past an instability (the snap step minimises through such states);
- ``disturbed``: the tangent with the cortex grown to G_t = 1.1 and a seeded random
  displacement of 2 % of the smallest cell: symmetric and indefinite (the compressed cortex
  has negative modes);
- ``growth step``: the condensed tangent of an implicit growth step
  (:class:`~gridfold.growth.implicit.ImplicitGrowthStep`, dtau = 0.01) at the disturbed
  state: unsymmetric, as every Newton iteration of a growth run has it.

Solvers, each where it applies and is installed:

- ``superlu``: gridfold's default (SciPy SuperLU in symmetric mode with the grid's
  nested-dissection ordering; ``trans="T"`` for the unsymmetric tangent);
- ``superlu-mmd``: the same without the given ordering (SuperLU's minimum degree on A^T + A);
- ``pardiso``: gridfold's PARDISO wrapper (pypardiso; mtype -2 symmetric indefinite with
  Bunch-Kaufman pivoting, 11 unsymmetric), the symbolic analysis reused as in Newton;
- ``cholmod``: CHOLMOD through kvxopt (``pip install ".[bench]"``; supernodal Cholesky LL^T,
  symmetric matrices only;
  a matrix that is not positive definite is refused);
- ``cholmod-ldl``: CHOLMOD's simplicial LDL^T (no pivoting);
- ``qdldl``: QDLDL's LDL^T (no pivoting, AMD ordering; quasi-definite matrices), symmetric only.

Per matrix and solver: the median time of ``--repeats`` factorise + solve after a first
(which includes the symbolic analysis where a solver keeps it), and the relative residual
``|A x - b| / |b|`` of the solve, or why it failed. Times are process CPU seconds
(``process_time``), OPENBLAS and MKL limited to one thread unless set.

    python benchmarks/linear_solvers.py                          # default, fig8_row1, fig6a
    python benchmarks/linear_solvers.py --scenes default --json solvers.json
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse
import json
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridfold.grids import CORTEX
from gridfold.growth import GrowthModel
from gridfold.growth.implicit import ImplicitGrowthStep
from gridfold.mechanics import HyperelasticOperator, LinearSolver
from gridfold.scene import load_scene
from gridfold.scene.build import build_setup


def matrices(scene_name: str, seed: int = 0, overrides=()) -> tuple[dict, object, int]:
    """The tangents of ``scene_name`` with ``overrides`` (``key=value``; module docstring),
    the operator (whose orderings the solvers take) and the number of unknowns."""
    setup, _ = build_setup(load_scene(scene_name, overrides))
    grid = setup.grid
    op = HyperelasticOperator(grid, setup.material, setup.conditions)
    cortex = grid.cell_material == CORTEX
    op.set_growth(1.0, np.where(cortex, 1.02, 1.0))
    u0 = op.free_vector(op.reference_positions())
    definite = op.linearize(u0)[2].copy()
    growth_t = np.where(cortex, 1.1, 1.0)
    op.set_growth(1.0, growth_t)
    rng = np.random.default_rng(seed)
    u = u0 + 0.02 * op.min_cell_size * rng.standard_normal(u0.shape)
    disturbed = op.linearize(u)[2].copy()
    model = GrowthModel(grid, setup.material, setup.law, setup.effects)
    step = ImplicitGrowthStep(op, model)
    step.prepare(np.column_stack([np.zeros(grid.n_cells), np.log(growth_t)]), 0.01, 0.01)
    unsymmetric = step.linearize(u)[2].copy()
    lam_1 = spla.eigsh(definite, k=1, sigma=0, which="LM", return_eigenvectors=False)[0]
    shifted = (definite - 1.05 * lam_1 * sp.identity(op.n_free, format="csr")).tocsr()
    shifted.sort_indices()
    found = {
        "definite": (definite, True),
        "indefinite": (shifted, True),
        "disturbed": (disturbed, True),
        "growth step": (unsymmetric, False),
    }
    return found, op, op.n_free


def near_zero_eigenvalues(a) -> list[float]:
    """The 3 eigenvalues of the symmetric ``a`` nearest zero (its definiteness, as reported)."""
    values = spla.eigsh(a, k=3, sigma=0, which="LM", return_eigenvectors=False)
    return sorted(float(v) for v in values)


class Cholmod:
    """CHOLMOD through kvxopt: supernodal LL^T, or simplicial LDL^T (``ldl``)."""

    def __init__(self, ldl: bool):
        from kvxopt import cholmod, matrix, spmatrix

        self._cholmod, self._matrix, self._spmatrix = cholmod, matrix, spmatrix
        self._ldl = ldl
        self._symbolic = None

    def factorize(self, a, symmetric=True, ordering=None):
        if not symmetric:
            raise ValueError("CHOLMOD factorises symmetric matrices only")
        lower = sp.tril(a, format="coo")
        spa = self._spmatrix(lower.data, lower.row.astype(int), lower.col.astype(int), a.shape)
        self._cholmod.options["supernodal"] = 0 if self._ldl else 2
        if self._symbolic is None:
            self._symbolic = self._cholmod.symbolic(spa, uplo="L")
        self._factor = self._symbolic
        self._cholmod.numeric(spa, self._factor)

    def solve(self, rhs):
        b = self._matrix(rhs.astype(float))
        self._cholmod.solve(self._factor, b)
        return np.array(b).ravel()


class Qdldl:
    """QDLDL's LDL^T (no pivoting); the factorisation is updated in place for a new matrix of
    the same pattern."""

    def __init__(self):
        import qdldl

        self._module = qdldl
        self._solver = None

    def factorize(self, a, symmetric=True, ordering=None):
        if not symmetric:
            raise ValueError("QDLDL factorises symmetric matrices only")
        upper = sp.triu(a, format="csc")
        if self._solver is None:
            self._solver = self._module.Solver(upper, upper=True)
        else:
            self._solver.update(upper, upper=True)

    def solve(self, rhs):
        return self._solver.solve(rhs)


def solvers() -> dict:
    """The solver factories that can be made here, by name; ``uses_ordering``: whether the
    solver's ordering of the problem (``LinearSolver.ordering_for``) is handed to it."""
    made = {"superlu": (lambda: LinearSolver.from_name("superlu"), True)}
    made["superlu-mmd"] = (lambda: LinearSolver.from_name("superlu"), False)
    made["banded"] = (lambda: LinearSolver.from_name("banded"), True)
    if LinearSolver.installed("pardiso"):
        made["pardiso"] = (lambda: LinearSolver.from_name("pardiso"), False)
    try:
        import kvxopt.cholmod  # noqa: F401

        made["cholmod"] = (lambda: Cholmod(ldl=False), False)
        made["cholmod-ldl"] = (lambda: Cholmod(ldl=True), False)
    except ImportError:
        pass
    try:
        import qdldl  # noqa: F401

        made["qdldl"] = (Qdldl, False)
    except ImportError:
        pass
    return made


def time_solver(factory, uses_ordering, a, symmetric, problem, repeats) -> dict:
    solver = factory()
    rng = np.random.default_rng(1)
    b = rng.standard_normal(a.shape[0])
    ordering = solver.ordering_for(problem) if uses_ordering else None
    kwargs = {"symmetric": symmetric, "ordering": ordering}
    times = []
    try:
        for _ in range(repeats + 1):
            t0 = time.process_time()
            solver.factorize(a, **kwargs)
            x = solver.solve(b)
            times.append(time.process_time() - t0)
    except Exception as err:  # a solver that refuses the matrix: reported, not fatal
        return {"error": f"{type(err).__name__}: {str(err).splitlines()[0][:80]}"}
    residual = float(np.linalg.norm(a @ x - b) / np.linalg.norm(b))
    return {"first": times[0], "median": statistics.median(times[1:]), "residual": residual}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["default", "fig8_row1", "fig6a"])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per median")
    parser.add_argument("--json", metavar="FILE", help="write the results to FILE")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scene override"
    )
    parser.add_argument(
        "--matrices", nargs="+", help="only these matrices (default: all four)", default=None
    )
    args = parser.parse_args()
    made = solvers()
    print(f"solvers: {', '.join(made)}")
    results = {}
    print(
        f"{'scene':<10} {'unknowns':>8} {'matrix':<12} {'solver':<12} {'CPU s':>8} "
        f"{'(first)':>8} {'|Ax-b|/|b|':>11}"
    )
    for scene in args.scenes:
        found, problem, n = matrices(scene, overrides=args.set)
        results[scene] = {"unknowns": n, "overrides": args.set, "matrices": {}}
        for kind, (a, symmetric) in found.items():
            if args.matrices and kind not in args.matrices:
                continue
            rows = {}
            if symmetric:
                near = near_zero_eigenvalues(a)
                rows["eigenvalues_near_zero"] = near
                print(f"{scene:<10} {n:>8} {kind:<12} eigenvalues nearest 0: {near}")
            for name, (factory, uses_ordering) in made.items():
                r = time_solver(factory, uses_ordering, a, symmetric, problem, args.repeats)
                rows[name] = r
                head = f"{scene:<10} {n:>8} {kind:<12} {name:<12}"
                if "error" in r:
                    print(f"{head} {'—':>8} {'':>8} {r['error']}")
                else:
                    print(f"{head} {r['median']:>8.4f} {r['first']:>8.4f} {r['residual']:>11.1e}")
            results[scene]["matrices"][kind] = rows
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"repeats": args.repeats, "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
