"""Every example runs (the slow ones only with --runslow), with small settings where it has
them, writing into a temporary folder."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("*.py"))
FAST = {"cantilever_locking.py"}
ARGS = {
    "reproduce_rectangle.py": ["--quick", "--runs", "runs", "--docs", "docs"],
    "reproduce_curved.py": ["--quick", "--runs", "runs", "--docs", "docs"],
    "cross_validate_fipy.py": ["--quick"],
}


@pytest.mark.parametrize(
    "path",
    [p if p.name in FAST else pytest.param(p, marks=pytest.mark.slow) for p in EXAMPLES],
    ids=lambda p: p.name,
)
def test_example_runs(path, tmp_path):
    env = {**os.environ, "MPLBACKEND": "agg"}
    command = [sys.executable, str(path), *ARGS.get(path.name, [])]
    result = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=3600
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip()
