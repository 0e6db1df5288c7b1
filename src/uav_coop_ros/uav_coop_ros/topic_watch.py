"""Every topic of a namespace, as it appears, taken raw: what the recorder and the live view
share.

:class:`TopicWatch` looks at the graph every ``period_s`` (fast until the first message,
then once a second: a graph query is not free, and a mission's topics all exist before its
first step), subscribes to each new topic of its node's namespace that has a publisher,
with a profile matching all of them (:func:`uav_coop_ros.conversions.reader_profile`), and
hands each message to ``on_message(topic, serialized, sim_time_ns)``: the serialized CDR as
it arrived (never a Python message) and the simulated time it carries (its stamp; for a type
without one, the newest stamp seen). ROS's own ``rosout`` and ``parameter_events`` are not
the mission's and are left out, as is the world's heartbeat.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_coop import protocol
from uav_coop.bag.msgdefs import MsgDefError, stamp_layout, stamp_ns
from uav_coop.bag.rosbag2 import Qos
from uav_coop_ros.conversions import message_class, qos_from_profile, reader_profile

#: Not the mission's: ROS's own, and the world's heartbeat (wall-clock plumbing, numbered per
#: run: no two runs, nor a run and its in-process recording, would share it).
NOT_WATCHED = ("rosout", "parameter_events", protocol.WORLD_ALIVE_TOPIC)
#: Once messages flow, the graph is looked at this often (wall seconds).
SETTLED_PERIOD_S = 1.0


class TopicWatch:
    def __init__(
        self,
        node: Node,
        on_topic: Callable[[str, str, list[Qos]], None],
        on_message: Callable[[str, bytes, int], None],
        period_s: float = 0.05,
    ) -> None:
        self.node, self.on_topic, self.on_message = node, on_topic, on_message
        self.prefix = node.get_namespace().rstrip("/") + "/"
        self.layouts: dict[str, str] = {}
        self.subscriptions: dict[str, Any] = {}
        self.skipped: set[str] = set()
        self.newest_ns = 0
        self.flowing = False
        self.stopped = False
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._period_s = period_s
        self.timer = node.create_timer(period_s, self.discover, clock=self._clock)
        self.discover()

    def mine(self, topic: str) -> bool:
        return topic.startswith(self.prefix) and topic[len(self.prefix) :] not in NOT_WATCHED

    def discover(self) -> None:
        if self.stopped:
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions or topic in self.skipped or not self.mine(topic):
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # a subscription only: nothing to take yet
            if len(types) != 1:
                self.skipped.add(topic)
                self.node.get_logger().warning(f"{topic}: published with several types {types}; left out")
                continue
            try:
                cls = message_class(types[0])
                layout = stamp_layout(types[0])
                offered = [qos_from_profile(p.qos_profile) for p in publishers]
                self.on_topic(topic, types[0], offered)
            except (ValueError, MsgDefError) as exc:
                self.skipped.add(topic)
                self.node.get_logger().warning(f"{topic}: left out ({exc})")
                continue
            self.layouts[topic] = layout
            self.subscriptions[topic] = self.node.create_subscription(
                cls, topic, partial(self._take, topic), reader_profile(offered), raw=True
            )

    def _take(self, topic: str, data: bytes) -> None:
        if self.stopped:
            return
        if not self.flowing:  # the mission runs: its topics exist; look less often
            self.flowing = True
            self.timer.cancel()
            self.node.destroy_timer(self.timer)
            self.timer = self.node.create_timer(SETTLED_PERIOD_S, self.discover, clock=self._clock)
        stamp = stamp_ns(self.layouts[topic], data)
        if stamp is None:
            stamp = self.newest_ns
        elif stamp > self.newest_ns:
            self.newest_ns = stamp
        self.on_message(topic, data, stamp)

    def stop(self) -> None:
        self.stopped = True
