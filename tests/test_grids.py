import numpy as np
import pde
import pytest

from gridfold.grids import CORE, CORTEX, graded_core_nodes, rectangle_grid


@pytest.mark.parametrize("cells", [1, 2, 4])
@pytest.mark.parametrize("grading", [1.0, 1.1, 1.3])
def test_rectangle_grid_layout(cells, grading):
    h, depth, length = 0.05, 1.0, 2.0
    grid = rectangle_grid(length, depth, h, cells, grading)
    x, y = grid.node_positions.T
    assert x.min() == pytest.approx(-length / 2) and x.max() == pytest.approx(length / 2)
    assert y.min() == 0.0 and y.max() == pytest.approx(depth + h)
    # the cortex is the top `cells` rows, uniform, and the interface is a grid line
    radial = grid.mapping.radial_nodes
    assert radial[grid.interface_row] == pytest.approx(depth)
    np.testing.assert_allclose(np.diff(radial[grid.interface_row :]), h / cells)
    assert np.count_nonzero(grid.cell_material == CORTEX) == cells * grid.shape[0]
    centres_y = grid.node_positions[grid.connectivity].mean(axis=1)[:, 1]
    assert np.all((centres_y > depth) == (grid.cell_material == CORTEX))
    # grading refines toward the top: core cell heights never grow upward
    core_heights = np.diff(radial[: grid.interface_row + 1])
    assert np.all(np.diff(core_heights) <= 1e-12)
    assert core_heights[-1] <= h / cells * (1 + 1e-12)


def test_grid_fields_and_frames():
    grid = rectangle_grid(cells_per_thickness=2)
    assert isinstance(grid.logical, pde.CartesianGrid)
    assert grid.logical.shape == grid.shape
    field = grid.cell_field(np.arange(grid.n_cells))
    assert field.data[1, 0] == grid.shape[1]  # cell (i, j) has index i * n_r + j
    np.testing.assert_allclose(
        np.einsum("ci,ci->c", grid.radial_direction, grid.tangential_direction), 0
    )
    np.testing.assert_allclose(np.linalg.norm(grid.radial_direction, axis=1), 1)
    # cells are counter-clockwise (positive area) in the rectangle
    xe = grid.node_positions[grid.connectivity]
    area = 0.5 * np.sum(
        xe[:, :, 0] * np.roll(xe[:, :, 1], -1, 1) - np.roll(xe[:, :, 0], -1, 1) * xe[:, :, 1],
        axis=1,
    )
    assert np.all(area > 0)
    assert set(np.unique(grid.cell_material)) == {CORE, CORTEX}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cortex_thickness": -0.05}, "cortex_thickness"),
        ({"length": 0.0}, "length"),
        ({"cells_per_thickness": 0}, "cells_per_thickness"),
        ({"grading": 0.9}, "grading"),
    ],
)
def test_bad_grid_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rectangle_grid(**kwargs)


def test_graded_core_nodes_fit_exactly():
    nodes = graded_core_nodes(1.0, 0.01, 1.2, max_cell=0.1)
    assert nodes[0] == 0 and nodes[-1] == pytest.approx(1.0)
    assert np.diff(nodes).max() <= 0.1 + 1e-12


@pytest.mark.parametrize("grading", [1.0, 1.05, 1.1, 1.3, 2.0])
@pytest.mark.parametrize("first", [0.003, 0.0125, 0.05, 0.3])
@pytest.mark.parametrize("cap_factor", [None, 1.0, 8.0])
def test_graded_core_rows_counts_without_building(grading, first, cap_factor):
    from gridfold.grids.mapping import graded_core_rows

    cap = None if cap_factor is None else cap_factor * first
    exact = len(graded_core_nodes(0.9, first, grading, max_cell=cap)) - 1
    assert exact <= graded_core_rows(0.9, first, grading, cap) <= exact + 1


def test_graded_core_nodes_refuses_an_absurd_core_at_once():
    import time

    start = time.perf_counter()
    with pytest.raises(ValueError, match="rows"):
        graded_core_nodes(1.0, 1e-10, 1.0)
    assert time.perf_counter() - start < 0.1
