"""The recorder node: every topic of its team's mission into a rosbag2 (MCAP) bag.

Thin, as the other nodes: a :class:`~uav_coop_ros.topic_watch.TopicWatch` takes each topic
of its namespace as it appears (raw: the serialized CDR, never a Python message), and the
core's :class:`uav_coop.bag.rosbag2.BagWriter` writes each message with the **simulated**
time it carries as log time. The
publishers' QoS goes into the bag, so a replay keeps latched topics latched.

A mission started with ``recorded`` (``run_mission.sh --record``) waits for the recorder:
every node joins only once each of its writers is heard by the recorder too, so the bag
holds every message from the first. The recorder ends by itself ``drain_s`` after the
mission's final status, or on SIGINT/SIGTERM; either way the bag is closed whole
(``metadata.yaml`` written last).
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from uav_coop import protocol
from uav_coop.bag.rosbag2 import BagError, BagWriter, Qos
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.auth import STATUS_ROLE, Keyring
from uav_coop_ros.node_tools import Param, declare, run_node
from uav_coop_ros.topic_watch import TopicWatch

PARAMETERS = (
    Param("bag", "", "the rosbag2 folder to write; it must not exist"),
    Param("discovery_period_s", 0.05, "wall seconds between looks at the graph for new topics", 0.001, 10.0),
    Param("drain_s", 1.0, "wall seconds to keep recording after the mission's final status", 0.0, 600.0),
    Param("key_file", "", "the mission's key file: only its world's final status ends the recording"),
    Param("dry_run", False, "take every message but write none (what taking them costs: bench_recording.py's floor)"),
    Param("scenario", "", "recorded in the bag's custom data (what the mission flew)"),
    Param("seed", -1, "recorded in the bag's custom data; -1: not given", -1, 2**31 - 1),
    Param("planner", "", "recorded in the bag's custom data"),
)


class RecorderNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("recorder", **kwargs)
        v = declare(self, PARAMETERS)
        if not v["bag"]:
            raise ValueError("parameter bag: the folder to record into is required")
        custom = {"recorded_by": "uav_coop recorder", "namespace": self.get_namespace()}
        custom.update({k: str(v[k]) for k in ("scenario", "planner") if v[k]})
        if v["seed"] >= 0:
            custom["seed"] = str(v["seed"])
        # Anyone on the domain can publish a status saying "done": only the world's counts.
        self.keys = Keyring.from_parameter(v["key_file"], self.get_namespace())
        self.writer = BagWriter(v["bag"], custom)
        self.dry_run = v["dry_run"]
        self.drain_s = v["drain_s"]
        self.status_topic = self.resolve_topic_name(protocol.MISSION_STATUS_TOPIC)
        self.finished_at: int | None = None
        self.cpu_at_first: float | None = None
        self.taken = 0
        self.done = False
        self.failed: str | None = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.watch = TopicWatch(self, self._add_topic, self._on_message, v["discovery_period_s"])
        self.create_timer(0.1, self._check_done, clock=self._steady)
        self.get_logger().info(f"recording the topics of {self.watch.prefix} into {self.writer.path}")

    def _on_message(self, topic: str, data: bytes, stamp: int) -> None:
        if self.done:
            return
        if self.cpu_at_first is None:
            self.cpu_at_first = time.process_time()
        self.taken += 1
        if not self.dry_run:
            try:
                self.writer.write(topic, stamp, data)
            except BagError as exc:
                self._fail(exc)
                return
        if topic == self.status_topic and self.finished_at is None:
            try:
                status = deserialize_message(data, MissionStatus)
            except Exception:
                return
            if status.state == MissionStatus.STATE_DONE and self.keys.verify(status, STATUS_ROLE):
                self.finished_at = self._steady.now().nanoseconds

    def _check_done(self) -> None:
        if self.finished_at is not None and self._steady.now().nanoseconds - self.finished_at >= self.drain_s * 1e9:
            self.close()

    def _add_topic(self, name: str, type_name: str, qos: list[Qos]) -> None:
        try:
            self.writer.add_topic(name, type_name, qos)
        except BagError as exc:
            self._fail(exc)

    def _fail(self, exc: BagError) -> None:
        """The bag cannot be written (a full disk, a file size limit): said once, in one line;
        the recording ends and the node exits 1, the bag left without metadata.yaml."""
        if self.failed is None:
            self.failed = str(exc)
            self.get_logger().error(f"recording failed: {exc}")
        self.done = True
        self.watch.stop()

    def close(self) -> None:
        """Close the bag whole; the node is done."""
        if self.done:
            return
        self.done = True
        self.watch.stop()
        # What taking the messages cost, the close (metadata.yaml, the MCAP summary) apart.
        cpu_us = 1e6 * (time.process_time() - (self.cpu_at_first or 0.0)) / max(self.taken, 1)
        try:
            path = self.writer.close()
        except BagError as exc:
            self._fail(exc)
            return
        total = self.writer.metadata()["rosbag2_bagfile_information"]["message_count"]
        dry = f" (dry run: {self.taken} taken, none written)" if self.dry_run else ""
        self.get_logger().info(
            f"bag {path}: {total} messages on {len(self.watch.subscriptions)} topics{dry}"
            f" ({cpu_us:.0f} µs CPU per message)"
        )


def main(args: list[str] | None = None) -> int:
    made: list[RecorderNode] = []

    def make() -> RecorderNode:
        made.append(RecorderNode())
        return made[-1]

    code = run_node(
        "recorder",
        make,
        lambda node: node.done,
        user_errors=(ValueError, BagError),
        args=args if args is not None else sys.argv,
        on_stop=lambda node: node.close(),
    )
    return 1 if code == 0 and made and made[0].failed else code


if __name__ == "__main__":
    sys.exit(main())
