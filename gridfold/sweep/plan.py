"""The plan of a sweep: swept keys (axes), their values, and one task per combination."""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..scene import SceneError, load_scene, parse_override

RUNS_DIR = "runs"
"""Sub-folder of the sweep folder holding one folder per run."""


@dataclass(frozen=True)
class Axis:
    """One swept scene key and its values.

    Attributes
    ----------
    key : str
        Dotted scene key, e.g. ``"growth.gamma_g"`` or ``"effects.0.amplitude"``.
    texts : tuple of str
        The values as given (each a TOML value, as for ``--set``).
    values : tuple
        The parsed values.
    """

    key: str
    texts: tuple[str, ...]
    values: tuple[Any, ...]

    @property
    def overrides(self) -> list[str]:
        """``key=value`` override strings, one per value."""
        return [f"{self.key}={text}" for text in self.texts]


def split_values(text: str) -> list[str]:
    """Split ``text`` at the commas that are not inside brackets or quotes.

    ``"2.5e-2,2.5e-3"`` -> ``["2.5e-2", "2.5e-3"]``; ``"[0.1, 0.2],[0.3]"`` ->
    ``["[0.1, 0.2]", "[0.3]"]``; ``'"a,b",c'`` -> ``['"a,b"', "c"]``.
    """
    parts, depth, quote, start = [], 0, "", 0
    for i, char in enumerate(text):
        if quote:
            if char == quote:
                quote = ""
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    parts.append(text[start:].strip())
    return parts


def parse_axis(text: str) -> Axis:
    """``"section.key=v1,v2,..."`` -> :class:`Axis` (values parsed as ``--set`` parses them).

    Raises
    ------
    gridfold.scene.SceneError
        For a malformed key, an empty or repeated value.
    """
    if "=" not in text:
        msg = f"bad --grid {text!r}: expected section.key=v1,v2,... (e.g. material.beta=0.5,1,2)"
        raise SceneError(msg, "", text)
    key, values_text = (s.strip() for s in text.split("=", 1))
    texts = split_values(values_text)
    if any(t == "" for t in texts):
        raise SceneError(f"bad --grid {text!r}: an empty value", key, text)
    values = []
    for t in texts:
        path, value = parse_override(f"{key}={t}")
        values.append(value)
    if len({json.dumps(v, sort_keys=True) for v in values}) < len(values):
        raise SceneError(f"bad --grid {text!r}: a value is repeated", key, text)
    return Axis(".".join(map(str, path)), tuple(texts), tuple(values))


def _value_label(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "-".join(_value_label(v) for v in value) or "none"
    text = repr(value) if isinstance(value, float) else json.dumps(value)
    return re.sub(r"[^A-Za-z0-9.+=-]+", "-", text.strip('"')).strip("-") or "value"


def _axis_labels(axes: Sequence[Axis]) -> list[str]:
    """Short axis names for folder names: the last part of the key when that is unique."""
    short = [axis.key.split(".")[-1] for axis in axes]
    return [s if short.count(s) == 1 else axis.key for s, axis in zip(short, axes, strict=True)]


@dataclass
class SweepTask:
    """One run of the sweep.

    Attributes
    ----------
    name : str
        Folder name, e.g. ``gamma_g=0.025_beta=0.5``.
    values : dict
        Swept key -> value.
    overrides : list of str
        All overrides of this run (``--set`` first, then the swept values).
    out_dir : pathlib.Path
        The run's folder.
    scene_toml : str or None
        The resolved scene (None if the overrides give an invalid scene).
    error : str or None
        Why the scene is invalid.
    """

    name: str
    values: dict[str, Any]
    overrides: list[str]
    out_dir: Path
    scene_toml: str | None = None
    error: str | None = None
    scene: dict[str, Any] | None = field(default=None, repr=False)


def plan_sweep(
    scene: str, axes: Sequence[Axis], overrides: Iterable[str] = (), out: str | Path = "."
) -> list[SweepTask]:
    """The runs of a sweep: one per combination of the axis values, in C order.

    Every scene is loaded and validated here (on the client); an invalid combination gives a
    task with ``error`` set and no ``scene_toml``.

    Parameters
    ----------
    scene : str
        Scene file or preset name.
    axes : sequence of Axis
        The swept keys; at least one, distinct keys.
    overrides : iterable of str
        ``key=value`` overrides applied to every run (before the swept values).
    out : str or os.PathLike
        The sweep folder; each run goes into ``out/runs/NAME``.
    """
    axes = list(axes)
    if not axes:
        raise ValueError("a sweep needs at least one axis (--grid key=v1,v2,...)")
    keys = [axis.key for axis in axes]
    if len(set(keys)) < len(keys):
        raise ValueError(f"a key is swept twice: {', '.join(keys)}")
    labels = _axis_labels(axes)
    base = list(overrides)
    tasks = []
    for combination in itertools.product(*(range(len(axis.values)) for axis in axes)):
        values = {axis.key: axis.values[i] for axis, i in zip(axes, combination, strict=True)}
        name = "_".join(
            f"{label}={_value_label(axis.values[i])}"
            for label, axis, i in zip(labels, axes, combination, strict=True)
        )
        run_overrides = base + [
            axis.overrides[i] for axis, i in zip(axes, combination, strict=True)
        ]
        task = SweepTask(name, values, run_overrides, Path(out) / RUNS_DIR / name)
        try:
            resolved = load_scene(scene, run_overrides)
        except SceneError as err:
            task.error = f"SceneError: {err}"
        else:
            task.scene_toml = resolved.to_toml()
            task.scene = resolved.to_dict()
        tasks.append(task)
    return tasks
