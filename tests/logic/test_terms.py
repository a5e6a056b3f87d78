from __future__ import annotations

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic import Object, Parameter, Type, TypeHierarchy


def test_names_must_survive_fast_downward() -> None:
    with pytest.raises(LogicError, match="lower-case"):
        Object("Cube")
    with pytest.raises(LogicError):
        Parameter("1x")
    assert Object("cube_1-a", "block").name == "cube_1-a"


def test_type_needs_a_parent_except_the_root() -> None:
    with pytest.raises(LogicError, match="no parent"):
        Type("block", None)
    with pytest.raises(LogicError, match="root"):
        Type("object", "thing")
    with pytest.raises(LogicError, match="own parent"):
        Type("block", "block")


def test_hierarchy_ancestors_and_subtypes() -> None:
    h = TypeHierarchy([Type("movable"), Type("block", "movable"), Type("region")])
    assert h.ancestors("block") == ("block", "movable", "object")
    assert h.is_subtype("block", "movable")
    assert h.is_subtype("block", "object")
    assert not h.is_subtype("movable", "block")
    assert not h.is_subtype("region", "movable")
    assert "object" in h
    assert [t.name for t in h.sorted()] == ["object", "movable", "region", "block"]


def test_hierarchy_rejects_unknown_parent_and_cycles() -> None:
    with pytest.raises(UnknownNameError, match="known types: block, object"):
        TypeHierarchy([Type("block", "thing")])
    with pytest.raises(LogicError, match="cycle"):
        TypeHierarchy([Type("a", "b"), Type("b", "a")])


def test_hierarchy_equality_ignores_order() -> None:
    a = TypeHierarchy([Type("x"), Type("y", "x")])
    b = TypeHierarchy([Type("y", "x"), Type("x")])
    assert a == b
    assert hash(a) == hash(b)
    assert a != TypeHierarchy([Type("x"), Type("y")])


@pytest.mark.parametrize("word", ["and", "not", "either", "domain", "object"])
def test_pddl_keywords_are_not_names(word: str) -> None:
    with pytest.raises(LogicError, match="PDDL keyword"):
        Object(word)


def test_object_is_a_type_name() -> None:
    assert Parameter("x", "object").type == "object"
