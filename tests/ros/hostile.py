"""Hostile messages for the fuzz tests: an honest message with one field (or one element of a
nested list) replaced by anything its type can carry on the wire, from hypothesis.

Values stay within their ROS types (rclpy refuses an out-of-range int before it is sent, so
no publisher can put one on the domain); everything else goes: negative, huge, NaN, infinite,
empty and long arrays, wrong lengths, other UAVs' ids, steps far ahead."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

from hypothesis import strategies as st

INT_BITS = {"int8": 8, "int16": 16, "int32": 32, "int64": 64}
UINT_BITS = {"uint8": 8, "uint16": 16, "uint32": 32, "uint64": 64, "byte": 8, "octet": 8}


def _int_values(kind: str) -> st.SearchStrategy[int]:
    if kind in INT_BITS:
        lo, hi = -(2 ** (INT_BITS[kind] - 1)), 2 ** (INT_BITS[kind] - 1) - 1
    else:
        lo, hi = 0, 2 ** UINT_BITS[kind] - 1
    # Mostly small values near the honest ones, some at the type's ends.
    return st.one_of(
        st.integers(-3, 60).filter(lambda v: lo <= v <= hi), st.integers(lo, hi), st.sampled_from([lo, hi])
    )


FLOATS = st.one_of(
    st.floats(-100, 100), st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e300, -1e300])
)


def scalar(kind: str) -> st.SearchStrategy[Any]:
    if kind in INT_BITS or kind in UINT_BITS:
        return _int_values(kind)
    if kind in ("float", "double", "float32", "float64"):
        return FLOATS
    if kind == "boolean" or kind == "bool":
        return st.booleans()
    if kind == "string":
        return st.text(max_size=20)
    raise ValueError(f"no strategy for {kind}")


def _element_kind(kind: str) -> tuple[str, int | None]:
    """``sequence<int32>`` -> (``int32``, None); ``sequence<T, 1>`` -> (``T``, 1)."""
    inner = kind[len("sequence<") : -1]
    if "," in inner:
        name, bound = inner.split(",")
        return name.strip(), int(bound)
    return inner, None


def _message_class(name: str) -> Any:
    package, _, kind = name.partition("/")
    module = __import__(f"{package}.msg", fromlist=[kind])
    return getattr(module, kind)


def mutate(msg: Any, data: st.DataObject, depth: int = 0) -> Any:
    """A copy of ``msg`` with one field replaced (drawn with ``data``)."""
    msg = copy.deepcopy(msg)
    fields = msg.get_fields_and_field_types()
    name = data.draw(st.sampled_from(sorted(fields)), label="field")
    kind = fields[name]
    value = getattr(msg, name)
    if kind.startswith("sequence<"):
        element, bound = _element_kind(kind)
        if "/" in element:  # a list of messages
            items = list(value)
            choice = data.draw(st.sampled_from(["mutate", "drop", "duplicate", "empty"]), label="list op")
            if choice == "mutate" and items and depth < 2:
                k = data.draw(st.integers(0, len(items) - 1), label="index")
                items[k] = mutate(items[k], data, depth + 1)
            elif choice == "drop" and items:
                items.pop(data.draw(st.integers(0, len(items) - 1), label="index"))
            elif choice == "duplicate" and items and (bound is None or len(items) < bound):
                items.append(copy.deepcopy(items[-1]))
            elif choice == "empty":
                items = []
            setattr(msg, name, items)
        else:
            length = data.draw(st.one_of(st.integers(0, 6), st.just(len(value) + 1), st.just(5000)), label="length")
            if length == 5000:  # a long array of one value: cheap to draw, long to process
                values = [data.draw(scalar(element), label="value")] * length
            else:
                values = data.draw(st.lists(scalar(element), min_size=length, max_size=length), label="values")
            setattr(msg, name, values)
    elif kind.endswith("]") and "[" in kind:  # a fixed-size array, e.g. uint8[16]
        element, size = kind[:-1].split("[")
        setattr(msg, name, data.draw(st.lists(scalar(element), min_size=int(size), max_size=int(size)), label=name))
    elif "/" in kind:  # a nested message (the header, for one)
        if depth < 2:
            setattr(msg, name, mutate(value, data, depth + 1))
    else:
        setattr(msg, name, data.draw(scalar(kind), label=name))
    return msg


def damage(raw: bytes, data: st.DataObject) -> bytes:
    """Serialized bytes no rclpy publisher would send (a node subscribed with ``raw=True``
    gets them unchecked): ``raw`` cut short, extended, or with a run of bytes overwritten."""
    at = data.draw(st.integers(0, len(raw)), label="at")
    junk = data.draw(st.binary(min_size=1, max_size=12), label="junk")
    how = data.draw(st.sampled_from(["cut", "append", "overwrite"]), label="how")
    if how == "cut":
        return raw[:at]
    if how == "append":
        return raw + junk
    return raw[:at] + junk + raw[at + len(junk) :]


def assert_refusal_changes_nothing(
    refusals: Callable[[], int], state: Callable[[], Any], deliver: Callable[[], None]
) -> None:
    """Deliver one hostile message: it must not raise, and if the node refused it (its count
    of refusals grew) the node's state must be exactly as before."""
    refused, before = refusals(), state()
    deliver()
    if refusals() > refused:
        assert state() == before
