"""Whether a run can write its folder, checked before any work is done."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["output_folder_problem"]


def output_folder_problem(folder) -> str | None:
    """Why ``folder`` cannot hold a run's outputs, in one sentence, or None if it can.

    The folder is created (with its parents) if it does not exist, and a probe file is
    written in it and removed, so a folder on a read-only file system or without write
    permission is found too (permission bits alone say nothing for root).
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        return f"{str(path)!r} is a file, not a folder; give a folder for the outputs"
    ancestor = path
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if ancestor.exists() and not ancestor.is_dir():
        return (
            f"{str(path)!r} is under the file {str(ancestor)!r}, not a folder; give a folder "
            "for the outputs"
        )
    try:
        path.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(dir=path, prefix=".gridfold-probe-")
        os.close(handle)
        os.unlink(probe)
    except OSError as err:
        reason = err.strerror or str(err)
        return f"cannot write in {str(path)!r} ({reason}); give a folder you can write to"
    return None
