"""Atomic writes: the usual permissions, the format by suffix, nothing torn or left behind."""

import os
import stat

import numpy as np
import pytest
from matplotlib.figure import Figure

from gridfold.io.atomic import (
    atomic_path,
    remove_temporaries,
    write_figure_atomic,
    write_json_atomic,
    write_npz_atomic,
    write_text_atomic,
)


def _figure():
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1], [0, 1])
    return fig


def _write_through_path(path):
    with atomic_path(path) as tmp:
        tmp.write_text("written by name")


WRITERS = {
    "json": (lambda p: write_json_atomic(p, {"a": 1}), "x.json"),
    "npz": (lambda p: write_npz_atomic(p, a=np.arange(3)), "x.npz"),
    "text": (lambda p: write_text_atomic(p, "text"), "x.txt"),
    "png": (lambda p: write_figure_atomic(p, _figure()), "x.png"),
    "by name": (_write_through_path, "x.gif"),
}


@pytest.fixture
def umask():
    """Set the process umask for a test (put back afterwards)."""
    previous = os.umask(0o022)
    yield lambda mask: os.umask(mask)
    os.umask(previous)


@pytest.mark.parametrize("kind", WRITERS)
@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_get_the_mode_of_the_umask(tmp_path, umask, kind, mask, mode):
    write, name = WRITERS[kind]
    umask(mask)
    write(tmp_path / name)
    assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporary left


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_a_figure_is_written_in_the_format_its_suffix_names(tmp_path, suffix, magic):
    path = write_figure_atomic(tmp_path / f"figure{suffix}", _figure())
    assert path.read_bytes().startswith(magic)


@pytest.mark.parametrize("error", [KeyboardInterrupt, RuntimeError])
def test_a_write_stopped_midway_leaves_the_old_file_and_no_temporary(tmp_path, error):
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")

    def stopped(handle):
        handle.write(b"half")
        raise error

    from gridfold.io.atomic import _atomic

    with pytest.raises(error):
        _atomic(target, stopped)
    with pytest.raises(error), atomic_path(tmp_path / "anim.gif") as tmp:
        tmp.write_bytes(b"half")
        raise error
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


def test_leftover_temporaries_are_removed_and_nothing_else(tmp_path):
    keep = ["fields.h5", "notes.tmp.txt", ".hidden", "panels.png"]
    leftovers = [".fields.h5.a1b2c3.tmp", ".folding.gif.x9y8.tmp.gif", "paraview/.step.vtu.q.tmp"]
    for name in keep + leftovers:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("x")
    removed = remove_temporaries(tmp_path)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in removed) == sorted(leftovers)
    assert all((tmp_path / name).exists() for name in keep)
    assert remove_temporaries(tmp_path / "missing") == []
