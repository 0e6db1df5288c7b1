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
import yaml
from rclpy.parameter import Parameter
from test_nodes_inprocess import fly

from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.scenario import load_scenario, scenario_to_dict
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import run_ingress, run_mission
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    Heartbeat,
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


#: The results.json counts a forger adds (its refused messages); the rest must not change.
REFUSAL_KEYS = ("late_radio", "late_commands")


def refusals_apart(attacked: dict, honest: dict) -> tuple[dict, dict]:
    """The refusal counts taken out of both results (the attacked mission's, the honest one's),
    so that what is left of each can be compared whole."""
    return (
        {key: attacked["messages"].pop(key) for key in REFUSAL_KEYS},
        {key: honest["messages"].pop(key) for key in REFUSAL_KEYS},
    )


def fly_once_the_real_one_comes(ctx, world, others, answered, what, held, arrive, scenario):
    """Spin ``world`` and ``others`` (the impostor among them) until ``answered()``; the world
    must then keep waiting (and ``held()`` hold); the node ``arrive()`` makes joins and the
    mission flies to its end. Every node destroyed; returns ``(refusals, got, honest)``: the
    world's result and the core's mission on ``scenario``, each without its refusal counts."""
    from rclpy.executors import SingleThreadedExecutor
    from waiting import spin_until

    executor = SingleThreadedExecutor(context=ctx)
    nodes = [world, *others]
    for node in nodes:
        executor.add_node(node)
    try:
        spin_until(executor, answered, 60, what)
        world_keeps_waiting(executor, world, "the world waiting for the real node")
        held()
        nodes.append(arrive())
        executor.add_node(nodes[-1])
        spin_until(executor, lambda: world.done, 120, "the mission's end")
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
    got, honest = comparable(world.result.to_dict()), run_mission(load_scenario(scenario)).mission_dict()
    refused, _ = refusals_apart(got, honest)
    return refused, got, honest


def world_keeps_waiting(executor, world, what: str) -> None:
    """The world stays in its start-up wait for several probe periods, spun all along: the
    impostor's answers (no tag) are refused, never taken."""
    from waiting import stays_true

    from uav_coop.sim.nodes.world import Wait

    def waiting() -> bool:
        executor.spin_once(timeout_sec=0.05)
        return world.proto.wait is Wait.CONNECT

    stays_true(waiting, 12 * protocol.JOIN_PROBE_PERIOD_S, what)


class Attacker:
    """A node without the key that answers every MissionStatus with forgeries for that step.
    It is named like UAV 1 (anyone can take any name), and it writes the world's heartbeat
    topic too, numbered beyond anything the world will send."""

    def __init__(self, ctx, n: int, ground: bool) -> None:
        self.node = rclpy.create_node("uav1", context=ctx)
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
        self.heartbeat = p(Heartbeat, protocol.WORLD_ALIVE_TOPIC, qos_profile(protocol.WORLD_ALIVE))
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
        self.heartbeat.publish(Heartbeat(started_ns=2**63, sequence=k))
        self.sent += 9 * self.n + 4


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
    attacked, honest = comparable(result.to_dict()), core.mission_dict()
    refused, honest_refused = refusals_apart(attacked, honest)
    assert refused["late_radio"] > 0 and refused["late_commands"] > 0  # refused and counted
    assert honest_refused == dict.fromkeys(REFUSAL_KEYS, 0)
    assert attacked == honest  # the rest of the file, whole
    assert all(finished)


def test_a_foreign_or_replayed_heartbeat_keeps_no_node_flying(ros_context, key_file):
    """The world goes; a node named like it goes on writing its heartbeat topic: unsigned
    heartbeats numbered ever higher, and the world's own, captured and replayed. The UAV and
    the station leave all the same, within their grace (set short, as a user would), and
    count the forgeries as refused."""
    from rclpy.executors import SingleThreadedExecutor
    from waiting import spin_until

    from ground_planner.ground_node import GroundNode
    from uav_agent.agent_node import AgentNode
    from world_sim.world_node import WorldNode

    keyed = [Parameter("scenario", value="relay"), Parameter("key_file", value=key_file)]
    watch = [*keyed, Parameter("world_grace_s", value=0.5)]
    world = WorldNode(context=ros_context, parameter_overrides=keyed)
    uav = AgentNode(node_name="uav0", context=ros_context, parameter_overrides=[*watch, Parameter("uav_id", value=0)])
    ground = GroundNode(context=ros_context, parameter_overrides=watch)
    spoofer = rclpy.create_node("world_sim", context=ros_context)
    qos = qos_profile(protocol.WORLD_ALIVE)
    captured: list[Heartbeat] = []
    spoofer.create_subscription(Heartbeat, protocol.WORLD_ALIVE_TOPIC, captured.append, qos)
    forge = spoofer.create_publisher(Heartbeat, protocol.WORLD_ALIVE_TOPIC, qos)
    sent, replays = [0], []  # the world's own heartbeats, once it is gone

    def spoof() -> None:
        if not replays:
            return
        sent[0] += 1  # one a tick: the topic keeps only the newest sample (depth 1)
        if sent[0] % 2:
            forge.publish(Heartbeat(started_ns=2**63, sequence=sent[0]))  # no tag
        else:
            forge.publish(replays[sent[0] % len(replays)])  # the world's own, again

    spoofer.create_timer(0.05, spoof)
    executor = SingleThreadedExecutor(context=ros_context)
    watchers = (uav, ground)
    for node in (world, *watchers, spoofer):
        executor.add_node(node)
    try:
        heard = lambda: all(w.world_watch.liveness.newest for w in watchers) and len(captured) >= 2  # noqa: E731
        spin_until(executor, heard, 60, "the UAV and the station to hear their world, and the spoofer too")
        executor.remove_node(world)
        world.destroy_node()
        replays.extend(captured)  # not what the spoofer hears from then on: its own
        spin_until(executor, lambda: all(w.finished for w in watchers), 60, "the UAV and the station to leave")
        for w in watchers:
            assert w.world_watch.fired
            assert w.refusals.counts[(protocol.WORLD_ALIVE_TOPIC, "auth_tag")] > 0
            assert w.world_watch.liveness.stale > 0
        assert sent[0] > 0
    finally:
        for node in (*watchers, spoofer):
            executor.remove_node(node)
            node.destroy_node()


def test_a_second_node_with_the_key_for_a_flying_uav_leaves_and_the_first_stays(ros_context, key_file, tmp_path):
    """Two nodes holding the key for UAV 1: the newcomer hears UAV 1's authentic commands for
    steps it has not reached and leaves; UAV 1 flies on, and nobody is lost. The newcomer's
    twin grace is a minute (the parameter a user sets), so that a loaded machine cannot make
    it hear its twin too late; the others' is 0: they are past it from the start."""
    from rclpy.executors import SingleThreadedExecutor
    from waiting import spin_until

    from uav_agent.agent_node import AgentNode
    from world_sim.world_node import WorldNode

    doc = scenario_to_dict(load_scenario("default"))
    doc["k_max"] = 80  # paced, long enough for the second UAV 1 to come and go
    ref = tmp_path / "paced.yaml"
    ref.write_text(yaml.safe_dump(doc))
    keyed = [Parameter("scenario", value=str(ref)), Parameter("key_file", value=key_file)]
    paced = [Parameter("pace_s", value=0.1), Parameter("step_deadline_s", value=60.0)]
    world = WorldNode(context=ros_context, parameter_overrides=[*keyed, *paced])

    def uav(i: int, grace: float) -> AgentNode:
        params = [*keyed, Parameter("uav_id", value=i), Parameter("twin_grace_s", value=grace)]
        return AgentNode(node_name=f"uav{i}", context=ros_context, parameter_overrides=params)

    team = [uav(i, 0.0) for i in range(4)]
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (world, *team):
        executor.add_node(node)
    twin = None
    try:
        spin_until(executor, lambda: world.mission.step >= 3, 60, "the team to fly three steps")
        twin = uav(1, 60.0)
        executor.add_node(twin)
        spin_until(executor, lambda: twin.finished, 30, "the second UAV 1 to leave")
        assert twin.twins.proven and not world.done
        assert not any(a.finished for a in team)  # the first UAV 1 stays, and the rest
        executor.remove_node(twin)
        twin.destroy_node()
        twin = None
        spin_until(executor, lambda: world.done, 120, "the mission's end")
        assert world.result is not None and world.result.messages["lost_uavs"] == []
    finally:
        for node in (world, *team, *([twin] if twin is not None else [])):
            executor.remove_node(node)
            node.destroy_node()


def test_one_key_file_for_two_teams_still_refuses_the_other_teams_messages(ros_context, key_file):
    """Red's authentic report, replayed on blue's topic (both teams given one key file), is
    refused and counted by blue's world; blue's own is taken."""

    from uav_coop_ros.auth import Keyring, read_key_file, uav_role
    from world_sim.world_node import WorldNode

    world = WorldNode(
        context=ros_context,
        namespace="blue",
        parameter_overrides=[Parameter("scenario", value="default"), Parameter("key_file", value=key_file)],
    )
    try:
        world._apply(world.proto.connect(0.0, range(world.n), True))  # step 0 begins
        secret = read_key_file(key_file)
        report = agent_conv.report_to_msg(TeamReport(0, 0, 0, (0, 0), 1, (((0, 0), None),)), sim_time(0, 1.0))
        world._on_radio(0, Keyring(secret, "/red").sign_bytes(report, uav_role(0)))
        assert world.mission.refused[("radio", "not authenticated")] == 1
        world._on_radio(0, Keyring(secret, "/blue").sign_bytes(report, uav_role(0)))
        assert world.mission.refused.total() == 1  # blue's own: taken
    finally:
        world.destroy_node()


def test_a_node_named_like_a_missing_uav_with_its_endpoints_does_not_start_the_mission(ros_context, key_file):
    """An impostor named uav1 reads and writes UAV 1's topics before UAV 1 is up: by name and
    graph it looks like UAV 1, but it cannot answer the world's probe with UAV 1's tag, so
    the world waits. Once the real UAV 1 comes, the mission is the core's, whole."""

    from uav_agent.agent_node import AgentNode
    from world_sim.world_node import WorldNode

    keyed = [Parameter("scenario", value="default"), Parameter("key_file", value=key_file)]
    world = WorldNode(context=ros_context, parameter_overrides=[*keyed, Parameter("step_deadline_s", value=60.0)])

    def uav(i: int) -> AgentNode:
        return AgentNode(
            node_name=f"uav{i}", context=ros_context, parameter_overrides=[*keyed, Parameter("uav_id", value=i)]
        )

    impostor = rclpy.create_node("uav1", context=ros_context)
    lock = qos_profile(protocol.LOCKSTEP)
    impostor.create_subscription(Observation, protocol.observation_topic(1), lambda m: None, lock)
    impostor.create_subscription(RadioDelivery, protocol.radio_in_topic(1), lambda m: None, lock)
    forged = impostor.create_publisher(Command, protocol.command_topic(1), lock)
    impostor.create_publisher(
        type(agent_conv.report_to_msg(Attacker._report(1, 0), sim_time(0, 1.0))), protocol.radio_out_topic(1), lock
    )
    impostor.create_timer(0.1, lambda: forged.publish(Command(step=0, uav_id=1, phase=protocol.PHASE_JOIN)))

    def held() -> None:
        assert 1 not in world.join.uavs and world.mission.refused[("command", "not authenticated")] > 0

    refused, got, honest = fly_once_the_real_one_comes(
        ros_context,
        world,
        [*(uav(i) for i in (0, 2, 3)), impostor],
        lambda: world.join.uavs == {0, 2, 3},
        "UAVs 0, 2 and 3 to answer the world's probe",
        held,
        lambda: uav(1),
        "default",
    )
    assert refused["late_commands"] > 0  # the impostor's answers, refused and counted
    assert got == honest


def test_a_node_named_like_the_missing_station_does_not_start_the_mission(ros_context, key_file):
    """The same for the station: an impostor named ground with its endpoints and forged
    answers keeps the world waiting until the real station answers its probe."""

    from ground_planner.ground_node import GroundNode
    from uav_agent.agent_node import AgentNode
    from world_sim.world_node import WorldNode

    keyed = [Parameter("scenario", value="relay"), Parameter("key_file", value=key_file)]
    world = WorldNode(context=ros_context, parameter_overrides=[*keyed, Parameter("step_deadline_s", value=60.0)])
    team = [
        AgentNode(node_name=f"uav{i}", context=ros_context, parameter_overrides=[*keyed, Parameter("uav_id", value=i)])
        for i in range(world.n)
    ]
    impostor = rclpy.create_node("ground", context=ros_context)
    lock = qos_profile(protocol.LOCKSTEP)
    impostor.create_subscription(RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, lambda m: None, lock)
    forged = impostor.create_publisher(GroundReport, protocol.GROUND_RADIO_OUT_TOPIC, lock)
    impostor.create_timer(0.1, lambda: forged.publish(GroundReport(sender=world.n, phase=protocol.PHASE_JOIN)))

    def held() -> None:
        assert not world.join.station

    refused, got, honest = fly_once_the_real_one_comes(
        ros_context,
        world,
        [*team, impostor],
        lambda: world.join.uavs == set(range(world.n)),
        "every UAV to answer the probe",
        held,
        lambda: GroundNode(context=ros_context, parameter_overrides=keyed),
        "relay",
    )
    assert refused["late_radio"] > 0  # the impostor's answers, refused and counted
    assert got == honest
