"""Property-based tests of scene loading (hypothesis): scenes and ``--set`` overrides that are
valid, nearly valid and garbage either load or raise :class:`SceneError`, never anything
else; a scene that loads writes a ``scene.toml`` that loads back to the same scene.

300 examples per test (about 5 s in all); ``GRIDFOLD_HYPOTHESIS_EXAMPLES=3000`` searches
longer (3000 each passed, about 45 s: it found the grid counts' division by a cell width that
underflowed to 0, ``grid.aspect_ratio = 5e-324``).
"""

import datetime
import math
import os
import tomllib

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from gridfold.scene import EFFECTS, SECTIONS, Scene, SceneError, key_specs, loads_scene
from gridfold.scene.load import apply_overrides, preset_text

PRESETS = ["default", "fig2_row1", "fig5_row2", "fig6a", "fig7_row3", "fig9_row1", "fig11_row1"]
FAST = settings(
    max_examples=int(os.environ.get("GRIDFOLD_HYPOTHESIS_EXAMPLES", 300)),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# --- values ----------------------------------------------------------------------------------

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.datetimes(min_value=datetime.datetime(1, 1, 2)),
    st.dates(),
)
garbage = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=10,
)


def _number(spec, integer):
    """A number near the key's limits: inside, on and just outside them."""
    anchors = [v for v in (spec.gt, spec.ge, spec.lt, spec.le) if v is not None] or [0.0, 1.0]
    near = st.sampled_from(anchors).flatmap(
        lambda a: st.sampled_from([a, a - 1, a + 1, a * 2, a / 2, a + 1e-9, a - 1e-9, a * 1e6])
    )
    wide = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False)
    values = st.one_of(near, wide)
    return values.map(lambda v: int(v)) if integer else values


def value_for(spec):
    """Mostly values of the key's type around its limits, sometimes anything."""
    if spec.choices is not None:
        typed = st.one_of(st.sampled_from(spec.choices), st.text(max_size=10))
    elif spec.type == "float":
        typed = _number(spec, integer=False)
    elif spec.type == "int":
        typed = _number(spec, integer=True)
    elif spec.type == "bool":
        typed = st.booleans()
    elif spec.type == "str":
        typed = st.text(max_size=40)  # control characters included
    else:  # floats
        typed = st.lists(_number(spec, integer=False), max_size=4)
    return st.one_of(typed, typed, typed, st.none(), scalars)


def valid_value(spec):
    """A value of the key's type inside its own limits (other keys' rules may still fail)."""
    if spec.choices is not None:
        return st.sampled_from(spec.choices)
    if spec.type in ("float", "floats"):
        lo = spec.gt if spec.gt is not None else spec.ge
        hi = spec.lt if spec.lt is not None else spec.le
        lo = -1e3 if lo is None else lo
        hi = lo + 1e3 if hi is None else hi
        number = st.floats(
            min_value=lo,
            max_value=hi,
            exclude_min=spec.gt is not None,
            exclude_max=spec.lt is not None,
            allow_nan=False,
        )
        return st.lists(number, max_size=3) if spec.type == "floats" else number
    if spec.type == "int":
        lo = int(spec.ge if spec.ge is not None else 0)
        return st.integers(min_value=lo, max_value=lo + 64)
    if spec.type == "bool":
        return st.booleans()
    return st.text(max_size=40)


@st.composite
def valid_edit(draw):
    """Set one section key, or one key of the first effect, to a value within its limits."""
    if draw(st.booleans()):
        name = draw(st.sampled_from(sorted(SECTIONS)))
        specs = key_specs(SECTIONS[name])
        path = (name,)
    else:
        kind = draw(st.sampled_from(sorted(EFFECTS)))
        specs = key_specs(EFFECTS[kind])
        path = ("effects", 0)
        if not specs or draw(st.booleans()):
            return (*path, "type"), kind
    key = draw(st.sampled_from(sorted(specs)))
    return (*path, key), draw(valid_value(specs[key]))


# --- edits of a preset -------------------------------------------------------------------


@st.composite
def section_edit(draw):
    """Set one section key to a value of (mostly) its type."""
    name = draw(st.sampled_from(sorted(SECTIONS)))
    specs = key_specs(SECTIONS[name])
    key = draw(st.sampled_from(sorted(specs)))
    return (name, key), draw(value_for(specs[key]))


@st.composite
def effect_edit(draw):
    """Set one key of an effect, or add an effect, or change an effect's type."""
    kind = draw(st.sampled_from(sorted(EFFECTS)))
    index = draw(st.integers(min_value=0, max_value=3))
    specs = key_specs(EFFECTS[kind])
    if draw(st.booleans()) or not specs:
        return ("effects", index, "type"), kind
    key = draw(st.sampled_from(sorted(specs)))
    return ("effects", index, key), draw(value_for(specs[key]))


@st.composite
def garbage_edit(draw):
    """A key or a whole section replaced by garbage, or a misspelt name."""
    name = draw(st.one_of(st.sampled_from(sorted(SECTIONS)), st.text(min_size=1, max_size=8)))
    key = draw(st.text(min_size=1, max_size=10))
    return (name, key), draw(garbage)


edits = st.lists(
    st.one_of(valid_edit(), valid_edit(), section_edit(), effect_edit(), garbage_edit()),
    max_size=4,
)


def _edited(data, edit_list):
    """The preset data with the edits applied as ``--set`` pairs would be; an override the
    scene cannot take (an effect index beyond the end) is itself a SceneError."""
    return apply_overrides(data, edit_list)


def _load_or_scene_error(text, overrides=()):
    try:
        return loads_scene(text, overrides)
    except SceneError as err:
        assert str(err)  # a message, one problem per line
        assert all(isinstance(p, tuple) and len(p) == 3 for p in err.problems)
        return None


def _round_trips(scene):
    again = loads_scene(scene.to_toml())
    assert again == scene
    assert Scene.from_dict(scene.to_dict()) == scene


@FAST
@given(name=st.sampled_from(PRESETS), edit_list=edits)
def test_edited_presets_load_or_raise_scene_error(name, edit_list):
    data = tomllib.loads(preset_text(name))
    try:
        data = _edited(data, edit_list)
    except SceneError:
        return
    try:
        scene = Scene.from_dict(data)
    except SceneError as err:
        assert err.problems and str(err)
        event(f"scene error ({min(len(err.problems), 3)}+ problems)")
        return
    event("valid scene")
    _round_trips(scene)


def _toml_text(value):
    """A value as ``--set`` would receive it: TOML, or text that is not TOML at all."""
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    if isinstance(value, str):
        return value
    return repr(value).replace("True", "true").replace("False", "false").replace("None", "null")


@st.composite
def set_string(draw):
    """``section.key=value`` strings: well formed, nearly, and arbitrary text."""
    (path, value) = draw(st.one_of(valid_edit(), valid_edit(), section_edit(), effect_edit()))
    good = ".".join(map(str, path)) + "=" + _toml_text(value)
    return draw(
        st.one_of(
            st.just(good),
            st.just(good.replace("=", "", 1)),
            st.just(good.replace(".", "..", 1)),
            st.text(max_size=30),
            st.text(alphabet="abcdefgrunoty._=0123456789[]\"'", max_size=30),
        )
    )


@FAST
@given(name=st.sampled_from(PRESETS), overrides=st.lists(set_string(), max_size=4))
def test_set_overrides_load_or_raise_scene_error(name, overrides):
    scene = _load_or_scene_error(preset_text(name), overrides)
    event("valid scene" if scene is not None else "scene error")
    if scene is not None:
        _round_trips(scene)


@FAST
@given(
    text=st.one_of(
        st.text(max_size=200),
        st.sampled_from(PRESETS)
        .map(preset_text)
        .flatmap(
            lambda t: st.integers(0, len(t)).map(lambda k: t[:k])  # a preset cut short
        ),
    )
)
def test_any_text_loads_or_raises_scene_error(text):
    scene = _load_or_scene_error(text)
    if scene is not None:
        _round_trips(scene)


@FAST
@given(data=garbage)
def test_garbage_data_raises_scene_error(data):
    with pytest.raises(SceneError):
        Scene.from_dict(data)
