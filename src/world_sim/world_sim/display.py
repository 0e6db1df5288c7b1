"""What the world shows besides the lock-step: the clock, each UAV's pose, the mission's
status and heartbeat, per-link stats, ground-truth markers and the diagnostics. Display only:
the protocol (:class:`uav_coop.sim.nodes.world.WorldProtocol`) never waits on any of it."""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from uav_coop import protocol
from uav_coop.sim.mission import TRANSIT, Mission, StepStart
from uav_coop_msgs.msg import Heartbeat, LinkStats, MissionStatus
from uav_coop_ros.auth import STATUS_ROLE, Keyring
from uav_coop_ros.node_tools import qos_profile
from world_sim import conversions as conv


class WorldDisplay:
    """The world's display publishers on ``node``, for ``mission``."""

    def __init__(self, node: Node, mission: Mission[Any], keys: Keyring, stats_every: int) -> None:
        self.node, self.mission, self.keys, self.stats_every = node, mission, keys, stats_every
        latched, pub = qos_profile(protocol.LATCHED), node.create_publisher
        self.clock_pub = pub(Clock, protocol.CLOCK_TOPIC, qos_profile(protocol.CLOCK))
        self.status_pub = pub(MissionStatus, protocol.MISSION_STATUS_TOPIC, latched)
        # The heartbeat the UAVs and the station watch (uav_coop.sim.nodes.liveness): signed
        # and numbered, so that a foreign writer or a replay cannot keep them flying.
        self.alive_pub = pub(Heartbeat, protocol.WORLD_ALIVE_TOPIC, qos_profile(protocol.WORLD_ALIVE))
        self.started_ns, self.beats = time.time_ns(), 0
        self.link_pub = pub(LinkStats, protocol.LINK_STATS_TOPIC, qos_profile(protocol.STATS))
        newest = qos_profile(protocol.NEWEST)
        self.pose_pubs = [pub(PoseStamped, protocol.pose_topic(i), newest) for i in range(mission.n)]
        self.diagnostics_pub = pub(DiagnosticArray, protocol.DIAGNOSTICS_TOPIC, newest)
        self.marker_pub = pub(MarkerArray, protocol.TRUTH_MARKERS_TOPIC, latched)

    def heartbeat(self, stamp: Any) -> None:
        """The next heartbeat (every protocol.HEARTBEAT_PERIOD_S of wall time, at any pace)."""
        self.alive_pub.publish(self.keys.sign(conv.heartbeat_to_msg(self.started_ns, self.beats, stamp), STATUS_ROLE))
        self.beats += 1

    def step(self, start: StepStart, stamp: Any) -> None:
        """The clock, the poses, the status and the markers of the step that began."""
        m = self.mission
        self.clock_pub.publish(Clock(clock=stamp))
        for obs in start.observations:
            pose_pub = self.pose_pubs[obs.uav]
            if pose_pub.get_subscription_count() > 0:  # nobody listening: no cost on the step
                pose_pub.publish(conv.pose_to_msg(obs, stamp))
        self.status_pub.publish(self.keys.sign(conv.mission_status_to_msg(m, stamp), STATUS_ROLE))
        if m.done:
            return
        if m.step > 0 and m.step % self.stats_every == 0:
            self.stats(stamp)
        elif self.marker_pub.get_subscription_count() > 0:
            # A viewer or a recorder: the moving UAVs every step (all markers every stats_every).
            self.markers(stamp, moving_only=True)

    def stats(self, stamp: Any, always: bool = False) -> None:
        """Each link's counts and every marker: to whoever listens (m(m - 1) messages, built
        for nobody at 64 UAVs cost more than the step), and ``always`` at the end."""
        m = self.mission
        if always or self.link_pub.get_subscription_count() > 0:
            for (s, r), counts in sorted(m.link_counts().items()):
                self.link_pub.publish(conv.link_stats_to_msg(s, r, m.step, counts, stamp))
        if always or self.marker_pub.get_subscription_count() > 0:
            self.markers(stamp)

    def markers(self, stamp: Any, moving_only: bool = False) -> None:
        m = self.mission
        if m.phase == TRANSIT and m.transit_world is not None:
            self.marker_pub.publish(conv.transit_markers(m.transit_world, stamp, moving_only))
        else:
            self.marker_pub.publish(conv.truth_markers(m.search_scenario, m.world, stamp, moving_only))

    def diagnostics(self, stamp: Any, always: bool = False) -> None:
        """The mission's health (each lost node with why it is lost): to whoever listens,
        and ``always`` at the end."""
        if always or self.diagnostics_pub.get_subscription_count() > 0:
            self.diagnostics_pub.publish(conv.diagnostics_to_msg(self.mission, self.node.get_name(), stamp))
