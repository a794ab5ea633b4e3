"""``gridfold scenes`` lists the built-in scenes, ``gridfold show NAME`` prints one."""

from __future__ import annotations

import argparse

from ..scene import SceneError, list_presets, preset_text
from .common import fail


def scenes_command(args: argparse.Namespace) -> int:
    presets = list_presets()
    width = max(map(len, presets))
    for name, description in presets.items():
        print(f"{name:<{width}}  {description}")
    return 0


def show_command(args: argparse.Namespace) -> int:
    try:
        print(preset_text(args.name), end="")
    except SceneError as err:
        return fail(str(err))
    return 0


def add_parsers(subparsers) -> None:
    """Register ``gridfold scenes`` and ``gridfold show``."""
    scenes = subparsers.add_parser("scenes", help="list the built-in scenes")
    scenes.set_defaults(func=scenes_command)
    show = subparsers.add_parser("show", help="print a built-in scene's TOML")
    show.add_argument("name")
    show.set_defaults(func=show_command)
