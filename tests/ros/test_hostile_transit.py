"""Hostile messages into every node in the transit (ingress) phase, and into the station's
and world's other inputs, from the same fuzzer as ``test_hostile_messages``: an honest
message with one field (or one nested element) replaced by anything its type carries.

For at least 1,000 messages per node: the callback never raises, and a message the node
refuses (counted) leaves its state exactly as it was."""

from __future__ import annotations

import pytest
from hostile import assert_refusal_changes_nothing, mutate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from ground_planner import conversions as ground_conv
from ground_planner.ground_node import GroundNode
from uav_agent import conversions as agent_conv
from uav_agent.agent_node import AgentNode
from uav_coop.planning.dubins import Pose
from uav_coop.scenario import load_scenario
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.mission import Mission
from uav_coop.sim.radio import Threat, TransitReport
from uav_coop_msgs.msg import Command, MissionStatus, Observation
from uav_coop_ros.node_tools import sim_time
from world_sim import conversions as world_conv
from world_sim.world_node import WorldNode

FUZZ = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def context(fuzz_context):
    return fuzz_context


@pytest.fixture(scope="module")
def ingress():
    """The ingress scenario, its offline Pareto plan and the world's step-1 observations."""
    scenario = load_scenario("ingress")
    mission = Mission(scenario)
    start = mission.begin_step()
    assert mission.offline is not None and start.phase == "transit"
    return scenario, mission.offline, {obs.uav: obs for obs in start.observations}


def transit_radio(sender: int, step: int, threat: bool = False):
    pose = Pose(10.0 + sender, 12.0, 0.5)
    report = TransitReport(sender, step, pose, False, Threat((20.0, 20.0), 0.5, 3.0) if threat else None)
    return agent_conv.transit_report_to_msg(report, sim_time(step, 1.0))


# --- a UAV in the transit ------------------------------------------------------------------------


def new_transit_uav(context, plan_msg=None) -> AgentNode:
    node = AgentNode(
        node_name="fuzzed_transit_uav1",
        context=context,
        parameter_overrides=[Parameter("uav_id", value=1), Parameter("scenario", value="ingress")],
    )
    if plan_msg is not None:
        node._on_reference_plan(plan_msg)
        assert node.proto.transit_agent is not None
    return node


@pytest.fixture(scope="module")
def transit_uav(context, ingress):
    _, offline, observations = ingress
    node = new_transit_uav(context, ground_conv.reference_plan_to_msg(offline, 0, sim_time(0, 1.0)))
    node._on_observation(serialize_message(world_conv.observation_to_msg(observations[1], sim_time(1, 1.0))))
    assert node.proto.current_step == 1
    yield node
    node.destroy_node()


def transit_uav_state(node: AgentNode):
    a = node.proto.transit_agent
    assert a is not None
    f = a.flyer
    return (
        node.proto.phase,
        repr(node.last_stamp),
        node.proto.current_step,
        node.proto.planned_step,
        len(node.proto.early),
        node.finished,
        repr((f.pose, f.arrived, f.reference.points.tobytes())),
        repr((a.heard, a.threat, a.revision, a.adopted, a.step, a.knows.tobytes())),
    )


@FUZZ
@given(data=st.data(), kind=st.sampled_from(["observation", "delivery"]))
def test_a_transit_uav_survives_hostile_observations_and_deliveries(transit_uav, ingress, data, kind):
    _, offline, observations = ingress
    node = transit_uav
    k = node.proto.current_step
    if kind == "observation":
        honest_obs = observations[1]
        honest = world_conv.observation_to_msg(
            type(honest_obs)(1, k + 1, honest_obs.pose, False, None), sim_time(k + 1, 1.0)
        )

        def callback(observation):  # a UAV hears its observations as bytes
            node._on_observation(serialize_message(observation))

    else:
        news = agent_conv.plan_update_to_packet(
            agent_conv.plan_update_from_msg(
                ground_conv.reference_plan_to_msg(
                    offline, 1, sim_time(k, 1.0), threats=[Threat((30.0, 30.0), 0.2, 2.0)]
                ),
                node.bounds,
            ),
            1.0,
        )
        honest = world_conv.radio_delivery_to_msg(
            k, 1, [transit_radio(0, k), transit_radio(2, k, threat=True)], sim_time(k, 1.0), Observation.PHASE_TRANSIT
        )
        honest.ground_reports = [ground_conv.transit_ground_report_to_msg(4, k, k, (5, 5), news, sim_time(k, 1.0))]

        def callback(delivery):  # a UAV hears radio_in as bytes
            node._on_raw_delivery(serialize_message(delivery))

    msg = mutate(honest, data)
    assert_refusal_changes_nothing(lambda: node.refusals.total, lambda: transit_uav_state(node), lambda: callback(msg))


@pytest.fixture(scope="module")
def unplanned_uav(context):
    """A transit UAV before take-off, waiting for its reference plan (a holder: a plan it takes
    is replaced by a fresh node, so every example meets a UAV that has none)."""
    holder = [new_transit_uav(context)]
    yield holder
    holder[0].destroy_node()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_uav_before_take_off_survives_hostile_reference_plans(unplanned_uav, context, ingress, data):
    _, offline, _ = ingress
    node = unplanned_uav[0]
    msg = mutate(ground_conv.reference_plan_to_msg(offline, 0, sim_time(0, 1.0)), data)
    refused = node.refusals.total
    node._on_reference_plan(msg)
    if node.refusals.total > refused:
        assert node.proto.transit_agent is None and node.proto.current_step == -1
    elif node.proto.transit_agent is not None:  # a plan as good as the station's: it flies it
        assert node.proto.transit_agent.flyer.reference.points.size > 0
        node.destroy_node()
        unplanned_uav[0] = new_transit_uav(context)


# --- the station in the transit, and its mission status -----------------------------------------


@pytest.fixture(scope="module")
def transit_station(context):
    node = GroundNode(
        node_name="fuzzed_transit_ground", context=context, parameter_overrides=[Parameter("scenario", value="ingress")]
    )
    assert node.proto is not None and node.proto.planner is not None
    yield node
    node.destroy_node()


def transit_station_state(node: GroundNode):
    assert node.proto is not None and node.proto.planner is not None
    s = node.proto.planner
    return (node.proto.phase, node.proto.last_step, node.finished, repr(sorted(s.heard.items())), repr(s.plan))


@FUZZ
@given(data=st.data(), kind=st.sampled_from(["uplink", "uplink", "uplink", "status"]))
def test_the_transit_station_survives_hostile_uplinks_and_statuses(transit_station, data, kind):
    node = transit_station
    k = node.proto.last_step + 1
    if kind == "uplink":
        honest = world_conv.radio_delivery_to_msg(
            k, 4, [transit_radio(0, k), transit_radio(3, k)], sim_time(k, 1.0), Observation.PHASE_TRANSIT
        )
        callback = node._on_delivery
    else:
        honest = MissionStatus(step=k, state=MissionStatus.STATE_RUNNING)
        callback = node._on_status
    msg = mutate(honest, data)
    refused, before = node.refusals.total, transit_station_state(node)
    callback(bytes(serialize_message(msg)) if kind == "uplink" else msg)  # radio_in comes as bytes
    if node.refusals.total > refused:
        after = transit_station_state(node)
        # One bad report in an uplink is refused and the rest heard: the step moves on.
        assert after == before or (kind == "uplink" and after[1] == msg.step and len(msg.transit_reports) > 0)
    if node.finished:  # a status it believed (DONE without a key): start it again
        node.finished = False


# --- the world in the transit, and a world's ground-station radio -------------------------------


@pytest.fixture(scope="module")
def transit_world(context):
    node = WorldNode(context=context, parameter_overrides=[Parameter("scenario", value="ingress")])
    node.mission.begin_step()  # transit step 1, waiting for the UAVs' radio messages
    yield node
    node.destroy_node()


@pytest.fixture(scope="module")
def relay_world(context):
    node = WorldNode(context=context, parameter_overrides=[Parameter("scenario", value="relay")])
    node.mission.begin_step()  # search step 0, waiting for the UAVs' and the station's radio
    yield node
    node.destroy_node()


def world_state(node: WorldNode):
    m = node.mission
    return (m.phase, m.step, m.stage, sorted(m._radios), sorted(m._ground), sorted(m._commands.items()), sorted(m.lost))


@FUZZ
@given(
    data=st.data(), kind=st.sampled_from(["transit radio", "transit command", "ground radio"]), uav=st.integers(0, 3)
)
def test_the_world_survives_hostile_transit_radio_commands_and_ground_reports(
    transit_world, relay_world, data, kind, uav
):
    if kind == "ground radio":
        world = relay_world
        k = world.mission.step
        scenario = world.scenario
        assert scenario.ground is not None
        station = GroundStation(world.mission.ground_id, scenario.ground.cell, world.n, scenario.ground.repeat)
        honest = ground_conv.ground_report_to_msg(station.transmit(k), sim_time(k, 1.0))
        msg = mutate(honest, data)
        call = lambda: world._on_ground_radio(msg)  # noqa: E731
    else:
        world = transit_world
        k = world.mission.step
        if kind == "transit radio":
            msg = mutate(transit_radio(uav, k), data)
            call = lambda: world._on_transit_radio(uav, msg)  # noqa: E731
        else:
            msg = mutate(Command(step=k, uav_id=uav, turn_rad=0.1, phase=Observation.PHASE_TRANSIT), data)
            call = lambda: world._on_command(uav, serialize_message(msg))  # noqa: E731  (as bytes)
    m = world.mission
    assert_refusal_changes_nothing(
        lambda: sum(m.refused.values()) + world.refusals.total, lambda: world_state(world), call
    )
