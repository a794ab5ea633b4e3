"""What every scene key shares: its :class:`KeySpec`, the :class:`SceneError` that names a bad
one, and :func:`format_value`, which writes a value as TOML (the messages and the resolved
``scene.toml`` both use it).

:mod:`gridfold.scene.schema` declares the keys with :func:`key` and re-exports these names.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["KeySpec", "SceneError", "format_value", "key"]


class SceneError(ValueError):
    """An invalid scene: the message names the key path, the offending value and what is allowed.

    ``path`` is the dotted key path (``"growth.gamma_g"``, ``"effects.0.amplitude"``) or ``""``
    when the problem is not tied to one key; ``value`` is the offending value (or None).
    Validation reports every problem of a scene at once: ``problems`` holds one
    ``(path, value, text)`` per problem (the message lists them one per line; ``path`` and
    ``value`` are the first one's).
    """

    def __init__(
        self,
        message: str,
        path: str = "",
        value: Any = None,
        problems: tuple[tuple[str, Any, str], ...] = (),
    ):
        super().__init__(message)
        self.path = path
        self.value = value
        self.problems = tuple(problems) or ((path, value, message),)

    @classmethod
    def combine(cls, problems: list[tuple[str, Any, str]], prefix: str = "") -> SceneError:
        """One error for ``problems`` (``(path, value, text)`` each): the text itself for
        one, else a count and one problem per line; ``prefix`` (``"scene.toml: "``) first."""
        if len(problems) == 1:
            message = prefix + problems[0][2]
        else:
            message = f"{prefix}{len(problems)} problems:\n" + "\n".join(
                f"  {text}" for _, _, text in problems
            )
        path, value, _ = problems[0]
        return cls(message, path, value, tuple(problems))


#: The escapes of a TOML basic string; other control characters are written as \\uXXXX.
_TOML_ESCAPES = {
    "\\": "\\\\",
    '"': '\\"',
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _escape_control(c: str) -> str:
    return f"\\u{ord(c):04X}" if ord(c) < 0x20 or ord(c) == 0x7F else c


def format_value(value: Any) -> str:
    """A value as it is written in TOML (``true``, ``"text"``, ``[0.1, 0.2]``, ``null``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + "".join(_TOML_ESCAPES.get(c) or _escape_control(c) for c in value) + '"'
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {format_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


@dataclass(frozen=True)
class KeySpec:
    """What one scene key is and what it allows (filled in from the dataclass field)."""

    description: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    applies_to: tuple[str, ...] | None = None  # geometry kinds the key is used for (None: all)
    # Filled in by key_specs():
    name: str = ""
    type: str = ""  # "float" | "int" | "str" | "bool" | "floats"
    nullable: bool = False
    choices: tuple[str, ...] | None = None
    required: bool = False
    default: Any = None

    def allowed(self) -> str:
        """The allowed values in words, e.g. ``'a number > 0'`` or ``'one of "a", "b"'``."""
        if self.choices is not None:
            text = "one of " + ", ".join(format_value(c) for c in self.choices)
        else:
            text = {
                "float": "a number",
                "int": "an integer",
                "str": "a string",
                "bool": "true or false",
                "floats": "an array of numbers",
            }[self.type]
            bounds = []
            if self.gt is not None:
                bounds.append(f"> {self.gt:g}")
            if self.ge is not None:
                bounds.append(f">= {self.ge:g}")
            if self.lt is not None:
                bounds.append(f"< {self.lt:g}")
            if self.le is not None:
                bounds.append(f"<= {self.le:g}")
            if bounds:
                text += " " + " and ".join(bounds)
        if self.nullable:
            text += " (or omitted/null)"
        return text


def key(description: str, default: Any = dataclasses.MISSING, **limits: Any) -> Any:
    """A section key: the field's metadata holds what :class:`KeySpec` reads (the same
    metadata as :func:`gridfold.growth.effects.parameter` gives an effect parameter)."""
    metadata = {"description": description, **limits}
    if default is dataclasses.MISSING:
        return field(metadata=metadata)
    if isinstance(default, (list, dict)):
        raise TypeError("mutable default")
    return field(default=default, metadata=metadata)
