"""What a UAV shows besides the lock-step: its belief map, its plan and its teammates as it
sees them. Display only: the protocol (:class:`uav_coop.sim.nodes.uav.UavProtocol`) never
waits on any of it, and nothing is built for nobody (at 16 UAVs and more, building these
for no listener cost more than the step)."""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import OccupancyGrid, Path
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from uav_agent import conversions as conv
from uav_coop import protocol
from uav_coop.sim.agent import Agent
from uav_coop.sim.nodes.uav import SearchCommand
from uav_coop_msgs.msg import TeammateEstimate
from uav_coop_ros.node_tools import listened, qos_profile


class UavDisplay:
    """The display publishers of UAV ``uav_id`` on ``node``, every ``publish_every`` steps."""

    def __init__(self, node: Node, uav_id: int, publish_every: int) -> None:
        self.uav_id, self.publish_every = uav_id, publish_every
        # Every update of every teammate matters to a recorder (STATS), none to a late joiner.
        latched, stats, pub = qos_profile(protocol.LATCHED), qos_profile(protocol.STATS), node.create_publisher
        self.belief_pub = pub(OccupancyGrid, protocol.belief_topic(uav_id), latched)
        self.plan_pub = pub(Path, protocol.plan_topic(uav_id), latched)
        self.teammates_pub = pub(TeammateEstimate, protocol.teammates_topic(uav_id), stats)
        self.teammate_markers_pub = pub(MarkerArray, protocol.teammate_markers_topic(uav_id), latched)
        self.publishers = [self.belief_pub, self.plan_pub, self.teammates_pub, self.teammate_markers_pub]
        #: The belief and plan, if nobody heard their last periodic message, and what it showed.
        self._behind: tuple[list[Any], Agent, SearchCommand, Any] | None = None

    def show(self, agent: Agent, command: SearchCommand, stamp: Any) -> None:
        """The belief map, the plan and the teammates to whoever listens, every
        ``publish_every`` steps."""
        if not self.publish_every or command.step % self.publish_every:
            return
        behind = [pub for pub in (self.belief_pub, self.plan_pub) if not listened(pub)]
        self._behind = (behind, agent, command, stamp) if behind else None
        self._publish(agent, command, stamp, set(self.publishers) - set(behind))

    def flush(self) -> None:
        """At the mission's end: the belief and the plan, if they skipped their last periodic
        message (nobody listened then), go out now on their latched topics (the belief as it
        is at the end, the last periodic plan, that step's stamp), so that a viewer that comes
        later finds them (the teammate markers, 0.1 s to build at 64 UAVs, do not). With a
        listener throughout (a recorder), nothing is sent again."""
        if self._behind is not None:
            behind, agent, command, stamp = self._behind
            self._behind = None
            self._publish(agent, command, stamp, set(behind))

    def _publish(self, agent: Agent, command: SearchCommand, stamp: Any, to: set[Any]) -> None:
        if self.belief_pub in to:
            self.belief_pub.publish(conv.belief_to_msg(agent.belief, stamp))
        if self.plan_pub in to:
            self.plan_pub.publish(conv.plan_to_msg(command.plan, stamp))
        estimates = self.teammates_pub in to and listened(self.teammates_pub)
        markers = self.teammate_markers_pub in to and listened(self.teammate_markers_pub)
        if estimates or markers:
            views = agent.teammate_views()
            for view in views if estimates else ():
                self.teammates_pub.publish(conv.teammate_estimate_to_msg(view, self.uav_id, stamp))
            if markers:
                self.teammate_markers_pub.publish(conv.teammate_markers(views, self.uav_id, command.step, stamp))
