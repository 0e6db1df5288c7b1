"""A YAML loader with limits, for files nobody vouches for.

PyYAML's ``safe_load`` refuses code, but not size: a few lines of aliases ("billion laughs")
expand to gigabytes, and deep nesting ends in a ``RecursionError``. This loader bounds the
file's size, the nodes the document expands to (aliases counted at every use), the nesting
depth and the aliases themselves, and refuses duplicate mapping keys (which PyYAML
silently resolves to the last one). Every refusal is a :class:`YamlLimitError` that says
which limit and where, raised before the expansion is built.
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


def _where(node: Node) -> str:
    mark = node.start_mark
    return f"line {mark.line + 1}, column {mark.column + 1}"


class _BoundedLoader(yaml.SafeLoader):
    limits = YamlLimits()
    _depth = 0

    # Depth is bounded while scanning and composing, before PyYAML's own recursion (and its
    # quadratic bookkeeping of deeply nested flow collections) can run away.
    def fetch_flow_sequence_start(self) -> None:
        self._flow_guard()
        super().fetch_flow_sequence_start()

    def fetch_flow_mapping_start(self) -> None:
        self._flow_guard()
        super().fetch_flow_mapping_start()

    def _flow_guard(self) -> None:
        if self.flow_level >= self.limits.max_depth:
            mark = self.get_mark()
            raise YamlLimitError(
                f"line {mark.line + 1}, column {mark.column + 1}: nested deeper than {self.limits.max_depth} levels"
            )

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        self._depth += 1
        try:
            if self._depth > self.limits.max_depth:
                mark = self.peek_event().start_mark  # type: ignore[no-untyped-call]
                raise YamlLimitError(
                    f"line {mark.line + 1}, column {mark.column + 1}: nested deeper than {self.limits.max_depth} levels"
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> Node | None:
        node = super().compose_document()
        if node is not None:
            self._check(node)
        return node

    def _check(self, root: Node) -> None:
        # The composed graph shares aliased nodes; walking it with an explicit stack counts
        # each use, without ever building the expansion, and without recursion.
        limits = self.limits
        nodes = 0
        seen_ids: dict[int, int] = {}
        stack: list[tuple[Node, int]] = [(root, 1)]
        while stack:
            node, depth = stack.pop()
            nodes += 1
            if nodes > limits.max_nodes:
                raise YamlLimitError(f"expands to more than {limits.max_nodes} nodes (aliases count at each use)")
            if depth > limits.max_depth:
                raise YamlLimitError(f"{_where(node)}: nested deeper than {limits.max_depth} levels")
            if isinstance(node, ScalarNode):
                continue
            uses = seen_ids.get(id(node), 0)
            seen_ids[id(node)] = uses + 1
            if uses and sum(n - 1 for n in seen_ids.values()) > limits.max_aliases:
                raise YamlLimitError(f"uses aliases more than {limits.max_aliases} times")
            if isinstance(node, SequenceNode):
                stack.extend((child, depth + 1) for child in node.value)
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
                    stack.append((key_node, depth + 1))
                    stack.append((value_node, depth + 1))


def load(text: str | bytes, limits: YamlLimits = YamlLimits()) -> Any:
    """Parse one YAML document within ``limits``; ``YamlLimitError`` or ``yaml.YAMLError``."""
    size = len(text.encode("utf-8") if isinstance(text, str) else text)
    if size > limits.max_bytes:
        raise YamlLimitError(f"is {size} bytes, more than the {limits.max_bytes} a scenario may have")
    loader_class = type("Loader", (_BoundedLoader,), {"limits": limits})
    loader = loader_class(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()
