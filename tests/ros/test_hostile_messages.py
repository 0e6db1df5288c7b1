"""Hostile messages into every node, from a fuzzer: an honest message with one field (or one
nested element) replaced by anything its type carries on the wire (``hostile.mutate``).

For each of at least 1,000 messages per node: the node's callback never raises, and a
message it refuses (counted) leaves its state exactly as it was. Messages that happen to
stay valid may change the state: they are what an honest peer could have sent."""

from __future__ import annotations

import pytest
from hostile import assert_refusal_changes_nothing, damage, mutate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from ground_planner.ground_node import GroundNode
from uav_agent import conversions as agent_conv
from uav_agent.agent_node import AgentNode
from uav_coop.sim.mission import SearchObservation
from uav_coop.sim.radio import TeamReport
from uav_coop_msgs.msg import Command
from uav_coop_ros.node_tools import sim_time
from world_sim import conversions as world_conv
from world_sim.world_node import WorldNode

FUZZ = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def context(fuzz_context):
    return fuzz_context


def team_msg(sender: int, step: int, seq: int | None = None):
    sensed = (((sender + 3, 5), None), ((sender + 4, 5), None))
    report = TeamReport(
        sender, step if seq is None else seq, step, (sender + 3, 5), 2, sensed, (9, 9), ((4, 6), (5, 7))
    )
    return agent_conv.report_to_msg(report, sim_time(step, 1.0))


# --- a UAV -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def uav(context):
    node = AgentNode(
        node_name="fuzzed_uav1",
        context=context,
        parameter_overrides=[Parameter("uav_id", value=1), Parameter("scenario", value="default")],
    )
    first = world_conv.observation_to_msg(SearchObservation(1, 0, (49, 0), 3, None), sim_time(0, 1.0))
    node._on_observation(serialize_message(first))  # a UAV hears its observations as bytes
    assert node.proto.current_step == 0
    yield node
    node.destroy_node()


def uav_state(node: AgentNode):
    a = node.proto.agent
    return (
        node.proto.phase,
        repr(node.last_stamp),
        node.proto.current_step,
        node.proto.planned_step,
        len(node.proto.early),
        node.finished,
        a.belief.visited.tobytes(),
        tuple(a.belief.remaining_peaks),
        repr(sorted(a.team.items())),
        repr(sorted(a.reception.items())),
    )


@FUZZ
@given(data=st.data(), kind=st.sampled_from(["observation", "delivery", "delivery bytes"]))
def test_a_uav_survives_hostile_observations_and_deliveries_and_refusals_change_nothing(uav, data, kind):
    k = uav.proto.current_step
    if kind == "observation":
        cell = uav.proto.agent.team[1].cell
        honest = world_conv.observation_to_msg(SearchObservation(1, k + 1, cell, 3, None), sim_time(k + 1, 1.0))
        msg, callback = serialize_message(mutate(honest, data)), uav._on_observation
    else:  # a UAV hears radio_in as bytes (raw=True): read from them, or by rclpy if odd
        honest = world_conv.radio_delivery_to_msg(k, 1, [team_msg(0, k), team_msg(2, k)], sim_time(k, 1.0))
        if kind == "delivery":
            msg = serialize_message(mutate(honest, data))
        else:
            msg = damage(bytes(serialize_message(honest)), data)
        callback = uav._on_raw_delivery
    assert_refusal_changes_nothing(lambda: uav.refusals.total, lambda: uav_state(uav), lambda: callback(msg))


# --- the ground station -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def station(context):
    node = GroundNode(
        node_name="fuzzed_ground", context=context, parameter_overrides=[Parameter("scenario", value="relay")]
    )
    yield node
    node.destroy_node()


def station_state(node: GroundNode):
    assert node.proto is not None and node.proto.repeater is not None
    return (node.proto.last_step, repr(node.proto.repeater))  # a dataclass: its repr is its whole state


@FUZZ
@given(data=st.data())
def test_the_station_survives_hostile_uplinks_and_refusals_change_nothing(station, data):
    k = station.proto.last_step + 1
    honest = world_conv.radio_delivery_to_msg(k, 4, [team_msg(0, k), team_msg(3, k)], sim_time(k, 1.0))
    msg = mutate(honest, data)
    refused, before = station.refusals.total, station_state(station)
    station._on_delivery(bytes(serialize_message(msg)))  # the station hears radio_in as bytes
    if station.refusals.total > refused:
        after = station_state(station)
        # One bad report in an uplink is refused and the rest repeated: the step moves on.
        assert after == before or (after[0] == msg.step and len(msg.messages) > 0)


# --- the world ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def world(context):
    node = WorldNode(context=context, parameter_overrides=[Parameter("scenario", value="default")])
    node.mission.begin_step()  # step 0, waiting for the UAVs' radio messages
    yield node
    node.destroy_node()


def world_state(node: WorldNode):
    m = node.mission
    return (m.step, m.stage, sorted(m._radios), sorted(m._commands.items()), sorted(m.lost), m.world.step)


@FUZZ
@given(data=st.data(), kind=st.sampled_from(["radio", "radio bytes", "command"]), uav=st.integers(0, 3))
def test_the_world_survives_hostile_radio_and_commands_and_refusals_change_nothing(world, data, kind, uav):
    m = world.mission
    if kind == "radio":  # the world hears radio_out as serialized bytes (raw=True)
        msg = serialize_message(mutate(team_msg(uav, m.step, seq=0), data))
        callback = world._on_radio
    elif kind == "radio bytes":
        msg = damage(bytes(serialize_message(team_msg(uav, m.step, seq=0))), data)
        callback = world._on_radio
    else:
        msg = serialize_message(mutate(Command(step=m.step, uav_id=uav, wanted_heading_deg=90, phase=0), data))
        callback = world._on_command  # the world hears commands as bytes
    assert_refusal_changes_nothing(
        lambda: sum(m.refused.values()), lambda: world_state(world), lambda: callback(uav, msg)
    )
