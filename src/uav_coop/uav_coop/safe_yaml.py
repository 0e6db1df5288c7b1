"""A YAML loader with limits, for files nobody vouches for.

PyYAML's ``safe_load`` refuses code, but not size: a few lines of aliases ("billion laughs")
expand to gigabytes, and deep nesting ends in a ``RecursionError``. This loader bounds the
file's size, the nodes the document expands to (aliases counted at every use), the nesting
depth and the aliases themselves, and refuses duplicate mapping keys (which PyYAML
silently resolves to the last one). Every refusal is a :class:`YamlLimitError` that says
which limit and where, raised before the expansion is built.

It runs on libyaml (PyYAML's C parser): the limits are checked on the parser's event
stream, which libyaml makes without recursion, before anything is composed, so a file at
the limits is refused or read in a fraction of a second (PyYAML's pure-Python scanner took
8 s for 200,000 nodes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode


@dataclass(frozen=True)
class YamlLimits:
    max_bytes: int = 1_000_000
    max_nodes: int = 200_000  # scalars, sequences and mappings, every alias use counted again
    max_depth: int = 32
    max_aliases: int = 100


class YamlLimitError(ValueError):
    """A document beyond a limit, or with a duplicate key."""


def _where(node: Node | yaml.Event) -> str:
    mark = node.start_mark
    return "" if mark is None else f"line {mark.line + 1}, column {mark.column + 1}"


def _check_events(text: str | bytes, limits: YamlLimits) -> None:
    """Depth, expanded size and alias uses, from libyaml's events: each alias counts the
    nodes of its anchor's subtree (as expanded) again, so the bound is on the expansion
    without ever building it."""
    try:
        _walk_events(text, limits)
    except yaml.MarkedYAMLError as exc:
        # libyaml's own nesting bound (1000) can fire while it looks ahead, before ours
        if "nesting" in str(exc.problem) and exc.problem_mark is not None:
            where = f"line {exc.problem_mark.line + 1}, column {exc.problem_mark.column + 1}"
            raise YamlLimitError(f"{where}: nested deeper than {limits.max_depth} levels") from None
        raise


def _walk_events(text: str | bytes, limits: YamlLimits) -> None:
    nodes = aliases = depth = 0
    anchored: dict[str, int] = {}  # anchor -> nodes its subtree expands to
    open_at: list[tuple[str | None, int]] = []  # per open collection: (anchor, nodes before it)
    for event in yaml.parse(text, Loader=yaml.CSafeLoader):
        if isinstance(event, yaml.ScalarEvent):
            nodes += 1
            if event.anchor is not None:
                anchored[event.anchor] = 1
        elif isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > limits.max_depth:
                raise YamlLimitError(f"{_where(event)}: nested deeper than {limits.max_depth} levels")
            open_at.append((event.anchor, nodes))
            nodes += 1
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
            anchor, before = open_at.pop()
            if anchor is not None:
                anchored[anchor] = nodes - before
        elif isinstance(event, yaml.AliasEvent):
            aliases += 1
            if aliases > limits.max_aliases:
                raise YamlLimitError(f"uses aliases more than {limits.max_aliases} times")
            nodes += anchored.get(event.anchor or "", 1)  # an unknown anchor: the composer refuses it
        else:
            continue
        if nodes > limits.max_nodes:
            raise YamlLimitError(f"expands to more than {limits.max_nodes} nodes (aliases count at each use)")


def _check_keys(root: Node) -> None:
    """No mapping has a key twice (a merge key ``<<`` aside). Each node is visited once,
    however often it is aliased, with an explicit stack (no recursion)."""
    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, ScalarNode) or id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, MappingNode):
            keys: dict[Any, Node] = {}
            for key_node, value_node in node.value:
                if isinstance(key_node, ScalarNode):
                    key = key_node.value
                    if key in keys and key_node.tag != "tag:yaml.org,2002:merge":
                        raise YamlLimitError(
                            f"{_where(key_node)}: duplicate key {key!r} (first at {_where(keys[key])})"
                        )
                    keys[key] = key_node
                stack.extend((key_node, value_node))


def load(text: str | bytes, limits: YamlLimits = YamlLimits()) -> Any:
    """Parse one YAML document within ``limits``; ``YamlLimitError`` or ``yaml.YAMLError``."""
    size = len(text.encode("utf-8") if isinstance(text, str) else text)
    if size > limits.max_bytes:
        raise YamlLimitError(f"is {size} bytes, more than the {limits.max_bytes} a scenario may have")
    _check_events(text, limits)
    loader = yaml.CSafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_keys(root)
        return loader.construct_document(root)
    finally:
        loader.dispose()
