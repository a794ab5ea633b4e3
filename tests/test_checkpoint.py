"""Checkpoints record what run they belong to, and refuse a resume of anything else."""

import numpy as np
import pytest

from gridfold.io.checkpoint import Checkpoint, CheckpointMismatchError, differences

IDENTITY = {"scene_hash": "ab12", "grid_shape": [32, 14], "gridfold_version": "0.1.0"}
SETTINGS = {"tau_end": 1.0, "tolerance": 1e-3}


def _checkpoint(tau=0.25, steps=7):
    rng = np.random.default_rng(3)
    return Checkpoint(
        tau,
        rng.random((6, 2)),
        rng.random((6, 2)),
        rng.random(10),
        rng.random(10),
        1e-3,
        {"steps": steps},
        {"tau": [0.1, 0.25]},
        SETTINGS,
        IDENTITY,
    )


def test_the_identity_is_saved_and_read_back(tmp_path):
    _checkpoint().save(tmp_path)
    loaded = Checkpoint.load(tmp_path)
    assert loaded.identity == IDENTITY and loaded.settings == SETTINGS
    loaded.check(IDENTITY, SETTINGS, tmp_path)  # the same run: no error


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"scene_hash": "cd34"}, "the scene differs from the one it started with"),
        ({"grid_shape": [64, 28]}, "grid_shape: checkpoint [32, 14], now [64, 28]"),
        ({"gridfold_version": "0.2.0"}, "gridfold_version: checkpoint '0.1.0', now '0.2.0'"),
        ({"tolerance": 1e-4}, "tolerance: checkpoint 0.001, now 0.0001"),
    ],
)
def test_a_resume_of_another_run_is_refused_naming_what_differs(tmp_path, change, named):
    identity = {**IDENTITY, **{k: v for k, v in change.items() if k in IDENTITY}}
    settings = {**SETTINGS, **{k: v for k, v in change.items() if k in SETTINGS}}
    with pytest.raises(CheckpointMismatchError) as err:
        _checkpoint().check(identity, settings, tmp_path)
    message = str(err.value)
    assert f"cannot resume {tmp_path}" in message and named in message
    listed = 0 if "scene_hash" in change else 1  # a hash says little: the scene differs
    assert message.count(": checkpoint ") == listed and "\n" not in message  # what differs


def test_a_checkpoint_without_identity_is_refused(tmp_path):
    old = _checkpoint()
    old.identity = {}
    with pytest.raises(CheckpointMismatchError, match="grid_shape: checkpoint None"):
        old.check(IDENTITY, SETTINGS, tmp_path)


@pytest.mark.parametrize(
    ("tau", "steps", "initial"), [(0.0, 0, True), (0.0, 3, False), (0.1, 0, False)]
)
def test_the_initial_checkpoint_is_recognised(tau, steps, initial):
    assert _checkpoint(tau, steps).initial is initial


def test_differences_lists_keys_missing_on_either_side():
    assert differences({"a": 1}, {"b": 2}) == [
        "a: checkpoint 1, now None",
        "b: checkpoint None, now 2",
    ]
    assert differences({"a": [1, 2]}, {"a": [1, 2]}) == []
