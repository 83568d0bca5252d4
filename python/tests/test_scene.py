"""Scenes from Python are the engine's softstep-scene/1 scenes: presets, files and dicts go
through the engine's one validation, a round trip keeps every value bit for bit, and every
invalid scene raises SceneError naming the field path — never another exception, never a crash.
"""

import json
import math

import pytest
from hypothesis import given, settings, strategies as st

import softstep
from softstep import Scene, SceneError

from conftest import ROOT


def test_a_preset_and_its_file_under_scenes_are_the_same_scene():
    assert Scene.preset("box-good") == Scene.load(ROOT / "scenes" / "box-good.json")
    s = Scene.preset("box-good")
    assert (s.name, s.particle_count, s.spring_count, s.integrator, s.max_step) == ("box-good", 8, 24, "euler", 0.01)


def test_an_unknown_preset_names_the_presets():
    with pytest.raises(SceneError, match="neither a scene file nor a preset"):
        Scene.preset("box-gud")


def test_a_missing_file_is_a_scene_error_naming_it(tmp_path):
    with pytest.raises(SceneError, match="cannot read") as e:
        Scene.load(tmp_path / "nope.json")
    assert e.value.origin.endswith("nope.json")


def test_a_bad_field_is_named_by_its_path():
    d = Scene.preset("box-good").to_dict()
    d["springs"][3]["b"] = 99
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d)
    assert e.value.path == "springs[3].b" and "does not exist" in e.value.problem


def test_a_nan_is_refused_at_its_field():
    d = Scene.preset("box-good").to_dict()
    d["environment"]["gravity"][1] = math.nan
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d)
    assert e.value.path == "environment.gravity[1]"


def test_what_is_not_json_is_a_scene_error():
    with pytest.raises(SceneError, match="expected a dict"):
        Scene.from_dict([1, 2])
    with pytest.raises(SceneError, match="not JSON data"):
        Scene.from_dict({"format": object()})


def test_to_dict_is_the_file_format_and_to_json_keeps_every_bit():
    s = Scene.preset("diamond")
    assert s.to_dict() == json.loads(s.to_json())
    assert Scene.from_json(s.to_json()).to_json() == s.to_json()


# Random valid scenes: a few particles inside the box, springs between distinct ones.
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
inside = st.floats(min_value=-7.0, max_value=7.0, allow_nan=False)
non_negative = st.floats(min_value=0.0, max_value=1e6, allow_nan=False)


@st.composite
def scenes(draw):
    n = draw(st.integers(1, 6))
    particles = []
    for _ in range(n):
        pinned = draw(st.booleans())
        p = {"position": draw(st.lists(inside, min_size=3, max_size=3)),
             "mass": draw(st.floats(min_value=1e-3, max_value=1e3)), "pinned": pinned}
        p["velocity"] = [0.0, 0.0, 0.0] if pinned else draw(st.lists(finite, min_size=3, max_size=3))
        particles.append(p)
    springs = []
    if n >= 2:
        for _ in range(draw(st.integers(0, 8))):
            a, b = draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2, unique=True))
            spring = {"a": a, "b": b, "stiffness": draw(non_negative), "damping": draw(non_negative)}
            if draw(st.booleans()):
                spring["rest_length"] = draw(non_negative)
            springs.append(spring)
    return {
        "format": "softstep-scene/1",
        "name": draw(st.text(min_size=1, max_size=12)),
        "particles": particles,
        "springs": springs,
        "environment": {"gravity": draw(st.lists(finite, min_size=3, max_size=3)),
                        "drag": draw(non_negative),
                        "restitution": draw(st.floats(0.0, 1.0)),
                        "friction": draw(non_negative),
                        "box": [15.0, 15.0, 15.0]},
        "simulation": {"integrator": draw(st.sampled_from([m["name"] for m in softstep.integrators()])),
                       "max_step": draw(st.floats(min_value=1e-6, max_value=1.0))},
    }


@settings(max_examples=150, deadline=None)
@given(scenes())
def test_random_valid_scenes_round_trip(d):
    s = Scene.from_dict(d)
    again = Scene.from_dict(s.to_dict())
    assert again == s and again.to_json() == s.to_json()
    assert s.particle_count == len(d["particles"]) and s.spring_count == len(d["springs"])


# Anything JSON can hold, put anywhere in a valid scene.
junk = st.recursive(
    st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.text(max_size=5)
    | st.floats(allow_nan=True, allow_infinity=True),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=3),
    max_leaves=6,
)


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, prefix + (i,))


@settings(max_examples=300, deadline=None)
@given(scenes(), st.data(), junk)
def test_random_invalid_scenes_raise_scene_error_never_crash(d, data, value):
    paths = [p for p in _paths(d) if p]
    path = data.draw(st.sampled_from(paths))
    target = d
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    try:
        s = Scene.from_dict(d)
    except SceneError as e:
        assert e.problem and isinstance(e.path, str)
        return
    # Still valid (the junk happened to be a good value): then it builds a world and round-trips.
    assert Scene.from_dict(s.to_dict()) == s
    softstep.World(s)
