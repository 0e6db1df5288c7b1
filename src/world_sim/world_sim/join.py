"""The world's side of the start-up handshake: who of the team has shown that the world's
messages reach it and its own reach the world, with its tag.

While the world waits for its team, it sends each UAV that has not answered yet a signed
probe on its ``observation`` topic (``protocol.PHASE_JOIN``) every
``protocol.JOIN_PROBE_PERIOD_S``, and the station one on ``ground/radio_in``; each answers
on the topic it answers a step on (``command``, ``ground/radio_out``) with its own tag. A
node merely named like a UAV, or a viewer reading its topics, cannot answer, so it cannot
start a mission the UAV would then miss the first messages of.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_coop import protocol
from uav_coop_ros.auth import GROUND_ROLE, Keyring, uav_role
from world_sim import conversions as conv


class TeamJoin:
    """Probes ``observation_pubs`` (one per UAV) and ``ground_pub`` (the station's, if any)
    while ``waiting()``; ``uavs`` and ``station`` are who answered."""

    def __init__(
        self,
        node: Node,
        keys: Keyring,
        observation_pubs: Sequence[Any],
        ground_pub: Any | None,
        ground_id: int | None,
        waiting: Callable[[], bool],
        stamp: Callable[[], Any],
    ) -> None:
        self.keys, self.observation_pubs, self.ground_pub, self.ground_id = (
            keys,
            observation_pubs,
            ground_pub,
            ground_id,
        )
        self.waiting, self.stamp = waiting, stamp
        self.uavs: set[int] = set()
        self.station = False
        clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = node.create_timer(protocol.JOIN_PROBE_PERIOD_S, self.probe, clock=clock)

    def probe(self) -> None:
        if not self.waiting():
            self.timer.cancel()
            return
        stamp = self.stamp()
        for i in sorted(set(range(len(self.observation_pubs))) - self.uavs):
            self.observation_pubs[i].publish(self.keys.sign_bytes(conv.join_probe_to_msg(i, stamp), uav_role(i)))
        if self.ground_pub is not None and self.ground_id is not None and not self.station:
            self.ground_pub.publish(self.keys.sign_bytes(conv.station_probe_to_msg(self.ground_id, stamp), GROUND_ROLE))

    def uav_answer(self, topic_uav: int, msg: Any) -> bool:
        """Whether ``msg`` (authentic, on UAV ``topic_uav``'s command topic) is an answer:
        the world then takes it as that, never as a command."""
        if msg.phase != protocol.PHASE_JOIN:
            return False
        if self.waiting() and msg.uav_id == topic_uav:
            self.uavs.add(topic_uav)
        return True

    def station_answer(self, msg: Any) -> bool:
        """Whether ``msg`` (authentic, on ``ground/radio_out``) is the station's answer."""
        if msg.phase != protocol.PHASE_JOIN:
            return False
        self.station = self.station or self.waiting()
        return True
