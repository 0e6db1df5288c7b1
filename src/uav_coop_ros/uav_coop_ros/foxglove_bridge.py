"""The live view: a mission served over the Foxglove WebSocket protocol (``foxglove-sdk``).

Thin, as the recorder: a :class:`~uav_coop_ros.topic_watch.TopicWatch` takes every topic of
its team's namespace raw, and each becomes a Foxglove channel (message encoding ``cdr``,
schema the type's ``ros2msg`` complete definition, exactly what a bag carries), its messages
logged as they arrived with their simulated time. The server listens on ``host`` (loopback
by default: only this machine sees the mission) at ``port``; it advertises the Time
capability and broadcasts the mission's sim time, so Foxglove's clock follows the mission.
A client that subscribes to a latched topic (maps, plans, markers, the status) gets its
latest message at once, as a late ROS subscriber would.

Open https://app.foxglove.dev or Foxglove desktop, "Open connection", ``ws://localhost:PORT``,
and load ``docs/viewers/uav_coop.foxglove.json`` (docs/ros.md, Record and watch).
"""

from __future__ import annotations

import sys
import threading
from typing import Any

from rclpy.node import Node

from uav_coop.bag.msgdefs import complete_definition
from uav_coop.bag.rosbag2 import Qos
from uav_coop_ros.node_tools import Param, declare, run_node
from uav_coop_ros.topic_watch import TopicWatch

PARAMETERS = (
    Param("port", 8765, "TCP port of the WebSocket server (0: any free port, logged)", 0, 65535),
    Param("host", "127.0.0.1", "address to listen on; the default keeps the mission on this machine"),
    Param("discovery_period_s", 0.05, "wall seconds between looks at the graph for new topics", 0.001, 10.0),
)


class _Latched:
    """The server's listener: a client subscribing to a latched channel gets its latest
    message now (Foxglove channels keep none). Called from the server's threads."""

    def __init__(self, bridge: FoxgloveBridge) -> None:
        self.bridge = bridge

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.bridge.replay_latest(channel.topic)


class FoxgloveBridge(Node):
    def __init__(self, **kwargs: Any) -> None:
        import foxglove

        super().__init__("foxglove_bridge", **kwargs)
        v = declare(self, PARAMETERS)
        self._foxglove = foxglove
        self.channels: dict[str, Any] = {}
        self.latched: set[str] = set()
        self.latest: dict[str, tuple[bytes, int]] = {}
        self._lock = threading.Lock()
        try:
            self.server = foxglove.start_server(
                name=f"uav_coop {self.get_namespace()}",
                host=v["host"],
                port=v["port"],
                capabilities=[foxglove.Capability.Time],
                server_listener=_Latched(self),
                supported_encodings=["cdr"],
            )
        except Exception as exc:  # the SDK raises its own error types
            raise ValueError(f"cannot serve on {v['host']}:{v['port']} ({exc})") from None
        self.port = self.server.port
        self.clock_ns = -1
        self.done = False
        self.watch = TopicWatch(self, self._on_topic, self._on_message, v["discovery_period_s"])
        where = f"ws://{v['host']}:{self.port}"
        self.get_logger().info(f"Foxglove WebSocket server on {where} (the topics of {self.watch.prefix})")

    def _on_topic(self, topic: str, type_name: str, offered: list[Qos]) -> None:
        schema = self._foxglove.Schema(name=type_name, encoding="ros2msg", data=complete_definition(type_name).encode())
        self.channels[topic] = self._foxglove.Channel(topic, schema=schema, message_encoding="cdr")
        if offered and all(q.transient_local for q in offered):
            self.latched.add(topic)

    def _on_message(self, topic: str, data: bytes, stamp: int) -> None:
        if topic in self.latched:
            with self._lock:
                self.latest[topic] = (data, stamp)
        self.channels[topic].log(data, log_time=stamp)
        if stamp > self.clock_ns:
            self.clock_ns = stamp
            self.server.broadcast_time(stamp)

    def replay_latest(self, topic: str) -> None:
        with self._lock:
            latest = self.latest.get(topic)
        channel = self.channels.get(topic)
        if latest is not None and channel is not None:
            channel.log(latest[0], log_time=latest[1])

    def stop(self) -> None:
        if not self.done:
            self.done = True
            self.watch.stop()
            self.server.stop()


def main(args: list[str] | None = None) -> int:
    return run_node(
        "foxglove_bridge",
        lambda: FoxgloveBridge(),
        lambda node: node.done,
        user_errors=(ValueError,),
        args=args if args is not None else sys.argv,
        on_stop=lambda node: node.stop(),
    )


if __name__ == "__main__":
    sys.exit(main())
