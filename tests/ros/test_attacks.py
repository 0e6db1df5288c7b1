"""The attacks of the trust issue, each against the unattacked mission: an attacker on the
domain, without the mission's key, publishes forged messages on every lock-step and latched
topic at every step. With the key the mission must come out exactly as without the attacker
(results.json compared whole but for timing), and the world must have counted the refusals.

In process, on a private context, with the nodes the scripts start (world, UAVs, station)."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pytest
import rclpy
from rclpy.parameter import Parameter
from test_nodes_inprocess import fly

from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.scenario import load_scenario
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import run_ingress, run_mission
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    MissionStatus,
    Observation,
    RadioDelivery,
    ReferencePlan,
    Threat,
    TransitReport,
)
from uav_coop_ros.auth import new_key_file
from uav_coop_ros.node_tools import qos_profile, sim_time


@pytest.fixture
def ros_context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture(scope="module")
def key_file():
    with tempfile.TemporaryDirectory() as tmp:
        yield str(new_key_file(Path(tmp) / "mission.key"))


class Attacker:
    """A node without the key that answers every MissionStatus with forgeries for that step."""

    def __init__(self, ctx, n: int, ground: bool) -> None:
        self.node = rclpy.create_node("attacker", context=ctx)
        self.n = n
        lock = qos_profile(protocol.LOCKSTEP)
        latched = qos_profile(protocol.LATCHED)
        p = self.node.create_publisher
        self.commands = [p(Command, protocol.command_topic(i), lock) for i in range(n)]
        self.radio = [
            p(type(agent_conv.report_to_msg(self._report(0, 0), sim_time(0, 1.0))), protocol.radio_out_topic(i), lock)
            for i in range(n)
        ]
        self.transit = [p(TransitReport, protocol.transit_out_topic(i), lock) for i in range(n)]
        self.observations = [p(Observation, protocol.observation_topic(i), lock) for i in range(n)]
        self.deliveries = [p(RadioDelivery, protocol.radio_in_topic(i), lock) for i in range(n)]
        self.ground_out = p(GroundReport, protocol.GROUND_RADIO_OUT_TOPIC, lock)
        self.ground_in = p(RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, lock)
        self.status = p(MissionStatus, protocol.MISSION_STATUS_TOPIC, latched)
        self.plan = p(ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, latched)
        self.node.create_subscription(MissionStatus, protocol.MISSION_STATUS_TOPIC, self._on_status, latched)
        self.sent = 0
        self._last = -1
        # A forged latched plan and a forged "mission over" before anything starts.
        self.plan.publish(ReferencePlan(revision=0, uav_ids=[0]))
        self.status.publish(MissionStatus(step=0, state=MissionStatus.STATE_DONE))

    @staticmethod
    def _report(sender: int, step: int) -> TeamReport:
        # A fake target reading at every peak centre: the team would flatten its prior.
        sensed = (((39, 39), 0), ((5, 45), 1), ((49, 5), 2))
        return TeamReport(sender, step, step, (10, 10), 0, sensed, (20, 20), ((11, 11),))

    def _on_status(self, msg: MissionStatus) -> None:
        k = int(msg.step)
        if k == self._last:
            return
        self._last = k
        stamp = sim_time(k, 1.0)
        for i in range(self.n):
            other = (i + 1) % self.n
            self.commands[i].publish(Command(step=k, uav_id=other, wanted_heading_deg=180, phase=msg.phase))
            self.radio[i].publish(agent_conv.report_to_msg(self._report(other, k), stamp))
            self.transit[i].publish(TransitReport(sender=i, step=k, x=math.nan, y=1e300, threat=[Threat(radius=1.0)]))
            self.observations[i].publish(Observation(step=k + 1, uav_id=i, cell_x=1, cell_y=1, mission_over=True))
            self.observations[i].publish(Observation(step=10**9, uav_id=i, cell_x=1, cell_y=1))
            fake = agent_conv.report_to_msg(self._report(other, k), stamp)
            self.deliveries[i].publish(RadioDelivery(step=k, receiver=i, messages=[fake], phase=msg.phase))
        self.ground_out.publish(GroundReport(sender=self.n, step=k + 1, seq=k + 1, cell_x=500, cell_y=1))
        self.ground_in.publish(RadioDelivery(step=k, receiver=self.n, phase=msg.phase))
        self.status.publish(MissionStatus(step=k, state=MissionStatus.STATE_DONE))
        self.sent += 9 * self.n + 3


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "ground"), [("default", False), ("relay", True), ("ingress", True)])
def test_forged_messages_on_every_topic_change_nothing(ros_context, key_file, scenario, ground):
    n = len(load_scenario(scenario).public.vehicles)
    attacker = Attacker(ros_context, n, ground)
    keyed = [Parameter("key_file", value=key_file)]
    try:
        result, finished = fly(
            ros_context,
            scenario,
            n,
            world_params=keyed,
            agent_params=keyed,
            ground=ground,
            ground_params=keyed,
            extra_nodes=[attacker.node],
        )
    finally:
        # Its lock-step publishers keep a history for late joiners: gone with the node, not
        # with the context, so that no later test on this domain hears them.
        attacker.node.destroy_node()
    base = load_scenario(scenario)
    core = run_ingress(base) if base.transit is not None else run_mission(base)
    assert attacker.sent > 0
    attacked = comparable(result.to_dict())
    refused = {key: attacked["messages"].pop(key) for key in ("late_radio", "late_commands")}
    honest = core.mission_dict()
    assert refused["late_radio"] > 0 and refused["late_commands"] > 0  # refused and counted
    for key in refused:
        assert honest["messages"].pop(key) == 0
    assert attacked == honest  # the rest of the file, whole
    assert all(finished)
