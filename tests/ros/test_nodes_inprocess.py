"""The world and UAV nodes in one process: private context, one executor, poll to a deadline."""

from dataclasses import replace

import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from waiting import spin_until

from ground_planner.ground_node import GroundNode
from uav_agent import conversions as agent_conv
from uav_agent.agent_node import AgentNode
from uav_coop import protocol
from uav_coop.comms.channels import CommsSpec, DelaySpec, GilbertElliottSpec, PathLossSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.model import GroundSpec
from uav_coop.scenario import load_scenario, parse_scenario, scenario_to_dict
from uav_coop.search.planners import VehicleState
from uav_coop.sim.mission import Mission, SearchObservation
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.runner import LocalTeam, run_mission
from uav_coop.sim.runner import fly as fly_in_process
from uav_coop_msgs.msg import Command, Observation, RadioDelivery, TeamMessage
from uav_coop_ros.node_tools import qos_profile, sim_time
from world_sim import conversions as world_conv
from world_sim.world_node import WorldNode


@pytest.fixture
def ros_context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def fly(
    ctx,
    scenario_ref,
    n,
    world_params=(),
    agent_params=(),
    deadline_s=120.0,
    ground=False,
    ground_params=(),
    extra_nodes=(),
):
    world = WorldNode(
        context=ctx,
        parameter_overrides=[
            Parameter("scenario", value=scenario_ref),
            Parameter("startup_timeout_s", value=30.0),
            # An answer later than its deadline is left out, and the mission is another
            # one: on a loaded machine (CI starved every node of one of these past a 3 s
            # lease) the production 2 s would break parity. No test here waits on a live
            # UAV that stays silent, so a long deadline costs nothing.
            Parameter("step_deadline_s", value=60.0),
            *world_params,
        ],
    )
    agents = [
        AgentNode(
            node_name=f"uav{i}",
            context=ctx,
            parameter_overrides=[
                Parameter("uav_id", value=i),
                Parameter("scenario", value=scenario_ref),
                *agent_params,
            ],
        )
        for i in range(n)
    ]
    if ground:
        agents.append(
            GroundNode(context=ctx, parameter_overrides=[Parameter("scenario", value=scenario_ref), *ground_params])
        )
    executor = SingleThreadedExecutor(context=ctx)
    for node in (world, *agents, *extra_nodes):
        executor.add_node(node)
    spin_until(executor, lambda: world.done, deadline_s, "the mission's end")
    # The agents (and the station) take their last message: each one sees the end.
    spin_until(executor, lambda: all(a.finished for a in agents), 10.0, "every agent to see the mission's end")
    finished = [a.finished for a in agents]
    for node in extra_nodes:
        executor.remove_node(node)
    for node in (world, *agents):
        executor.remove_node(node)
        node.destroy_node()
    return world.result, finished


def core_mission(scenario, lost=(), station_lost=False, planner=None, teammates=None):
    """The same mission in process through the same engine, with ``lost`` UAVs (and the
    station) out from the start, as the world marks what never connects."""
    mission = Mission(
        load_scenario(scenario) if isinstance(scenario, str) else scenario,
        planner=planner,
        teammates=None if teammates is None else teammates.policy,
    )
    for uav in lost:
        mission.mark_lost(uav)
    if station_lost:
        mission.mark_station_lost()
    fly_in_process(mission, LocalTeam(mission, teammates=teammates))
    return mission.result()


def assert_same(ros, core):
    """Whole results, but for the documented timing keys."""
    a, b = ros.mission_dict(), core.mission_dict()
    for key in sorted(set(a) | set(b)):
        assert a.get(key) == b.get(key), key
    assert a == b


def write(tmp_path, scenario):
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
    return str(path)


def test_default_mission_equals_the_in_process_core(ros_context):
    result, finished = fly(ros_context, "default", 4)
    assert result.all_found
    assert_same(result, run_mission(load_scenario("default")))
    assert all(finished)  # every UAV saw the end of the mission


@pytest.mark.parametrize(
    "comms",
    [
        CommsSpec(range=15.0, loss=0.3),
        CommsSpec(path_loss=PathLossSpec(), delay=DelaySpec(1, 3), bandwidth_bytes_per_step=140),
    ],
    ids=["disk+bernoulli", "pathloss+delay+bandwidth"],
)
def test_lossy_range_limited_mission_matches_the_core_link_for_link(ros_context, tmp_path, comms):
    scenario = replace(load_scenario("default"), comms=comms, seed=3)
    result, _ = fly(ros_context, write(tmp_path, scenario), 4)
    assert_same(result, run_mission(scenario))
    totals = result.messages["totals"]
    assert totals["dropped_loss"] > 0
    assert totals["dropped_range"] > 0 or totals["dropped_bandwidth"] > 0


@pytest.mark.parametrize("planner", ["ppp", "horizon"])
def test_planner_parameter_is_used(ros_context, planner):
    result, _ = fly(
        ros_context,
        "default",
        4,
        world_params=[Parameter("planner", value=planner)],
        agent_params=[Parameter("planner", value=planner)],
    )
    assert result.planner == planner
    assert_same(result, run_mission(load_scenario("default"), planner))


def test_the_guarded_planner_flies_the_same_in_the_nodes(ros_context, tmp_path):
    """With slack (k_max 1.5x ES's), each UAV node's guard lets horizon's search through as
    the core's does: the same whole results."""
    default = load_scenario("default")
    scenario = replace(default, public=replace(default.public, k_max=940), planner="guarded")
    result, _ = fly(ros_context, write(tmp_path, scenario), 4)
    assert result.planner == "guarded"
    assert_same(result, run_mission(scenario))
    assert result.steps < 100  # it searched (ES's sweep takes 360 steps here)


def test_a_silent_uav_is_marked_lost_and_the_mission_goes_on(ros_context, tmp_path):
    doc = scenario_to_dict(load_scenario("default"))
    doc["k_max"] = 40
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(doc))
    # Only UAVs 0..2 run: UAV 3 never connects, so the world goes on without it.
    result, _ = fly(
        ros_context,
        str(path),
        3,
        # UAV 3 is lost at the start-up deadline; the live ones need no short step deadline.
        world_params=[Parameter("startup_timeout_s", value=2.0)],
    )
    assert result.messages["lost_uavs"] == [3]
    assert result.steps <= 40
    stuck = result.trajectories[3]
    assert all(p == stuck[0] for p in stuck)  # a lost UAV neither moves nor senses
    assert_same(result, core_mission(str(path), lost=[3]))


def test_bad_parameters_are_refused_with_a_message(ros_context):
    with pytest.raises(ValueError, match="uav_id 7 is not in the scenario's team of 4"):
        AgentNode(context=ros_context, parameter_overrides=[Parameter("uav_id", value=7)])
    with pytest.raises(ValueError, match="planner_options: not JSON"):
        AgentNode(context=ros_context, parameter_overrides=[Parameter("planner_options", value="{oops")])
    with pytest.raises(rclpy.exceptions.ParameterException):
        WorldNode(context=ros_context, parameter_overrides=[Parameter("max_missed", value=0)])
    # one name per concept: an old name is refused naming the new one, never silently ignored
    with pytest.raises(ValueError, match="parameter algorithm: renamed planner"):
        WorldNode(context=ros_context, parameter_overrides=[Parameter("algorithm", value="ppp")])
    with pytest.raises(ValueError, match="parameter teammate_policy: renamed teammates"):
        AgentNode(context=ros_context, parameter_overrides=[Parameter("teammate_policy", value="olfo")])


def test_agent_holds_an_early_delivery_until_its_observation_and_answers_once(ros_context):
    """The world's topics are not ordered against each other: a RadioDelivery may be taken
    before the Observation of its step. The agent must keep it, apply it after observing,
    answer exactly one Command for the step. A delivery with a malformed message in it is not
    the world's (the world relays only messages it has checked): it is refused whole, and the
    world's own delivery is still taken."""
    scenario = load_scenario("default")
    agent = AgentNode(node_name="uav0", context=ros_context, parameter_overrides=[Parameter("uav_id", value=0)])
    driver = rclpy.create_node("world_sim", context=ros_context)  # the UAV waits for the world's readers
    qos = qos_profile(protocol.LOCKSTEP)
    obs_pub = driver.create_publisher(Observation, protocol.observation_topic(0), qos)
    delivery_pub = driver.create_publisher(RadioDelivery, protocol.radio_in_topic(0), qos)
    commands: list[Command] = []
    driver.create_subscription(Command, protocol.command_topic(0), commands.append, qos)
    # A world hears each writer of the UAV: only then does the UAV subscribe (VOLATILE topics).
    driver.create_subscription(TeamMessage, protocol.radio_out_topic(0), lambda _m: None, qos)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(agent)
    executor.add_node(driver)

    try:
        spin_until(
            executor,
            lambda: obs_pub.get_subscription_count() and delivery_pub.get_subscription_count(),
            20,
            "discovery",
        )
        stamp = sim_time(0, 1.0)
        teammate = TeamReport(sender=1, seq=0, step=0, cell=(20, 30), heading=2, sensed=(((20, 30), None),))
        good = agent_conv.report_to_msg(teammate, stamp)
        bad = TeamMessage(sender=2, step=0, cell_x=0, cell_y=4)  # cell (0, 4) is not 1-based
        delivery_pub.publish(world_conv.radio_delivery_to_msg(0, 0, [good, bad], stamp))
        delivery_pub.publish(world_conv.radio_delivery_to_msg(0, 0, [good], stamp))
        # The forged one is refused at once (any malformed part: not the world's), the other kept.
        spin_until(executor, lambda: len(agent.proto.early) == 1, 20, "the early delivery to be kept")
        assert agent.refusals.total == 1
        assert commands == []  # nothing to answer before the observation
        spec = scenario.public.vehicles[0]
        me = VehicleState(0, spec.start, spec.heading)
        obs_pub.publish(world_conv.observation_to_msg(SearchObservation(0, 0, me.cell, me.heading, None), stamp))
        spin_until(executor, lambda: commands, 20, "a command for step 0")
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
        assert [c.step for c in commands] == [0]
        assert agent.refusals.total == 1  # the forged delivery, once
        assert agent.proto.agent.team[1].cell == (20, 30)  # the good message was applied
        assert agent.proto.agent.belief.visited[20, 30]
        assert agent.proto.agent.reception[2].received == 0  # nothing of the forged delivery was
        delivery_pub.publish(world_conv.radio_delivery_to_msg(0, 0, [], stamp))  # a repeat of step 0
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
        assert [c.step for c in commands] == [0]  # planned once per step
    finally:
        for node in (agent, driver):
            executor.remove_node(node)
            node.destroy_node()


def test_olfo_agents_fly_the_core_olfo_mission(ros_context, tmp_path):
    bursty = GilbertElliottSpec(p_good_to_bad=0.2, p_bad_to_good=0.2, loss_good=0.0, loss_bad=1.0)
    scenario = replace(
        load_scenario("default"), comms=CommsSpec(range=15.0, gilbert_elliott=bursty), seed=4, resend_window=12
    )
    olfo_param = Parameter("teammates", value="olfo")
    recorded = Parameter("teammates", value="olfo")
    result, _ = fly(ros_context, write(tmp_path, scenario), 4, world_params=[recorded], agent_params=[olfo_param])
    assert result.teammates == "olfo"
    olfo = run_mission(scenario, teammates=TeammateModel("olfo"))
    naive = run_mission(scenario)
    assert_same(result, olfo)
    assert olfo.trajectories != naive.trajectories  # the policy made a difference here


def test_ground_station_node_repeats_like_the_core_station(ros_context, tmp_path):
    """World, ground station and UAV nodes: the same mission as the core, message for
    message, with delayed, lossy ground links (so repeats arrive late and out of order)."""
    bursty = GilbertElliottSpec(p_good_to_bad=0.2, p_bad_to_good=0.3, loss_good=0.0, loss_bad=1.0)
    station = GroundSpec((24, 24), CommsSpec(range=36.0, gilbert_elliott=bursty, delay=DelaySpec(0, 2)))
    scenario = replace(load_scenario("lossy"), ground=station, resend_window=3, seed=5)
    result, finished = fly(ros_context, write(tmp_path, scenario), 4, ground=True)
    assert all(finished)  # the UAVs and the station saw the end
    assert_same(result, run_mission(scenario))
    ground = result.messages["ground"]
    assert not ground["lost"]
    assert ground["repeated"] > 0 and result.messages["totals"]["dropped_loss"] > 0


def test_a_missing_ground_station_is_marked_lost_and_the_mission_goes_on(ros_context, tmp_path):
    scenario = replace(load_scenario("default"), ground=GroundSpec((24, 24)))
    result, _ = fly(ros_context, write(tmp_path, scenario), 4, world_params=[Parameter("startup_timeout_s", value=2.0)])
    assert result.all_found and result.messages["ground"]["lost"]
    assert result.messages["ground"]["transmissions"] == 0
    # the UAVs' reports to it count as dropped, receiver lost
    assert result.messages["totals"]["dropped_receiver_lost"] > 0
    assert_same(result, core_mission(scenario, station_lost=True))


def test_ground_node_publishes_the_transit_reference_plan_latched(ros_context):
    from nav_msgs.msg import Path as PathMsg

    from uav_coop.sim.transit.planning import offline_plan
    from uav_coop_msgs.msg import ParetoFront, ReferencePlan

    ground = GroundNode(context=ros_context, parameter_overrides=[Parameter("scenario", value="transit")])
    # a late joiner: created after the plan was published
    viewer = rclpy.create_node("viewer", context=ros_context)
    got = {}
    latched = qos_profile(protocol.LATCHED)
    viewer.create_subscription(ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, lambda m: got.update(plan=m), latched)
    viewer.create_subscription(PathMsg, protocol.reference_path_topic(2), lambda m: got.update(path=m), latched)
    viewer.create_subscription(ParetoFront, protocol.PARETO_FRONT_TOPIC, lambda m: got.update(front=m), latched)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (ground, viewer):
        executor.add_node(node)
    try:
        spin_until(executor, lambda: len(got) == 3, 20, "the latched plan, path and front at a late subscriber")
    finally:
        for node in (ground, viewer):
            executor.remove_node(node)
            node.destroy_node()
    assert set(got) == {"plan", "path", "front"}
    from uav_coop.planning.pareto import dominates
    from uav_coop.sim.transit.planning import pareto_set

    front, solved = pareto_set(load_scenario("transit"), 8)
    objectives = [list(s.objectives) for s in got["front"].solutions]
    assert got["front"].sweep_size == solved == 8 and len(objectives) == len(front)
    for sent, solution in zip(objectives, front, strict=True):
        assert sent == pytest.approx(list(solution.objectives))
    assert not any(dominates(a, b) for a in objectives for b in objectives)
    core = offline_plan(load_scenario("transit"))
    assert got["plan"].revision == 0 and list(got["plan"].objectives) == pytest.approx(core.objectives)
    cells = [(round(p.pose.position.x) - 1, round(p.pose.position.y) - 1) for p in got["path"].poses]
    assert tuple(cells) == core.paths[2]


def test_ground_node_replans_on_the_first_threat_report_and_radios_the_plan(ros_context):
    """The station's transit side in process: a delivery without a threat gets an empty
    packet; the first report of the pop-up gets the core station's replan, republished
    latched (revision 1) and carried in every packet after that."""
    from uav_coop.planning.dubins import Pose
    from uav_coop.planning.pareto import ParetoConfig
    from uav_coop.sim.radio import TransitReport
    from uav_coop.sim.transit.planning import popup_threat
    from uav_coop.sim.transit.station import TransitStation
    from uav_coop_msgs.msg import GroundReport, ReferencePlan

    scenario = load_scenario("ingress")
    threat = popup_threat(scenario.transit)
    ground = GroundNode(context=ros_context, parameter_overrides=[Parameter("scenario", value="ingress")])
    probe = rclpy.create_node("world_sim", context=ros_context)  # the station waits for the world's readers
    lockstep = qos_profile(protocol.LOCKSTEP)
    deliveries = probe.create_publisher(RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, lockstep)
    packets: list[GroundReport] = []
    plans: list[ReferencePlan] = []
    probe.create_subscription(GroundReport, protocol.GROUND_RADIO_OUT_TOPIC, packets.append, lockstep)
    probe.create_subscription(ReferencePlan, protocol.REFERENCE_PLAN_TOPIC, plans.append, qos_profile(protocol.LATCHED))
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (ground, probe):
        executor.add_node(node)

    spin_until(executor, lambda: deliveries.get_subscription_count() > 0 and plans, 20, "the ground node to come up")
    reports = [
        TransitReport(0, 8, Pose(6.0, 8.0, 0.1), False, None),
        TransitReport(1, 8, Pose(9.5, 17.2, 0.3), False, threat),
        TransitReport(2, 8, Pose(7.0, 30.0, 0.0), False, threat),
    ]
    for step, carried in ((7, reports[:1]), (8, reports), (9, reports[:1])):
        msg = world_conv.radio_delivery_to_msg(
            step,
            4,
            [agent_conv.transit_report_to_msg(r, sim_time(step, 1.0)) for r in carried],
            sim_time(step, 1.0),
            Observation.PHASE_TRANSIT,
        )
        answered = len(packets)
        deliveries.publish(msg)
        spin_until(executor, lambda: len(packets) > answered, 20, f"a packet answering step {step}")  # noqa: B023
    spin_until(executor, lambda: len(plans) >= 2, 20, "the replan to be republished")
    for node in (ground, probe):
        executor.remove_node(node)
        node.destroy_node()
    assert [(p.step, p.phase, len(p.plan)) for p in packets] == [
        (8, Observation.PHASE_TRANSIT, 0),
        (9, Observation.PHASE_TRANSIT, 1),
        (10, Observation.PHASE_TRANSIT, 1),
    ]
    station = TransitStation(scenario, ParetoConfig())
    station.receive(reports[0], 7)
    for r in reports:
        station.receive(r, 8)
    core = station.plan
    plan = packets[1].plan[0]
    assert plans[-1].revision == plan.revision == 1 and plan.planned_step == 8 and plan.planning_ms > 0
    back = agent_conv.plan_update_from_packet(plan, agent_conv.Bounds.of(scenario))
    assert back.paths == core.paths and back.threats == (threat,)
    assert (
        agent_conv.plan_update_from_msg(plans[-1], agent_conv.Bounds.of(scenario)).paths == core.paths
    )  # the latched plan for viewers
    assert packets[2].plan[0] == plan  # the same plan in every packet


def test_an_ingress_with_sensing_errors_and_a_seed_override_flies_the_core_mission(ros_context, tmp_path):
    """World, ground station and UAVs in process on an ingress whose foraging draws sensing
    errors: with the seed overridden on the world and on every UAV (as run_mission.sh
    --seed does), the flight is the core's for that seed, bit for bit."""
    from uav_coop.sim.runner import run_ingress

    doc = scenario_to_dict(load_scenario("ingress"))
    doc["transit"]["foraging"] = {"sensing_sigma": 0.1}
    doc["k_max"] = 60  # the transit is the point here; a short search
    ref = write(tmp_path, parse_scenario(doc, "noisy.yaml"))
    seed = [Parameter("seed", value=3)]
    result, finished = fly(ros_context, ref, 4, world_params=seed, agent_params=seed, deadline_s=240.0, ground=True)
    assert_same(result, run_ingress(replace(load_scenario(ref), seed=3)))
    assert all(finished[:4])
    transit = result.to_dict()["transit"]
    other = run_ingress(replace(load_scenario(ref), seed=4)).mission_dict()
    assert other["transit"]["trajectories"] != transit["trajectories"]  # the seed matters


def test_a_uav_missing_from_the_ingress_is_lost_stays_put_and_does_not_search(ros_context, tmp_path):
    """UAV 3 never connects: the world starts without it after the start-up timeout. The
    transit ends when the other three have arrived (not at max_steps), UAV 3 stays at its
    take-off pose, and the search goes on without it."""
    doc = scenario_to_dict(load_scenario("ingress"))
    doc["k_max"] = 40
    ref = write(tmp_path, parse_scenario(doc, "short.yaml"))
    world_params = [Parameter("startup_timeout_s", value=3.0)]
    result, _ = fly(ros_context, ref, 3, world_params=world_params, deadline_s=180.0, ground=True)
    transit = result.to_dict()["transit"]
    assert transit["arrived"] == [True, True, True, False] and transit["steps"] < doc["transit"]["max_steps"]
    assert all(p == transit["trajectories"][3][0] for p in transit["trajectories"][3])
    assert result.messages["lost_uavs"] == [3]
    assert all(p == result.trajectories[3][0] for p in result.trajectories[3])  # nor in the search
    assert transit["turn_violations"] == 0
    assert_same(result, core_mission(ref, lost=[3]))


def test_the_world_binds_each_message_to_the_topic_it_came_on(ros_context):
    """A TeamMessage or Command claiming UAV 0 but sent on UAV 3's topic is refused and
    counted, never taken as UAV 0's; UAV 3's own message on its topic is taken."""
    world = WorldNode(context=ros_context, parameter_overrides=[Parameter("scenario", value="default")])
    try:
        world._apply(world.proto.connect(0.0, range(world.n), True))  # step 0 begins
        stamp = sim_time(0, 1.0)
        forged = agent_conv.report_to_msg(TeamReport(0, 0, 0, (0, 0), 1, (((0, 0), None),)), stamp)
        world._on_radio(3, serialize_message(forged))  # the world hears radio_out as bytes
        assert world.mission.refused[("radio", "claims another UAV's id")] == 1
        world._on_radio(3, serialize_message(forged)[:30])  # cut short: no TeamMessage at all
        assert world.mission.refused[("radio", "malformed")] == 1
        own = agent_conv.report_to_msg(TeamReport(3, 0, 0, (49, 49), 5, (((49, 49), None),)), stamp)
        world._on_radio(3, serialize_message(own))
        assert world.mission.refused.total() == 2 and not world.mission.radio_complete
        world.mission.relay()
        world._on_command(3, serialize_message(Command(step=0, uav_id=0, wanted_heading_deg=90)))
        assert world.mission.refused[("command", "on another UAV's topic")] == 1
        world._on_command(3, serialize_message(Command(step=0, uav_id=3, wanted_heading_deg=90)))
        assert world.mission.late_commands == 1 and world.mission.late_radio == 2
    finally:
        world.destroy_node()


def test_a_stop_that_invalidates_a_publish_mid_callback_still_leaves_what_it_must():
    """SIGTERM shuts the context down; a callback then publishing raises RCLError ("the
    publisher's context is invalid"). run_node treats it as the stop it is: on_stop runs
    (the world writes its partial result) and the process exits 0, no traceback."""
    from std_msgs.msg import Empty

    from uav_coop_ros.node_tools import run_node

    stopped = []

    class Publishing(rclpy.node.Node):
        def __init__(self) -> None:
            super().__init__("publishing_at_shutdown")
            self.pub = self.create_publisher(Empty, "tick", 1)
            self.create_timer(0.01, self.tick)

        def tick(self) -> None:
            rclpy.shutdown()  # as rclpy's signal handler does between two callbacks
            self.pub.publish(Empty())

    assert run_node("probe", Publishing, lambda node: False, on_stop=stopped.append, args=[]) == 0
    assert len(stopped) == 1
