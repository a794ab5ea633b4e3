"""A run folder belongs to one run: its lock, the scene hash, what a new run does with it."""

import json
import os
import re
import socket
import subprocess
import sys

import pytest

from gridfold.runs import folder as folder_module
from gridfold.runs import scene_run
from gridfold.runs.folder import (
    RunFolderError,
    check_new_run,
    clear_run,
    finished_run,
    finished_summary,
    scene_hash,
)
from gridfold.runs.lock import LOCK_FILE, FolderLockedError, _start_time, acquire, folder_lock
from gridfold.scene import load_scene, loads_scene

TINY = [
    "geometry.length=0.8",
    "geometry.core_depth=0.5",
    "grid.cells_per_thickness=2",
    "output.paraview=false",
    "output.figures=false",
]

HOLD = """
import sys, time
from gridfold.runs.lock import folder_lock
with folder_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(60)
"""


@pytest.fixture
def holder(tmp_path):
    """Another process holding the lock of ``tmp_path / "run"``."""
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(tmp_path / "run")], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "locked"
    yield proc
    proc.kill()
    proc.wait()


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_second_process_is_refused_naming_the_owner(tmp_path, holder):
    with pytest.raises(FolderLockedError, match=f"in use by process {holder.pid} on"):
        acquire(tmp_path / "run")
    owner = json.loads((tmp_path / "run" / LOCK_FILE).read_text())
    assert owner["pid"] == holder.pid and owner["host"] == socket.gethostname()


def test_the_cli_refuses_a_folder_in_use(tmp_path, holder, capsys):
    from gridfold.cli import main

    argv = ["run", "--out", str(tmp_path / "run"), "--no-progress"]
    assert main([*argv, *(a for s in TINY for a in ("--set", s))]) == 2
    err = capsys.readouterr().err
    assert f"in use by process {holder.pid}" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run" / "scene.toml").exists()  # nothing written


@pytest.mark.parametrize(
    "owner",
    [
        lambda: {"pid": _dead_pid(), "host": socket.gethostname()},  # its process is gone
        lambda: {"pid": os.getppid(), "host": socket.gethostname(), "started": "0"},  # pid reused
        lambda: {},  # unreadable
    ],
    ids=["dead pid", "reused pid", "empty"],
)
def test_a_stale_lock_is_taken_over(tmp_path, owner):
    (tmp_path / LOCK_FILE).write_text(json.dumps(owner()))
    with folder_lock(tmp_path) as path:
        mine = json.loads(path.read_text())
        assert mine["pid"] == os.getpid() and mine["started"] == _start_time(os.getpid())
    assert not path.exists()  # released


def test_a_lock_of_another_host_is_respected(tmp_path):
    (tmp_path / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "elsewhere.example"}))
    with pytest.raises(FolderLockedError, match=r"elsewhere\.example"):
        acquire(tmp_path)


@pytest.mark.parametrize("error", [RuntimeError("solver exploded"), KeyboardInterrupt()])
def test_the_lock_is_released_when_the_run_raises(tmp_path, monkeypatch, error):
    def failing(*args, **kwargs):
        raise error

    monkeypatch.setattr(scene_run, "run_growth", failing)
    with pytest.raises(type(error)):
        scene_run.run_scene(load_scene("default", TINY), tmp_path / "run", progress=False)
    assert not (tmp_path / "run" / LOCK_FILE).exists()
    if isinstance(error, KeyboardInterrupt):  # the folder says so and can be resumed
        summary = json.loads((tmp_path / "run" / "summary.json").read_text())
        assert summary["interrupted"] and summary["interrupted_by"] == "SIGINT"


def test_temporaries_of_a_killed_run_are_removed_at_the_next_start(tmp_path, monkeypatch):
    out = tmp_path / "run"
    out.mkdir()
    (out / ".fields.h5.k1ll3d.tmp").write_bytes(b"torn")
    monkeypatch.setattr(scene_run, "run_growth", lambda *a, **k: (_ for _ in ()).throw(OSError))
    with pytest.raises(OSError):
        scene_run.run_scene(load_scene("default", TINY), out, progress=False)
    assert not (out / ".fields.h5.k1ll3d.tmp").exists()


def test_the_scene_hash_is_that_of_the_scene_read_back(tmp_path):
    scene = load_scene("default", TINY)
    again = loads_scene(scene.to_toml())
    assert scene_hash(again.to_dict()) == scene_hash(scene.to_dict())
    other = load_scene("default", [*TINY, "growth.gamma_g=2.5e-4"])
    assert scene_hash(other.to_dict()) != scene_hash(scene.to_dict())


@pytest.mark.parametrize("name", ["scene.toml", "checkpoint.npz", "fields.h5", "summary.json"])
def test_a_new_run_is_refused_in_a_folder_holding_a_run(tmp_path, name):
    (tmp_path / name).write_text("x")
    with pytest.raises(RunFolderError, match=re.escape(f"{tmp_path} already holds a run")):
        check_new_run(tmp_path, overwrite=False)
    with pytest.raises(RunFolderError, match="give --overwrite to replace it"):
        check_new_run(tmp_path, overwrite=False)
    check_new_run(tmp_path, overwrite=True)
    assert not (tmp_path / name).exists()


def test_overwrite_clears_the_runs_outputs_and_nothing_else(tmp_path):
    outputs = [
        "scene.toml",
        "fields.h5",
        "panels.png",
        "panels_tau0.035.png",
        "folding.gif",
        "fields.pvd",
        "paraview/step_0003.vtu",
    ]
    for name in [*outputs, "my_notes.txt"]:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("x")
    clear_run(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_notes.txt"]
    check_new_run(tmp_path / "new", overwrite=False)  # an empty or missing folder is fine
    (tmp_path / "file").write_text("x")
    with pytest.raises(RunFolderError, match="is a file"):
        check_new_run(tmp_path / "file", overwrite=True)


@pytest.mark.parametrize(
    ("summary", "run", "complete"),
    [
        ({"interrupted": False, "outputs_complete": True}, True, True),
        ({"interrupted": False, "outputs_complete": False}, True, False),
        ({"interrupted": False}, True, True),  # written before outputs_complete existed
        ({"interrupted": True, "outputs_complete": False}, False, False),
    ],
)
def test_a_finished_run_and_its_outputs(tmp_path, summary, run, complete):
    scene = load_scene("default", TINY).to_dict()
    stored = {"scene": folder_module.stored_form(scene), **summary}
    (tmp_path / "summary.json").write_text(json.dumps(stored))
    assert (finished_run(tmp_path, scene) is not None) == run
    assert (finished_summary(tmp_path, scene) is not None) == complete
    other = load_scene("default", [*TINY, "growth.gamma_g=2.5e-4"]).to_dict()
    assert finished_run(tmp_path, other) is None


@pytest.mark.parametrize("where", ["file", "under a file"])
def test_a_run_folder_that_cannot_be_a_folder_is_a_clear_error(tmp_path, where):
    (tmp_path / "taken").write_text("x")
    out = tmp_path / "taken" if where == "file" else tmp_path / "taken" / "run"
    with pytest.raises(RunFolderError, match=str(out)):
        scene_run.run_scene(load_scene("default", TINY), out, progress=False)
    assert (tmp_path / "taken").read_text() == "x"
