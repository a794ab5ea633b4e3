"""Atomic file writes: a temporary file in the target folder, then ``os.replace``.

A run killed at any moment leaves either the previous or the new file, never a torn one.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json_atomic(path, data, **kwargs) -> Path:
    """Write ``data`` as JSON to ``path`` atomically."""
    text = json.dumps(data, indent=2, **kwargs).encode()
    return _atomic(path, lambda handle: handle.write(text))


def write_npz_atomic(path, **arrays) -> Path:
    """Write arrays to a compressed ``.npz`` file atomically."""
    return _atomic(path, lambda handle: np.savez_compressed(handle, **arrays))


def write_figure_atomic(path, figure, **savefig_kwargs) -> Path:
    """Save a matplotlib ``figure`` as PNG to ``path`` atomically."""
    return _atomic(path, lambda handle: figure.savefig(handle, format="png", **savefig_kwargs))


def write_text_atomic(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    data = text.encode()
    return _atomic(path, lambda handle: handle.write(data))
