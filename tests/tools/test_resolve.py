"""Name resolution on a hand-made map: every way a model writes an object, and every way it fails."""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.semantic_map import SemanticMap
from eif_agent.tools.resolve import class_in_phrase, classes_for, resolve_object, singular
from eif_agent.tools.session import SessionError


def _add(smap: SemanticMap, oid: str, x: float, z: float, y: tuple[float, float] = (0.9, 1.0),
         half: float = 0.05, step: int = 1) -> None:
    """Put one object track on the map as a frame of 50 points would."""
    n = np.array([50])
    smap.objects.observe(step, [oid], n, n * x, n * z,
                         np.array([[x - half, y[0], z - half]]), np.array([[x + half, y[1], z + half]]))


@pytest.fixture
def smap() -> SemanticMap:
    m = SemanticMap.for_start(_pose(), MapConfig(features=False, extent_m=12.0))
    _add(m, "Tomato|+01.00|+00.90|+01.00", 1.0, 1.0)  # Tomato_1, near
    _add(m, "Tomato|+04.00|+00.90|+04.00", 4.0, 4.0)  # Tomato_2, far
    _add(m, "Apple|+02.00|+00.90|+00.00", 2.0, 0.0)
    _add(m, "Fridge|-02.00|+00.00|+00.00", -2.0, 0.0, (0.0, 1.8), 0.4)
    _add(m, "Television|+00.00|+01.00|-03.00", 0.0, -3.0, (0.6, 1.2), 0.5)
    _add(m, "ButterKnife|+03.00|+00.90|+01.00", 3.0, 1.0)
    _add(m, "DiningTable|+05.00|+00.00|+00.00", 5.0, 0.0, (0.0, 0.8), 0.6)
    return m


def _pose():  # type: ignore[no-untyped-def]
    from eif_agent.envs.base import Pose

    return Pose(0.0, 0.0)


HERE = (0.0, 0.0)


@pytest.mark.parametrize("name", ["Tomato_1", "tomato_1", "tomato 1", "TOMATO#1", "the Tomato_1", "tomato1",
                                  "Tomato|+01.00|+00.90|+01.00", "`Tomato_1`"])
def test_exact_names_give_that_object(smap: SemanticMap, name: str) -> None:
    r = resolve_object(smap, name, HERE)
    assert r.handle == "Tomato_1"
    assert r.how in ("handle", "object_id")
    assert not r.note


def test_a_handle_wins_over_distance(smap: SemanticMap) -> None:
    assert resolve_object(smap, "Tomato_2", HERE).handle == "Tomato_2"


@pytest.mark.parametrize("name", ["tomato", "Tomato", "the tomato", "tomatoes", "the big red tomato",
                                  "a ripe tomato on the counter"])
def test_class_names_pick_the_nearest_and_say_which(smap: SemanticMap, name: str) -> None:
    r = resolve_object(smap, name, HERE)
    assert r.handle == "Tomato_1"
    assert r.how == "nearest"
    assert "chose the nearest, Tomato_1" in r.note and "Tomato_2" in r.note
    assert r.others == ("Tomato_2",)


def test_nearest_is_measured_from_the_agent(smap: SemanticMap) -> None:
    assert resolve_object(smap, "tomato", (4.5, 4.5)).handle == "Tomato_2"


def test_in_view_objects_are_preferred_for_actions(smap: SemanticMap) -> None:
    r = resolve_object(smap, "tomato", HERE, prefer=frozenset({"Tomato|+04.00|+00.90|+04.00"}))
    assert r.handle == "Tomato_2"
    assert "the one in view" in r.note


@pytest.mark.parametrize(("name", "handle"), [
    ("the red apple", "Apple_1"), ("apples", "Apple_1"), ("fridge", "Fridge_1"), ("the refrigerator", "Fridge_1"),
    ("TV", "Television_1"), ("television", "Television_1"), ("butter knife", "ButterKnife_1"),
    ("ButterKnife", "ButterKnife_1"), ("the table", "DiningTable_1"), ("dining table", "DiningTable_1"),
])
def test_adjectives_plurals_and_aliases(smap: SemanticMap, name: str, handle: str) -> None:
    r = resolve_object(smap, name, HERE)
    assert r.handle == handle
    assert r.how == "class"


def test_unseen_class_lists_similar_objects_and_suggests_exploring(smap: SemanticMap) -> None:
    with pytest.raises(SessionError) as e:
        resolve_object(smap, "potato", HERE)
    assert e.value.kind == "unknown_object"
    assert "no Potato has been seen yet" in e.value.message
    assert "Tomato_1" in e.value.message  # potato ~ tomato
    assert "list_frontiers" in e.value.hint and "look_around" in e.value.hint


def test_unknown_words_say_so(smap: SemanticMap) -> None:
    with pytest.raises(SessionError) as e:
        resolve_object(smap, "a flux capacitor", HERE)
    assert "names no object type I know" in e.value.message


def test_unseen_handle_lists_the_known_ones_of_its_class(smap: SemanticMap) -> None:
    with pytest.raises(SessionError) as e:
        resolve_object(smap, "Tomato_7", HERE)
    assert "no Tomato_7 has been seen" in e.value.message
    assert "Tomato_1" in e.value.message and "Tomato_2" in e.value.message


def test_a_picked_up_object_is_not_where_it_was(smap: SemanticMap) -> None:
    smap.forget("Apple|+02.00|+00.90|+00.00")
    with pytest.raises(SessionError) as e:
        resolve_object(smap, "Apple_1", HERE)
    assert "not where it was" in e.value.message


@pytest.mark.parametrize("name", ["Apple_1", "apple", "Apple|+02.00|+00.90|+00.00"])
def test_the_held_object_says_it_is_held(smap: SemanticMap, name: str) -> None:
    oid = "Apple|+02.00|+00.90|+00.00"
    smap.forget(oid)
    with pytest.raises(SessionError) as e:
        resolve_object(smap, name, HERE, held=oid)
    assert "you are holding Apple_1" in e.value.message


@pytest.mark.parametrize("name", [None, 3, "", "   ", ["Apple_1"]])
def test_bad_names_are_bad_arguments(smap: SemanticMap, name: object) -> None:
    with pytest.raises(SessionError) as e:
        resolve_object(smap, name, HERE)
    assert e.value.kind == "bad_argument"
    assert e.value.hint


def test_word_helpers() -> None:
    assert [singular(w) for w in ("tomatoes", "knives", "boxes", "glass", "cherries", "cups", "bus")] == [
        "tomato", "knife", "box", "glass", "cherry", "cup", "bus"]
    assert classes_for("counter top") == ("CounterTop",)
    assert classes_for("counter") == ("CounterTop",)
    assert classes_for("trash can") == ("GarbageCan",)
    assert class_in_phrase("put it in the sink basin") == ("SinkBasin",)
    assert class_in_phrase("the knife") == ("Knife",)
    assert class_in_phrase("nothing here") == ()
