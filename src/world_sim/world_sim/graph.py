"""Who the world hears on the ROS graph before the first step: each UAV's node, the
station's, the recorder. Readers and writers are told apart by their node: a viewer
(Foxglove, ``ros2 topic echo``) reading a UAV's topics is not that UAV, and must not start
a mission whose first messages the UAV would then miss (its topics are VOLATILE)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rclpy.node import Node

from uav_coop import protocol
from uav_coop_ros.node_tools import RECORDER_NODE, reader_names


def _readers(node: Node, topics: list[str]) -> set[tuple[str, str]]:
    """The nodes (namespace, name) whose readers hear every one of ``topics``."""
    return set.intersection(
        *({(i.node_namespace, i.node_name) for i in node.get_subscriptions_info_by_topic(t)} for t in topics)
    )


def _writers(node: Node, topics: list[str]) -> set[tuple[str, str]]:
    return set.intersection(
        *({(i.node_namespace, i.node_name) for i in node.get_publishers_info_by_topic(t)} for t in topics)
    )


def _one_node(node: Node, inputs: list[str], outputs: list[str], recorded: bool) -> bool:
    """One node reads ``inputs`` and writes ``outputs``; a recorded mission's recorder reads
    the inputs too."""
    if recorded and not all(RECORDER_NODE in reader_names(node, t) for t in inputs):
        return False
    return bool(_readers(node, inputs) & _writers(node, outputs))


def uav_connected(node: Node, uav: int, transit: bool, recorded: bool) -> bool:
    """UAV ``uav``'s node reads its observations and deliveries and writes its radio (and
    transit reports) and commands."""
    outputs = [protocol.command_topic(uav), protocol.radio_out_topic(uav)]
    outputs += [protocol.transit_out_topic(uav)] if transit else []
    return _one_node(node, [protocol.observation_topic(uav), protocol.radio_in_topic(uav)], outputs, recorded)


def station_connected(node: Node, recorded: bool) -> bool:
    return _one_node(node, [protocol.GROUND_RADIO_IN_TOPIC], [protocol.GROUND_RADIO_OUT_TOPIC], recorded)


def recorder_hears(node: Node, writers: Sequence[Any]) -> bool:
    """The recorder reads each of ``writers`` (so the bag has every message)."""
    return all(RECORDER_NODE in reader_names(node, w.topic_name) for w in writers)
