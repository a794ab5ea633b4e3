"""What the subcommands share: the default scene and output folder, and error reporting."""

from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_SCENE = "default"
RUNS_FOLDER = "gridfold-runs"


def fail(message: str) -> int:
    """Print ``gridfold: error: message`` to stderr; return the usage-error exit code 2."""
    print(f"gridfold: error: {message}", file=sys.stderr)
    return 2


def scene_name(scene: str) -> str:
    """The run's name for a scene argument: a file's stem, or the preset name itself."""
    return Path(scene).stem if scene.endswith(".toml") else scene
