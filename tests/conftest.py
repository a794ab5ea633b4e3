import matplotlib
import numpy as np
import pytest

matplotlib.use("agg")


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="run slow tests")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip_slow = pytest.mark.skip(reason="needs --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip_slow)


@pytest.fixture
def rng():
    """A seeded generator, so every random state in a test is reproducible."""
    return np.random.default_rng(20261214)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="session")
def folding_run_source(tmp_path_factory):
    """A small folding run with snapshots at tau = 0.005, 0.01, 0.02 and the end (made once
    per session; use :func:`folding_run` for a private copy)."""
    from gridfold.grids import rectangle_grid
    from gridfold.growth import BandImperfection, GrowthLaw
    from gridfold.mechanics import Material, rectangle_conditions
    from gridfold.simulation import GrowthSetup, RunSettings, run_growth

    grid = rectangle_grid(length=0.8, core_depth=0.5, cortex_thickness=0.05, cells_per_thickness=2)
    setup = GrowthSetup(
        grid,
        Material(1, 100),
        GrowthLaw(2.5e-5),
        [BandImperfection()],
        rectangle_conditions(),
        0.05,
    )
    settings = RunSettings(
        0.2, snapshots=(0.005, 0.01, 0.02), stop_fold_amplitude=1.0, progress=False
    )
    run_dir = tmp_path_factory.mktemp("folding_run")
    run_growth(setup, settings, run_dir)
    return run_dir, grid


@pytest.fixture(scope="module")
def folding_run(folding_run_source, tmp_path_factory):
    """A private copy of the session's small folding run: (run folder, grid)."""
    import shutil

    source, grid = folding_run_source
    target = tmp_path_factory.mktemp("run") / "run"
    shutil.copytree(source, target)
    return target, grid
