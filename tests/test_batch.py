"""Scripted runs: reuse of finished runs and the generated sections of the docs."""

import json

import pytest

from gridfold.runs.batch import finished_summary, wanted_scene, write_generated


@pytest.mark.parametrize(
    ("before", "after"),
    [
        ("", "<!-- generated -->\nNEW\n<!-- /generated -->\n"),
        ("intro\n", "intro\n<!-- generated -->\nNEW\n<!-- /generated -->\n"),
        (
            "intro\n<!-- generated -->\nold\n<!-- /generated -->\nend\n",
            "intro\n<!-- generated -->\nNEW\n<!-- /generated -->\nend\n",
        ),
    ],
)
def test_write_generated_replaces_only_the_marked_block(tmp_path, before, after):
    path = tmp_path / "results.md"
    if before:
        path.write_text(before)
    write_generated(path, "NEW")
    assert path.read_text() == after


@pytest.mark.parametrize(
    ("change", "reused"),
    [({}, True), ({"interrupted": True}, False), ({"gamma_g": 0.5}, False)],
)
def test_a_finished_run_is_reused_only_for_the_same_scene(tmp_path, change, reused):
    scene = wanted_scene("fig7_row2", ["grid.cells_per_thickness=2"])
    stored = json.loads(json.dumps(scene))
    if "gamma_g" in change:
        stored["growth"]["gamma_g"] = change["gamma_g"]
    summary = {"scene": stored, "interrupted": change.get("interrupted", False)}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert (finished_summary(tmp_path, scene) is not None) is reused
    assert finished_summary(tmp_path / "missing", scene) is None
