import json

import pytest

from gridfold.cli import main


def test_run_default_case_writes_summary(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--out", str(out), "--tau-end", "0.1", "--cells-per-thickness", "2"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tau_final"] == pytest.approx(0.1)
    assert summary["reached_tau_end"]
    assert summary["cortex_sigma_xx"] < 0  # the growing cortex is compressed
    assert summary["cortex_sigma_xx_max_relative_deviation"] < 1e-6
    assert (out / "state.npz").exists()
    assert "summary.json" in capsys.readouterr().out
