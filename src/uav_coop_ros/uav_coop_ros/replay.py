"""The replay node: a recorded mission published again, in its simulated time.

``uavcoop bag replay BAG [--rate F]`` starts it. Each recorded topic gets a publisher with
the QoS its recording publishers offered (a latched topic stays latched) and its messages
as recorded (raw CDR, never decoded), each when the wall clock reaches its sim time divided
by the rate. Topics are published relative to the node's namespace (the recording's
namespace stripped), so ``--team NAME`` replays into ``/NAME``. ``/clock`` is the bag's own
if it recorded one, else the replay publishes one with each new sim time, so nodes with
``use_sim_time`` follow the replay. A timer on the steady clock publishes what is due: the
node never sleeps in a callback.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from uav_coop import protocol
from uav_coop.bag.rosbag2 import BagError, BagMessage, read_info, read_messages
from uav_coop_ros.conversions import message_class, publisher_profile
from uav_coop_ros.node_tools import Param, declare, qos_profile, run_node

PARAMETERS = (
    Param("bag", "", "the rosbag2 folder to replay"),
    Param("rate", 1.0, "speed factor: 2.0 plays twice as fast as the recorded sim time", 1e-3, 1e6),
    Param(
        "linger_s", 1.0, "wall seconds to stay up after the last message (latched topics stay readable)", 0.0, 3600.0
    ),
)


class ReplayNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("replay", **kwargs)
        v = declare(self, PARAMETERS)
        if not v["bag"]:
            raise ValueError("parameter bag: the bag folder to replay is required")
        info = read_info(v["bag"])
        self.rate, self.linger_s = v["rate"], v["linger_s"]
        recorded_ns = info.custom_data.get("namespace", "/").rstrip("/") + "/"
        self.publishers_by_topic: dict[str, Any] = {}
        for topic in info.topics:
            name = topic.name[len(recorded_ns) :] if topic.name.startswith(recorded_ns) else topic.name
            qos = publisher_profile(topic.qos[0]) if topic.qos else qos_profile(protocol.LATCHED)
            self.publishers_by_topic[topic.name] = self.create_publisher(message_class(topic.type), name, qos)
        clock_topic = recorded_ns + protocol.CLOCK_TOPIC
        self.own_clock = None
        if clock_topic not in self.publishers_by_topic:
            self.own_clock = self.create_publisher(ClockMsg, protocol.CLOCK_TOPIC, qos_profile(protocol.CLOCK))
        self.messages: list[BagMessage] = list(read_messages(v["bag"], decode=False))
        self.next = 0
        self.start_ns = self.messages[0].log_time_ns if self.messages else 0
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall0 = self._steady.now().nanoseconds
        self.last_clock = -1
        self.ended_at: int | None = None
        self.done = False
        self.create_timer(0.002, self._tick, clock=self._steady)
        self.get_logger().info(
            f"replaying {len(self.messages)} messages on {len(info.topics)} topics of {info.path} at {self.rate}x"
        )

    def _tick(self) -> None:
        now = self._steady.now().nanoseconds
        if self.ended_at is not None:
            self.done = now - self.ended_at >= self.linger_s * 1e9
            return
        due = self.start_ns + (now - self.wall0) * self.rate
        while self.next < len(self.messages) and self.messages[self.next].log_time_ns <= due:
            m = self.messages[self.next]
            if self.own_clock is not None and m.log_time_ns != self.last_clock:
                self.last_clock = m.log_time_ns
                sec, nanosec = divmod(m.log_time_ns, 1_000_000_000)
                clock = ClockMsg()
                clock.clock.sec, clock.clock.nanosec = sec, nanosec
                self.own_clock.publish(clock)
            self.publishers_by_topic[m.topic].publish(m.data)  # serialized: published as it was recorded
            self.next += 1
        if self.next >= len(self.messages):
            self.ended_at = now
            self.get_logger().info(f"replayed {len(self.messages)} messages")


def main(args: list[str] | None = None) -> int:
    argv = sys.argv[1:] if args is None else args
    ros_at = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    parser = argparse.ArgumentParser(prog="replay", description=__doc__.splitlines()[0])
    parser.add_argument("bag")
    parser.add_argument("--rate", type=float, default=1.0)
    ours = parser.parse_args(argv[:ros_at])
    ros = ["replay", *argv[ros_at:]] if ros_at < len(argv) else ["replay", "--ros-args"]
    ros += ["-p", f"bag:={ours.bag}", "-p", f"rate:={float(ours.rate)}"]
    return run_node(
        "replay", lambda: ReplayNode(), lambda node: node.done, user_errors=(ValueError, BagError), args=ros
    )


if __name__ == "__main__":
    sys.exit(main())
