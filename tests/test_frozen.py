"""kbtool.io.frozen: read-only lists, dicts and arrays that compare and pickle as their bases."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from kbtool.io.frozen import FrozenDict, FrozenList, deep_freeze, read_only


def test_frozen_list_refuses_every_change_and_compares_as_a_list():
    x = FrozenList([1, 2, 3])
    assert x == [1, 2, 3] and isinstance(x, list)
    for change in (
        lambda: x.append(4),
        lambda: x.extend([4]),
        lambda: x.insert(0, 1),
        lambda: x.pop(),
        lambda: x.remove(1),
        lambda: x.clear(),
        lambda: x.sort(),
        lambda: x.reverse(),
        lambda: x.__setitem__(0, 9),
        lambda: x.__delitem__(0),
        lambda: x.__iadd__([1]),
    ):
        with pytest.raises(TypeError, match="immutable value"):
            change()
    assert x == [1, 2, 3]


def test_frozen_dict_refuses_every_change_and_compares_as_a_dict():
    d = FrozenDict({"a": 1})
    assert d == {"a": 1} and isinstance(d, dict)
    for change in (
        lambda: d.__setitem__("b", 2),
        lambda: d.__delitem__("a"),
        lambda: d.update(b=2),
        lambda: d.pop("a"),
        lambda: d.popitem(),
        lambda: d.setdefault("b", 2),
        lambda: d.clear(),
    ):
        with pytest.raises(TypeError):
            change()
    assert d == {"a": 1}


def test_deep_freeze_reaches_nested_values_and_survives_pickle_and_copy():
    v = deep_freeze({"a": [1, [2, 3]], "b": {"c": np.zeros(2)}})
    assert isinstance(v["a"][1], FrozenList) and isinstance(v["b"], FrozenDict)
    assert not v["b"]["c"].flags.writeable
    for w in (pickle.loads(pickle.dumps(v)), copy.deepcopy(v), copy.copy(v)):
        assert isinstance(w, FrozenDict) and isinstance(w["a"][1], FrozenList)
        assert w["a"] == [1, [2, 3]]


def test_read_only_array_refuses_writes():
    a = read_only(np.zeros(3))
    with pytest.raises(ValueError):
        a[0] = 1.0
