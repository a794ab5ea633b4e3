"""The Python API: ``gridfold.load_scene``, ``gridfold.run``, ``gridfold.open_run``."""

import json
import subprocess
import sys

import numpy as np
import pde
import pytest

import gridfold
import gridfold.plots
from gridfold.analysis import fold_amplitude
from gridfold.grids import CORTEX
from gridfold.io.fields import FIELD_LABELS, RunFields
from gridfold.scene import SceneError

TINY = {
    "geometry.length": 0.8,
    "geometry.core_depth": 0.5,
    "grid.cells_per_thickness": 2,
    "growth.gamma_g": 2.5e-5,
    "output.paraview": False,
    "output.figures": False,
    "run.stop_fold_amplitude": 0.3,
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    scene = gridfold.load_scene("default", overrides=TINY)
    return gridfold.run(scene, out=tmp_path_factory.mktemp("api") / "run")


def test_import_is_light_and_exports_the_api():
    """``import gridfold`` loads neither numba, py-pde nor matplotlib; the API is there."""
    code = (
        "import sys, gridfold; "
        "heavy = [m for m in ('numba', 'pde', 'matplotlib') if m in sys.modules]; "
        "print(heavy, callable(gridfold.run), callable(gridfold.open_run))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[] True True"
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        _ = gridfold.nonsense


def test_matplotlib_is_imported_when_a_figure_is_drawn():
    """The command line and the run API import matplotlib only when a figure is drawn
    (``gridfold.plots`` loads its modules on first use); an unknown name is an error."""
    code = (
        "import sys, gridfold.cli, gridfold.runs.api, gridfold.plots as plots; "
        "before = 'matplotlib' in sys.modules; "
        "plots.plot_panels; "
        "print(before, 'matplotlib' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False True"
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        _ = gridfold.plots.nonsense


def test_overrides_as_a_mapping_or_as_set_strings_agree():
    as_mapping = gridfold.load_scene("default", overrides={"growth.gamma_g": 2.5e-4})
    as_strings = gridfold.load_scene("default", overrides=["growth.gamma_g=2.5e-4"])
    assert as_mapping.to_dict() == as_strings.to_dict()
    assert as_mapping.growth.gamma_g == 2.5e-4
    assert gridfold.load_scene("default").growth.gamma_g != 2.5e-4
    with pytest.raises(SceneError, match=r"growth\.gamma_g.*out of range"):
        gridfold.load_scene("default", overrides={"growth.gamma_g": -1.0})
    with pytest.raises(SceneError, match="bad override"):
        gridfold.load_scene("default", overrides={"gamma_g": 1.0})


def test_run_returns_summary_fields_profile_and_history(tiny_run):
    run = tiny_run
    assert run.converged and not run.interrupted
    assert run.summary == json.loads((run.path / "summary.json").read_text())
    assert run.summary["stop_reason"].startswith("fold amplitude")
    # the history: accepted steps in increasing tau, ending where the run stopped
    tau = np.array(run.history["tau"])
    assert tau.size == run.summary["n_steps"] and np.all(np.diff(tau) > 0)
    assert tau[-1] == pytest.approx(run.summary["tau_final"])
    assert run.history["fold_amplitude"][-1] >= 0.3  # the stop condition
    # the fields: one py-pde FieldCollection per stored tau, the last one at tau_final
    assert len(run.fields) == len(run.times) >= 1
    last = run.fields[-1]
    assert isinstance(last, pde.FieldCollection)
    assert [f.label for f in last] == list(FIELD_LABELS)
    assert run.times[-1] == pytest.approx(run.summary["tau_final"])
    cortex = run.grid.cell_material == CORTEX
    growth_t = last[1].data.ravel()
    # the cortex grows as G_t = 1 + tau (eq 9); the core's growth is stress-driven
    assert np.allclose(growth_t[cortex], 1.0 + run.times[-1], rtol=1e-12)
    # the surface profile: the deformed surface nodes of the state the history measured last
    profile = run.surface_profile()
    positions = run.snapshots.positions(len(run.times) - 1)
    assert profile.shape == (run.grid.surface_nodes.size, 2)
    assert np.array_equal(profile, positions[run.grid.surface_nodes])
    amplitude = fold_amplitude(run.grid, positions) / run.setup.cortex_thickness
    assert amplitude == pytest.approx(run.history["fold_amplitude"][-1], rel=1e-9)


def test_open_run_reads_back_the_same_run(tiny_run, tmp_path):
    again = gridfold.open_run(tiny_run.path)
    assert again.result is None
    assert again.scene.to_dict() == tiny_run.scene.to_dict()
    assert again.summary == tiny_run.summary
    assert again.history == tiny_run.history
    assert np.array_equal(again.times, tiny_run.times)
    assert np.array_equal(again.fields[-1].data, tiny_run.fields[-1].data)
    assert np.array_equal(again.surface_profile(0.0), tiny_run.surface_profile(0.0))
    with pytest.raises(FileNotFoundError, match="not a finished gridfold run"):
        gridfold.open_run(tmp_path)


def test_self_crossing_times_finds_a_surface_that_crosses_itself(tiny_run, monkeypatch):
    run = gridfold.open_run(tiny_run.path)
    assert run.self_crossing_times() == []
    stored, nodes = RunFields.positions, run.grid.surface_nodes

    def folded_through(fields, k):  # surface nodes 10 and 11 pushed past their neighbours
        x = stored(fields, k).copy()
        x[nodes[10]] = 0.5 * (x[nodes[8]] + x[nodes[12]]) - [0.0, 0.1]
        x[nodes[11]] = x[nodes[8]] + [0.0, 0.05]
        return x

    monkeypatch.setattr(RunFields, "positions", folded_through)
    assert run.self_crossing_times() == [float(t) for t in run.times]


def test_plots_are_callable_on_a_result(tiny_run, tmp_path):
    figure = tiny_run.plot_panels(tmp_path / "panels.png")
    assert (tmp_path / "panels.png").stat().st_size > 0
    assert len(figure.axes) >= 2
    tiny_run.plot_surface_profiles(tmp_path / "profiles.png")
    assert (tmp_path / "profiles.png").stat().st_size > 0


def test_a_run_into_a_run_folder_is_refused_and_a_resume_of_a_finished_one_returns_it(tiny_run):
    from gridfold.runs.folder import RunFolderError

    summary = (tiny_run.path / "summary.json").read_bytes()
    with pytest.raises(RunFolderError, match="already holds a run"):
        gridfold.run(tiny_run.scene, out=tiny_run.path)
    again = gridfold.run(tiny_run.scene, out=tiny_run.path, resume=True)
    assert again.already_finished and again.result is None and again.written == []
    assert again.summary == tiny_run.summary and again.history == tiny_run.history
    assert (tiny_run.path / "summary.json").read_bytes() == summary
