import numpy as np
import pytest
import scipy.sparse as sp

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import (
    ConvergenceError,
    HyperelasticOperator,
    LinearSolver,
    Material,
    NewtonSolver,
    rectangle_conditions,
)


def _grown_rectangle(bulk_ratio=100.0, tau=0.2):
    grid = rectangle_grid(length=0.5, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=2)
    op = HyperelasticOperator(
        grid, Material(beta=1.0, bulk_ratio=bulk_ratio), rectangle_conditions()
    )
    # a non-uniform cortex growth makes the equilibrium genuinely two-dimensional
    x = grid.node_positions[grid.connectivity].mean(axis=1)[:, 0]
    cortex = grid.cell_material == CORTEX
    op.set_growth(1.0, np.where(cortex, 1 + tau * (1 + 0.5 * np.cos(4 * np.pi * x)), 1.0))
    return op


@pytest.mark.parametrize("bulk_ratio", [10.0, 1e3])
def test_newton_converges_quadratically(bulk_ratio):
    """Near the solution (from the equilibrium at tau = 0.03, solved for tau = 0.04)."""
    op = _grown_rectangle(bulk_ratio, tau=0.03)
    solver = NewtonSolver(residual_tol=1e-13)
    u, _ = solver.solve(op, op.free_vector(op.grid.node_positions))
    op_next = _grown_rectangle(bulk_ratio, tau=0.04)
    _, report = solver.solve(op_next, u)
    history = np.array(report.residual_norms) / op_next.force_scale
    print("relative residual history:", " ".join(f"{r:.2e}" for r in history))
    assert report.converged
    # orders from consecutive triples of residuals above the round-off floor
    usable = history[history > 1e-15]
    orders = np.log(usable[2:] / usable[1:-1]) / np.log(usable[1:-1] / usable[:-2])
    assert orders.max() > 1.8


def test_failed_solve_reports_how_far_it_got():
    op = _grown_rectangle(1e3, tau=0.4)
    u0 = op.free_vector(op.grid.node_positions)
    with pytest.raises(ConvergenceError, match="no convergence in 1 iterations") as info:
        NewtonSolver(max_iterations=1).solve(op, u0)
    report = info.value.report
    assert not report.converged
    assert report.iterations == 1
    assert len(report.residual_norms) == 2
    assert report.residual_norms[1] > NewtonSolver().residual_tol * op.force_scale
    np.testing.assert_array_equal(u0, op.free_vector(op.grid.node_positions))  # untouched


def test_inverted_start_is_reported():
    op = _grown_rectangle()
    x = op.grid.node_positions.copy()
    x[:, 1] *= -1  # mirror: every cell inverted
    with pytest.raises(ConvergenceError, match="inverted"):
        NewtonSolver().solve(op, op.free_vector(x))


def test_linear_solver_registry():
    assert "superlu" in LinearSolver.registered()
    with pytest.raises(ValueError, match=r"unknown linear solver 'umfpack'.*superlu"):
        LinearSolver.from_name("umfpack")


@pytest.mark.parametrize("name", ["auto", "banded", "superlu", "pardiso"])
@pytest.mark.parametrize("with_ordering", [True, False])
def test_linear_solvers_solve_the_tangent(name, with_ordering, rng):
    """Every direct solver, with the ordering it asks of the problem and with none."""
    if not LinearSolver._registry[name].available():
        pytest.skip(f"{name} not installed")
    op = _grown_rectangle()
    u = op.free_vector(op.grid.node_positions)
    matrix = op.tangent(u)
    solver = LinearSolver.from_name(name)
    solver.factorize(matrix, ordering=solver.ordering_for(op) if with_ordering else None)
    rhs = rng.standard_normal(op.n_free)
    x = solver.solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) <= 1e-8 * np.linalg.norm(rhs)


@pytest.mark.parametrize("bulk_ratio", [10.0, 1e3])
def test_modified_newton_reuses_the_factorisation_and_reaches_the_same_state(bulk_ratio):
    """Continuation tau = 0.03 -> 0.04 -> 0.05 on one operator: with reuse_factorization the
    later solves factorise less often than they iterate, converge to the same states as full
    Newton (to the solve tolerance), and every kept-factorisation step contracted the
    residual at least reuse_contraction-fold."""
    op = _grown_rectangle(bulk_ratio, tau=0.03)
    full, modified = (
        NewtonSolver(residual_tol=1e-11),
        NewtonSolver(residual_tol=1e-11, reuse_factorization=True),
    )
    u_full = u_mod = op.free_vector(op.grid.node_positions)
    reports = []
    for tau in (0.03, 0.04, 0.05):
        op.set_growth(1.0, _grown_rectangle(bulk_ratio, tau).growth_t)
        u_full, _ = full.solve(op, u_full)
        u_mod, report = modified.solve(op, u_mod)
        reports.append(report)
        scale = np.abs(u_full - op.free_vector(op.grid.node_positions)).max()
        np.testing.assert_allclose(u_mod, u_full, atol=1e-7 * scale)
    later = reports[1:]
    assert sum(r.factorizations for r in later) < sum(r.iterations for r in later)
    for report in later:
        norms = np.array(report.residual_norms)
        stale = np.array(report.step_lengths) == 1.0
        assert report.converged and np.all(norms[1:][stale] <= 0.25 * norms[:-1][stale] + 1e-300)


def test_a_kept_factorisation_is_not_used_for_another_problem():
    first, second = _grown_rectangle(tau=0.03), _grown_rectangle(tau=0.04)
    solver = NewtonSolver(reuse_factorization=True)
    solver.solve(first, first.free_vector(first.grid.node_positions))
    _, report = solver.solve(second, second.free_vector(second.grid.node_positions))
    assert report.factorizations >= 1  # it factorised its own tangent before reusing
    hard = _grown_rectangle(1e3, tau=0.4)
    solver.max_iterations = 1
    with pytest.raises(ConvergenceError):
        solver.solve(hard, hard.free_vector(hard.grid.node_positions))
    assert solver._factorized_for is None  # a failed solve keeps no factorisation


class _NoRoot:
    """R(u) = arctan(u) + 2 on one unknown, without an energy: it has no root (R > 2 - pi/2),
    and Newton's full steps keep lowering |R| towards that bound while they grow without
    limit (the Jacobian 1/(1 + u^2) vanishes): a solve that creeps, as past a limit point."""

    symmetric = False
    force_scale = 1.0
    min_cell_size = 1.0

    def energy_residual(self, u):
        return None, np.arctan(u) + 2

    def linearize(self, u):
        matrix = sp.csr_matrix(np.array([[1 / (1 + u[0] ** 2)]]))
        return None, np.arctan(u) + 2, matrix


@pytest.mark.parametrize("stall_iterations", [2, 3, 4])
def test_a_creeping_solve_is_given_up_as_stalled(stall_iterations):
    solver = NewtonSolver(stall_iterations=stall_iterations, max_iterations=50)
    with pytest.raises(ConvergenceError, match="stalled") as info:
        solver.solve(_NoRoot(), np.array([0.0]), give_up_stalled=True)
    norms = info.value.report.residual_norms
    # it stops at the first window without a halving of |R|, not before
    assert norms[-1] > 0.5 * norms[-1 - stall_iterations]
    window = range(stall_iterations, len(norms) - 1)
    assert all(norms[k] <= 0.5 * norms[k - stall_iterations] for k in window)


def test_without_stall_detection_the_creeping_solve_goes_on():
    with pytest.raises(ConvergenceError) as info:
        NewtonSolver(max_iterations=50).solve(_NoRoot(), np.array([0.0]))
    assert "stalled" not in str(info.value)
    assert info.value.report.iterations > 6  # past where the stall test stops it


class _TangentAfterTrialNewton(NewtonSolver):
    """Full Newton the way it was before whole-step trials carried their tangent: a
    residual evaluation at every trial, then a second pass for the tangent."""

    @property
    def _fuse_tangent(self):
        return False

    def _fuse_start(self, op):
        return False


@pytest.mark.parametrize("tau", [0.03, 0.2])  # 0.2: the line search halves some steps
def test_full_newton_takes_the_tangent_with_the_whole_step_trial(tau):
    """Without a kept factorisation, the whole-step trial is evaluated with its tangent,
    which the next iteration uses: one kernel pass per iteration (plus the start) instead of
    two, on the same route to the same state, bit for bit."""
    op = _grown_rectangle(10.0, tau=tau)
    u0 = op.free_vector(op.grid.node_positions)
    u, report = NewtonSolver(residual_tol=1e-11).solve(op, u0)
    counts = dict(op.counters)
    op_old = _grown_rectangle(10.0, tau=tau)
    u_old, report_old = _TangentAfterTrialNewton(residual_tol=1e-11).solve(op_old, u0)
    np.testing.assert_array_equal(u, u_old)
    assert report.residual_norms == report_old.residual_norms
    assert report.step_lengths == report_old.step_lengths
    halved = sum(alpha < 1.0 for alpha in report.step_lengths[:-1])  # a tangent after each
    trials = sum(len(_halvings(alpha)) for alpha in report.step_lengths)
    # the start, every whole-step trial, and the point of a halved step
    assert counts["tangent"] == 1 + report.iterations + halved
    assert counts["residual"] == trials - report.iterations  # the halved trials only
    assert op_old.counters["residual"] == 1 + trials
    assert op_old.counters["tangent"] == report.iterations
    if tau == 0.2:
        assert halved > 0


def test_modified_newton_without_a_kept_factorisation_takes_the_tangent_with_the_start():
    """A modified Newton solve that must factorise at its first iteration (no factorisation
    of this problem kept) evaluates the start with its tangent: one kernel pass fewer than a
    residual followed by a tangent at the same point, on the same route, bit for bit; with a
    kept factorisation the start is a residual again."""
    op = _grown_rectangle(10.0, tau=0.03)
    u0 = op.free_vector(op.grid.node_positions)
    solver = NewtonSolver(residual_tol=1e-11, reuse_factorization=True)
    u, report = solver.solve(op, u0)
    op_old = _grown_rectangle(10.0, tau=0.03)
    old = _TangentAfterTrialNewton(residual_tol=1e-11, reuse_factorization=True)
    u_old, report_old = old.solve(op_old, u0)
    np.testing.assert_array_equal(u, u_old)
    assert report.residual_norms == report_old.residual_norms
    assert report.factorizations == report_old.factorizations >= 1
    assert op.counters["tangent"] == op_old.counters["tangent"] == report.factorizations
    assert op.counters["residual"] == op_old.counters["residual"] - 1
    # the factorisation is kept now: the next solve starts with a residual only
    before = dict(op.counters)
    op.set_growth(1.0, _grown_rectangle(10.0, tau=0.035).growth_t)
    _, again = solver.solve(op, u)
    fresh = again.factorizations
    assert op.counters["tangent"] - before["tangent"] == fresh
    assert op.counters["residual"] - before["residual"] == 1 + again.iterations


def _halvings(alpha):
    """The trial step lengths 1, 1/2, ... down to ``alpha``."""
    lengths = [1.0]
    while lengths[-1] > alpha:
        lengths.append(lengths[-1] / 2)
    return lengths
