"""The shared start of every versioned JSON file: an object, in a format this dominfer reads."""

from __future__ import annotations

import pytest

from dominfer.errors import DatasetError, EvalError
from dominfer.json_record import check_format, json_object


def test_json_object_names_the_file_and_what_is_wrong() -> None:
    assert json_object('{"a": 1}', "x.json", DatasetError) == {"a": 1}
    with pytest.raises(DatasetError, match=r"^x\.json: not JSON"):
        json_object("{", "x.json", DatasetError)
    with pytest.raises(EvalError, match=r"^y\.json: expected a JSON object"):
        json_object("[1, 2]", "y.json", EvalError)
    with pytest.raises(EvalError, match="not JSON"):  # deep nesting is not a RecursionError
        json_object("[" * 100_000, "z.json", EvalError)


def test_check_format_lists_what_it_reads_and_the_hint() -> None:
    readable = ("dominfer.thing/1", "dominfer.thing/2")
    kw = {"source": "t.json", "what": "thing"}
    assert check_format("dominfer.thing/2", readable, DatasetError, **kw) == "dominfer.thing/2"
    with pytest.raises(DatasetError) as caught:
        check_format("dominfer.thing/9", readable, DatasetError, hint="write it again", **kw)
    assert str(caught.value) == (
        "t.json: format: unknown thing format 'dominfer.thing/9'; "
        "this dominfer reads dominfer.thing/1, dominfer.thing/2; write it again"
    )
    with pytest.raises(DatasetError, match=r"info\.v: unknown thing format None; this"):
        check_format(None, readable, DatasetError, field="info.v", **kw)
