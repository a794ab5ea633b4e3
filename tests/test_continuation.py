import numpy as np
import pytest

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import HyperelasticOperator, Material, NewtonSolver, rectangle_conditions
from gridfold.mechanics.continuation import grow_cortex_elastic_core
from gridfold.verification import confined_layer_stretch, plane_strain_stress


def _operator(bulk_ratio=100.0):
    grid = rectangle_grid(
        length=0.4, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=2, grading=1.3
    )
    return HyperelasticOperator(
        grid, Material(beta=1.0, bulk_ratio=bulk_ratio), rectangle_conditions()
    )


def test_continuation_follows_the_exact_flat_state():
    op = _operator()
    seen = []
    result = grow_cortex_elastic_core(op, 0.3, dtau=0.05, callback=seen.append)
    assert result.reached_end and result.tau == pytest.approx(0.3)
    assert len(seen) == len(result.steps) - 1
    cortex = op.grid.cell_material == CORTEX
    for step in result.steps[1:]:
        op.set_growth(1.0, np.where(cortex, 1 + step.tau, 1.0))
        stretch = confined_layer_stretch(1 + step.tau, 1.0, 1.0, 100.0)
        exact = plane_strain_stress(1.0, stretch, 1 + step.tau, 1.0, 1.0, 100.0)[0]
        np.testing.assert_allclose(op.stress(step.positions)["xx"][cortex], exact, rtol=1e-8)


def test_continuation_halves_failed_steps():
    """A solver allowed only 2 iterations fails on big steps: they are halved and retried,
    and the run still reaches the end."""
    op = _operator(bulk_ratio=1e3)
    result = grow_cortex_elastic_core(op, 0.2, dtau=0.2, solver=NewtonSolver(max_iterations=2))
    assert result.rejected_steps > 0
    assert result.reached_end
    assert min(s.dtau for s in result.steps[1:]) < 0.2


def test_continuation_stops_with_last_good_state():
    op = _operator(bulk_ratio=1e3)
    result = grow_cortex_elastic_core(
        op, 0.2, dtau=0.2, min_dtau=0.1, solver=NewtonSolver(max_iterations=1)
    )
    assert not result.reached_end
    assert "min_dtau" in result.reason
    assert np.all(np.isfinite(result.positions))
